// Volume sampling and front-to-back emission-absorption marching of every volume along a ray.
//
// The transfer function LUT holds (rgb, sigma_ref) with sigma_ref = -ln(1 - alpha): the extinction
// over one reference length (one voxel), so a sub-interval of world length L composites with
// alpha = 1 - exp(-sigma_ref * L / ref). Sub-intervals lie on a grid of the world step anchored at
// the last volume entry or exit, clipped to the segment being marched, and each is sampled at its
// midpoint. Clipping to a triangle's t and to box faces therefore leaves no gap and loses no
// triangle in the last step (the thesis's Figure 4.2 artifact), and a constant box integrates to
// exactly exp(-sigma * L). Overlapping volumes are marched together: their extinctions add and
// their colours mix in proportion to extinction. With PREINT (lib/preintegration.wgsl) each
// sub-interval instead takes the values at its two ends (the back one is the next one's front,
// so one texture read per step; the front is read again after a skip) and composites the
// pre-integrated segment between them.
#import "lib/preintegration.wgsl"
#import "lib/scene_bindings.wgsl"
#import "lib/volume_functions.wgsl"
#import "lib/march_types.wgsl"
#import "lib/bvh_functions.wgsl"
#import "lib/composite_functions.wgsl"
#import "lib/random_functions.wgsl"
#import "lib/iso_march.wgsl"
#import "lib/volume_lighting.wgsl"

// The common case, one volume along the ray: its info is loaded once, and the segment walk skips
// empty macrocells (checking a cell once on entry, not every step). Same step grid, same
// midpoint samples as the general loop below (with the adaptive step off), so the two give the
// same image.
fn march_one(st_in: MarchState, iv: Interval, wo: vec3<f32>, wd: vec3<f32>, a: f32, b: f32) -> MarchState {
    let vi = volumes[iv.vol];
    if HAS_ISO && (vi.iso_count > 0u || vi.lit != 0u || vi.shadow_slot != NONE || vi.color_on != 0u) {
        return march_one_iso(st_in, iv, wo, wd, a, b);
    }
    var st = st_in;
    let term = frame.early_termination;
    var w = walk_begin(vi, iv, wo, wd, a, b);
    var samples = 0u;
    var front = StepFront(0.0, -INF);
    loop {
        if st.acc.a >= term {
            break;
        }
        w = walk_next(vi, w);
        if w.t >= w.t_end {
            break;
        }
        let p = w.uo + w.ud * (0.5 * (w.t + w.end));
        let ss = step_sample(vi, w.uo, w.ud, w.t, w.end, front);
        let smp = ss.smp;
        front = ss.front;
        samples += ss.reads;
        if smp.sigma > 0.0 {
            let ao = volume_ao(iv.vol, vi, p, pcg(st.seed + (st.samples + samples) * 7919u));
            let alpha = 1.0 - exp(-smp.sigma * (w.end - w.t));
            st.acc = over(st.acc, vec4<f32>(smp.rgb * (alpha * ao), alpha));
        }
        w.t = w.end;
    }
    st.samples += samples;
    return st;
}

