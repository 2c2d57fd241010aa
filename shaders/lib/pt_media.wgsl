// Volumes as participating media for the path tracer: free-flight sampling by delta tracking
// and shadow-ray transmittance by ratio tracking (Novak et al. 2014, "Residual ratio tracking"
// section 3; pbrt-v4 `SampleT_maj`), both against the local majorant of the macrocell grid:
// the largest extinction any value in the cell maps to (the classification the empty-space
// skipping reads, `macrocell_sigma`), walked with the skipping walk's own cell functions
// (`macrocell_cell`, `macrocell_cube_exit`, `empty_cube_radius`): one DDA for both.
//
// Extinction: sigma_t = the transfer function's extinction, the same one the direct march and its
// volume shadows read (`sample_volume`: LUT alpha = -ln(1 - opacity) per reference length), so
// that the direct march's alpha at step dt is 1 - exp(-sigma_t dt).
//
// Overlapping volumes add extinctions. Each volume's collisions are a Poisson process along the
// ray; the first collision of their sum is the earliest of the first collisions of each, sampled
// independently, and the sum's transmittance is the product of each one's. So each box along
// the ray is tracked on its own and the earliest collision kept.
#import "lib/scene_bindings.wgsl"
#import "lib/bvh_functions.wgsl"
#import "lib/volume_functions.wgsl"
#import "lib/pt_rng.wgsl"
#import "lib/random_functions.wgsl"

// Majorant cells walked and tentative collisions (real and null) of this invocation.
var<private> pt_cells: u32;
// Factor on every majorant (1; larger in tests: tracking stays unbiased with any majorant at
// least the extinction). The entry point sets it from its parameters.
var<private> pt_majorant_scale: f32 = 1.0;
var<private> pt_collisions: u32;

// Macrocell values at or above this are isosurface cells (ISO_CELL_SIGMA = 1e20).
const PT_ISO_CELL_SIGMA: f32 = 1.0e19;

// The factor on the majorants (PathParams.majorant_scale; the entry file defines it).
// A real collision: its t (INF: none), volume instance, the transfer function's colour there,
// and its albedo there as (own, weight of the volume's or frame's albedo): see medium_albedo.
struct Collision {
    t: f32,
    vol: u32,
    rgb: vec3<f32>,
    albedo_mix: vec2<f32>,
};

fn no_collision() -> Collision {
    return Collision(INF, NONE, vec3<f32>(0.0), vec2<f32>(0.0, 1.0));
}

// The albedo mix of volume `vi`'s transfer function at texel value s (a real collision's): its
// albedo LUT (VolumeInfo.pt_albedo_first; same size and lookup as the colour LUT), or (0, 1)
// (the volume's or frame's albedo) when no point of the function gives one.
fn tf_albedo_mix(vi: VolumeInfo, s: f32) -> vec2<f32> {
    if vi.pt_albedo_first == NONE {
        return vec2<f32>(0.0, 1.0);
    }
    return lut_lookup_in(vi, vi.pt_albedo_first, s).xy;
}

// One majorant segment of a volume's ray: [t, exit) with majorant m (world extinction; 0 where
// the cell, or the empty cube around it, holds nothing).
struct MajorantSeg {
    exit: f32,
    m: f32,
};

fn majorant_segment(vi: VolumeInfo, uo: vec3<f32>, ud: vec3<f32>, t: f32, t_end: f32) -> MajorantSeg {
    // The cell just past t (t is the previous cell's exit, which may round into that cell).
    let eps = 1e-4 * vi.reference_length;
    let c = macrocell_cell(vi, uo + ud * (t + eps));
    pt_cells += 1u;
    var m_ref = macrocell_sigma(vi, c);
    let exit = macrocell_cube_exit(vi, c, empty_cube_radius(m_ref), uo, ud);
    // A cell holding an isosurface level stores ISO_CELL_SIGMA (1e20, shaders/macrocells.wgsl),
    // which keeps the march from skipping it but bounds nothing useful here: there the majorant
    // is the transfer function's largest extinction.
    if m_ref >= PT_ISO_CELL_SIGMA {
        m_ref = vi.sigma_max;
    }
    return MajorantSeg(min(max(exit, t + eps), t_end), max(m_ref, 0.0) * vi.inv_reference_length * pt_majorant_scale);
}

// The world ray (wo, wd) over [a, b] in volume box `iv`'s object space, clipped to the box: what
// delta and ratio tracking walk.
struct MediaRay {
    uo: vec3<f32>,
    t0: f32,
    ud: vec3<f32>,
    t_end: f32,
};

fn media_ray(iv: Interval, wo: vec3<f32>, wd: vec3<f32>, a: f32, b: f32) -> MediaRay {
    let inst = volume_instance_at(iv.slot);
    return MediaRay(xform_point(inst.world_to_object, wo), max(a, iv.t0), xform_vector(inst.world_to_object, wd), min(b, iv.t1));
}

// Delta tracking through volume box `iv` over [a, b] of the world ray (wo, wd).
fn delta_track_interval(iv: Interval, wo: vec3<f32>, wd: vec3<f32>, a: f32, b: f32) -> Collision {
    let vi = volume_at(iv.vol);
    let r = media_ray(iv, wo, wd, a, b);
    let uo = r.uo;
    let ud = r.ud;
    var t = r.t0;
    let t_end = r.t_end;
    for (var guard = 0u; guard < 100000u; guard++) {
        if t >= t_end {
            break;
        }
        let seg = majorant_segment(vi, uo, ud, t, t_end);
        if seg.m > 0.0 {
            loop {
                t -= log(1.0 - rnd()) / seg.m;
                if t >= seg.exit {
                    break;
                }
                pt_collisions += 1u;
                let value = volume_texel(vi, uo + ud * t);
                let s = sample_value(vi, value);
                if rnd() * seg.m < s.sigma {
                    return Collision(t, iv.vol, s.rgb, tf_albedo_mix(vi, value));
                }
            }
        }
        t = seg.exit;
    }
    return no_collision();
}

