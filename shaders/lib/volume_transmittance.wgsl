// Optical depth and transmittance of the volumes along shadow rays: the same segment walk as the
// march (lib/volume_functions.wgsl), extinction only; isosurfaces add the optical depth of their
// opacity where the ray crosses them.
#import "lib/scene_bindings.wgsl"
#import "lib/volume_functions.wgsl"
#import "lib/march_types.wgsl"
#import "lib/bvh_functions.wgsl"
#import "lib/iso_functions.wgsl"

// Optical depth of volume interval `iv` over [a, b] of the world ray (wo, wd), for shadow rays:
// the same segment walk as march_one, extinction only.
fn interval_optical_depth(iv: Interval, wo: vec3<f32>, wd: vec3<f32>, a: f32, b: f32) -> f32 {
    let vi = volume_at(iv.vol);
    if HAS_ISO && HAS_ISO_LEVELS && vi.iso_count > 0u {
        return interval_optical_depth_iso(iv, wo, wd, a, b);
    }
    var w = walk_begin(vi, iv, wo, wd, a, b);
    var tau = 0.0;
    var front = StepFront(0.0, -INF);
    loop {
        if tau > SHADOW_OPAQUE_DEPTH {
            break;
        }
        w = walk_next(vi, w);
        if w.t >= w.t_end {
            break;
        }
        let sd = step_depth(vi, w.uo, w.ud, w.t, w.end, front);
        tau += sd.tau;
        front = sd.front;
        w.t = w.end;
    }
    return tau;
}

// Optical depth beyond which a shadow ray counts as blocked (transmittance below 1e-3).
const SHADOW_OPAQUE_DEPTH: f32 = 6.9077554;

// Transmittance of the volumes along a shadow ray (o, dir) up to tmax: exp(-optical depth),
// summed over every box crossed (overlapping volumes add their extinctions, in any order), list
// window by list window when the ray crosses more than MAX_INTERVALS boxes.
fn volume_transmittance(o: vec3<f32>, dir: vec3<f32>, tmax: f32) -> f32 {
    var tau = 0.0;
    var a = 0.0;
    for (var guard = 0u; guard < 100000u; guard++) {
        let ivs = volume_intervals(o, dir, 0.0, tmax, a);
        let b = min(tmax, ivs.t_trunc);
        for (var i = 0u; i < ivs.n; i++) {
            tau += interval_optical_depth(ivs.iv[i], o, dir, a, b);
            if tau > SHADOW_OPAQUE_DEPTH {
                return 0.0;
            }
        }
        if b >= tmax {
            break;
        }
        a = b;
    }
    return exp(-tau);
}

// interval_optical_depth for an instance with isosurfaces: each crossing of a level adds the
// optical depth of its opacity (-ln(1 - opacity)), beyond ISO_SHADOW_START voxels of the origin.
fn interval_optical_depth_iso(iv: Interval, wo: vec3<f32>, wd: vec3<f32>, a: f32, b: f32) -> f32 {
    let vi = volume_at(iv.vol);
    let dvr = vi.dvr != 0u;
    // Measured from the shadow ray's origin (t = 0), also in a later list window (a > 0).
    let t_min = ISO_SHADOW_START / vi.inv_reference_length;
    var w = walk_begin(vi, iv, wo, wd, a, b);
    var tau = 0.0;
    var prev_end = -INF;
    var above = 0u;
    loop {
        if tau > SHADOW_OPAQUE_DEPTH {
            break;
        }
        w = walk_next(vi, w);
        if w.t >= w.t_end {
            break;
        }
        if w.t != prev_end || w.t < t_min {
            above = iso_above(vi, volume_texel(vi, w.uo + w.ud * max(w.t, min(t_min, w.t_end))));
        }
        let above_end = iso_above(vi, volume_texel(vi, w.uo + w.ud * w.end));
        let changed = above ^ above_end;
        if changed != 0u && w.end > t_min {
            for (var k = 0u; k < vi.iso_count; k++) {
                if (changed & (1u << k)) != 0u {
                    tau += 0.0 - log(max(1.0 - iso_opacity(vi.iso_first + k), 1e-6));
                }
            }
        }
        if dvr {
            // (Both ends read every step, as the front is not carried here.)
            tau += step_depth(vi, w.uo, w.ud, w.t, w.end, StepFront(0.0, -INF)).tau;
        }
        above = above_end;
        prev_end = w.end;
        w.t = w.end;
    }
    return tau;
}