// Composites every volume over [a, b] of the world ray (wo, wd) over st.acc, front to back,
// stopping at the first isosurface crossing (st.iso_t < INF; the caller sets iso_t = INF).
// Isosurfaces are found where one volume is marched alone, not inside overlaps of volumes.
// (State passes by value: naga 30's SPIR-V writer panics on struct pointers used this way.)
fn march_volumes(st_in: MarchState, ivs: Intervals, wo: vec3<f32>, wd: vec3<f32>, a: f32, b: f32) -> MarchState {
    var st = st_in;
    let n = ivs.n;
    if n == 0u {
        return st;
    }
    if n == 1u {
        return march_one(st, ivs.iv[0], wo, wd, a, b);
    }
    let term = frame.early_termination;
    let ess = (frame.flags & FLAG_ESS) != 0u;
    // Unit-space rays of each interval's volume.
    var uo: array<vec3<f32>, MAX_INTERVALS>;
    var ud: array<vec3<f32>, MAX_INTERVALS>;
    for (var i = 0u; i < n; i++) {
        let inst = volume_instances[ivs.iv[i].slot];
        uo[i] = xform_point(inst.world_to_object, wo);
        ud[i] = xform_vector(inst.world_to_object, wd);
    }
    var t = max(a, ivs.iv[0].t0);
    var guard = 0u;
    loop {
        if t >= b || st.acc.a >= term {
            break;
        }
        guard += 1u;
        if guard > 1000000u {
            break;
        }
        // Active set, next event and grid anchor at t.
        var next_event = b;
        var anchor = -INF;
        var dt = INF;
        var live = 0u; // bit mask over intervals
        for (var i = 0u; i < n; i++) {
            let iv = ivs.iv[i];
            if iv.t0 > t {
                next_event = min(next_event, iv.t0);
            } else if iv.t1 > t {
                live |= 1u << i;
                dt = min(dt, frame.step_size * volumes[iv.vol].reference_length);
                next_event = min(next_event, iv.t1);
                anchor = max(anchor, iv.t0);
            } else {
                anchor = max(anchor, iv.t1);
            }
        }
        if live == 0u {
            t = next_event;
            continue;
        }
        if countOneBits(live) == 1u {
            // One volume over this span (no overlap): the single-volume loop, on the grid
            // anchored at the span's start event, up to the next event.
            var one = ivs.iv[firstTrailingBit(live)];
            one.t0 = anchor;
            one.t1 = min(one.t1, next_event);
            let stop = min(b, next_event);
            st = march_one(st, one, wo, wd, t, stop);
            if st.iso_t < INF {
                return st; // an isosurface hit: the main loop shades it and resumes behind it
            }
            t = stop;
            continue;
        }
        let k = floor((t - anchor) / dt);
        var end = min(anchor + (k + 1.0) * dt, next_event);
        if end <= t {
            end = min(t + dt, next_event);
        }
        if ess {
            // Skip whole grid steps inside macrocells (or, with the distance walk, empty cubes
            // of them) that are empty for every live volume.
            var skip_to = INF;
            var empty = true;
            for (var i = 0u; i < n; i++) {
                if (live & (1u << i)) == 0u {
                    continue;
                }
                let vi = volumes[ivs.iv[i].vol];
                let p = uo[i] + ud[i] * t;
                let c = macrocell_cell(vi, p);
                cells_visited += 1u;
                let sigma_cell = macrocell_sigma(vi, c);
                if sigma_cell > 0.0 {
                    empty = false;
                    break;
                }
                skip_to = min(skip_to, macrocell_cube_exit(vi, c, empty_cube_radius(sigma_cell), uo[i], ud[i]));
            }
            if empty {
                let target_t = min(skip_to, next_event);
                let snapped = anchor + floor((target_t - anchor) / dt) * dt;
                if snapped > t {
                    t = min(snapped, b);
                    continue;
                }
            }
        }
        let mid = 0.5 * (t + end);
        var sigma = 0.0;
        var col = vec3<f32>(0.0);
        for (var i = 0u; i < n; i++) {
            if (live & (1u << i)) == 0u {
                continue;
            }
            let vidx = ivs.iv[i].vol;
            let vi = volumes[vidx];
            let p = uo[i] + ud[i] * mid;
            var smp: Sample;
            if PREINT {
                // Both ends read every step here (the overlap loop carries no per-volume state).
                let e = preint_segment(vi, volume_texel(vi, uo[i] + ud[i] * t), volume_texel(vi, uo[i] + ud[i] * end), end - t);
                smp = Sample(e.rgb, e.a);
            } else {
                smp = sample_volume(vi, p);
            }
            if smp.sigma > 0.0 {
                // Seeds pass by value: naga 30's SPIR-V writer panics on pointers to members
                // passed to functions (gfx-rs/wgpu#6875).
                let ao = volume_ao(vidx, vi, p, pcg(st.seed + st.samples * 7919u + i));
                var rgb = smp.rgb;
                if HAS_ISO && vi.color_on != 0u {
                    rgb = color_by_volume(vi, p, rgb);
                }
                if HAS_ISO && (vi.lit != 0u || vi.shadow_slot != NONE) {
                    // Lit DVR and self-shadowing inside overlaps too: the sample is shaded as
                    // march_one_iso shades one (shade_sample; with self-shadowing alone it is
                    // rgb * shadow_factor(sample_shadow(..)), as before).
                    rgb = shade_sample(vi, volume_instances[ivs.iv[i].slot], p, rgb, wo + wd * mid, wd);
                }
                sigma += smp.sigma;
                col += rgb * (smp.sigma * ao);
            }
        }
        st.samples += 1u;
        if sigma > 0.0 {
            let alpha = 1.0 - exp(-sigma * (end - t));
            let c = col / sigma;
            st.acc = over(st.acc, vec4<f32>(c * alpha, alpha));
        }
        t = end;
    }
    return st;
}