// Ratio-tracking transmittance of volume box `iv` over [a, b].
fn ratio_track_interval(iv: Interval, wo: vec3<f32>, wd: vec3<f32>, a: f32, b: f32) -> f32 {
    let vi = volume_at(iv.vol);
    let r = media_ray(iv, wo, wd, a, b);
    let uo = r.uo;
    let ud = r.ud;
    var t = r.t0;
    let t_end = r.t_end;
    var tr = 1.0;
    for (var guard = 0u; guard < 100000u; guard++) {
        if t >= t_end || tr <= 0.0 {
            break;
        }
        let seg = majorant_segment(vi, uo, ud, t, t_end);
        if seg.m > 0.0 {
            loop {
                t -= log(1.0 - rnd()) / seg.m;
                if t >= seg.exit {
                    break;
                }
                pt_collisions += 1u;
                let s = sample_volume(vi, uo + ud * t);
                tr *= max(1.0 - s.sigma / seg.m, 0.0);
                // Russian roulette on a small transmittance (unbiased: survivors are reweighted).
                if tr < 0.1 {
                    if rnd() < 0.5 {
                        return 0.0;
                    }
                    tr *= 2.0;
                }
            }
        }
        t = seg.exit;
    }
    return tr;
}

// The first real collision with any volume along (o, d) before tmax (t = INF: none), box list
// window by window as volume_transmittance walks it.
fn media_collision(o: vec3<f32>, d: vec3<f32>, tmax: f32) -> Collision {
    var best = no_collision();
    var a = 0.0;
    for (var guard = 0u; guard < 100000u; guard++) {
        let ivs = volume_intervals(o, d, 0.0, tmax, a);
        let b = min(tmax, ivs.t_trunc);
        for (var i = 0u; i < ivs.n; i++) {
            let c = delta_track_interval(ivs.iv[i], o, d, a, min(b, best.t));
            if c.t < best.t {
                best = c;
            }
        }
        if b >= tmax || best.t < INF {
            break;
        }
        a = b;
    }
    return best;
}

// Transmittance of the volumes along (o, d) up to tmax (ratio tracking; product over boxes).
fn media_transmittance(o: vec3<f32>, d: vec3<f32>, tmax: f32) -> f32 {
    var tr = 1.0;
    var a = 0.0;
    for (var guard = 0u; guard < 100000u; guard++) {
        let ivs = volume_intervals(o, d, 0.0, tmax, a);
        let b = min(tmax, ivs.t_trunc);
        for (var i = 0u; i < ivs.n; i++) {
            tr *= ratio_track_interval(ivs.iv[i], o, d, a, b);
            if tr <= 0.0 {
                return 0.0;
            }
        }
        if b >= tmax {
            break;
        }
        a = b;
    }
    return tr;
}

// The path tracer's single-scattering albedo at collision `col` and Henyey-Greenstein g of volume
// `vol`. The albedo: the transfer function's at the collision's value where its points give
// albedos (a point without one taking the volume's there), else the volume's own
// (VolumeInfo.pt_albedo >= 0), else the frame's default given; g: its own (|pt_g| < 1), else the
// frame's. Without albedo points albedo_mix is (0, 1): exactly the volume's or frame's value.
fn medium_albedo(col: Collision, default_albedo: f32) -> f32 {
    let a = volume_at(col.vol).pt_albedo;
    return col.albedo_mix.x + col.albedo_mix.y * select(default_albedo, a, a >= 0.0);
}

fn medium_g(vol: u32, default_g: f32) -> f32 {
    let g = volume_at(vol).pt_g;
    return select(default_g, g, abs(g) < 1.0);
}

// Henyey-Greenstein phase function: density over solid angle of scattering by angle theta
// (cos_theta = dot(incoming travel direction, outgoing direction)).
fn hg_phase(cos_theta: f32, g: f32) -> f32 {
    let denom = 1.0 + g * g - 2.0 * g * cos_theta;
    return (1.0 - g * g) / (12.566370614359172 * denom * sqrt(max(denom, 1e-12)));
}

// A direction scattered from travel direction `d` by the Henyey-Greenstein distribution (pbrt-v4
// `SampleHenyeyGreenstein`, written for the travel direction), u uniform in [0, 1)^2.
fn hg_sample(d: vec3<f32>, g: f32, u: vec2<f32>) -> vec3<f32> {
    var cos_t: f32;
    if abs(g) < 1e-3 {
        cos_t = 1.0 - 2.0 * u.x;
    } else {
        let s = (1.0 - g * g) / (1.0 + g - 2.0 * g * u.x);
        cos_t = (1.0 + g * g - s * s) / (2.0 * g);
    }
    cos_t = clamp(cos_t, -1.0, 1.0);
    let sin_t = sqrt(max(0.0, 1.0 - cos_t * cos_t));
    let phi = 6.283185307179586 * u.y;
    let b = onb(d);
    return normalize(b * vec3<f32>(sin_t * cos(phi), sin_t * sin(phi), cos_t));
}
