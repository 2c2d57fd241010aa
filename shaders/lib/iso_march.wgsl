// Isosurfaces found by the volume march (lib/iso_functions.wgsl has the helpers).
//
// A volume instance with isosurfaces is marched on the same step grid as DVR, but the value is
// also read at every step end: a level is crossed where the field minus the level changes sign
// between two consecutive step ends (tracked as a bit mask of "at or above level k"). The crossing
// is then refined on the exact trilinear field, interpolated here from the eight texels with f32
// weights (the texture unit's weights have only ~8 bits), to ASO_TOL voxels by Illinois regula
// falsi, and the march returns the hit to the main loop, which shades it like a triangle and
// continues the march behind it. The macrocell classification stores every cell whose value
// range holds a level as dense (ISO_CELL_SIGMA): such a cell is never skipped and always marched
// at the base step, so skipping and the adaptive step never change the surface.
// What the march can miss: two crossings of one level between consecutive step ends (a feature
// thinner than one step, `step_size` voxels, where the field dips through the level and back);
// a surface thicker than a step is always found.
#import "lib/scene_bindings.wgsl"
#import "lib/volume_functions.wgsl"
#import "lib/march_types.wgsl"
#import "lib/iso_functions.wgsl"
#import "lib/volume_lighting.wgsl"
#import "lib/composite_functions.wgsl"
#import "lib/random_functions.wgsl"

// march_one for an instance with isosurfaces, lit DVR, self-shadowing or colour by a second
// volume: the same walk and DVR composite, plus the crossing test at step ends, the colouring
// and the shading of samples. Stops at the first crossing with
// st.iso_* set (st.iso_t < INF).
fn march_one_iso(st_in: MarchState, iv: Interval, wo: vec3<f32>, wd: vec3<f32>, a: f32, b: f32) -> MarchState {
    var st = st_in;
    let term = frame.early_termination;
    let vi = volumes[iv.vol];
    let dvr = vi.dvr != 0u;
    // Lit DVR or self-shadowing: the samples are shaded (shade_sample).
    let shade = vi.lit != 0u || vi.shadow_slot != NONE;
    let colored = vi.color_on != 0u;
    let has_iso = HAS_ISO_LEVELS && vi.iso_count > 0u;
    let inst = volume_instances[iv.slot];
    let tol = ISO_TOL / vi.inv_reference_length;
    var w = walk_begin(vi, iv, wo, wd, a, b);
    var samples = 0u;
    var prev_end = -INF;
    var above = 0u;
    var front = StepFront(0.0, -INF);
    loop {
        if st.acc.a >= term {
            break;
        }
        w = walk_next(vi, w);
        if w.t >= w.t_end {
            break;
        }
        if has_iso && w.t != prev_end {
            // A fresh start (the segment's first step, or after skipped cells).
            above = iso_above(vi, volume_texel(vi, w.uo + w.ud * w.t));
            samples += 1u;
            if st.iso_vol == iv.vol {
                // Resuming behind a crossing of this instance: that level's side is known.
                let bit = 1u << (st.iso_level - vi.iso_first);
                above = (above & ~bit) | select(0u, bit, st.iso_side != 0u);
            }
        }
        st.iso_vol = NONE;
        var above_end = 0u;
        if has_iso {
            above_end = iso_above(vi, volume_texel(vi, w.uo + w.ud * w.end));
            samples += 1u;
        }
        let changed = above ^ above_end;
        if HAS_ISO_LEVELS && changed != 0u {
            // The earliest crossing among the levels crossed in this step.
            var best = vec2<f32>(INF, INF);
            var best_k = 0u;
            for (var k = 0u; k < vi.iso_count; k++) {
                if (changed & (1u << k)) != 0u {
                    let r = iso_refine(vi, w.uo, w.ud, isos[vi.iso_first + k].texel, w.t, w.end, tol);
                    if r.x < best.x {
                        best = r;
                        best_k = k;
                    }
                }
            }
            if dvr && best.x > w.t {
                // The volume in front of the surface, [w.t, crossing).
                let tm = 0.5 * (w.t + best.x);
                let p = w.uo + w.ud * tm;
                // (The march resumes behind the surface, so the front is not carried on.)
                let ss = step_sample(vi, w.uo, w.ud, w.t, best.x, front);
                let smp = ss.smp;
                samples += ss.reads;
                if smp.sigma > 0.0 {
                    var rgb = smp.rgb;
                    if colored {
                        rgb = color_by_volume(vi, p, rgb);
                    }
                    if shade {
                        rgb = shade_sample(vi, inst, p, rgb, wo + wd * tm, wd);
                    }
                    let ao = volume_ao(iv.vol, vi, p, pcg(st.seed + (st.samples + samples) * 7919u));
                    let alpha = 1.0 - exp(-smp.sigma * (best.x - w.t));
                    st.acc = over(st.acc, vec4<f32>(rgb * (alpha * ao), alpha));
                }
            }
            st.iso_t = best.x;
            st.iso_resume = best.y;
            st.iso_vol = iv.vol;
            st.iso_slot = iv.slot;
            st.iso_level = vi.iso_first + best_k;
            st.iso_side = (above_end >> best_k) & 1u;
            break;
        }
        if dvr {
            let tm = 0.5 * (w.t + w.end);
            let p = w.uo + w.ud * tm;
            let ss = step_sample(vi, w.uo, w.ud, w.t, w.end, front);
            let smp = ss.smp;
            front = ss.front;
            samples += ss.reads;
            if smp.sigma > 0.0 {
                var rgb = smp.rgb;
                if colored {
                    rgb = color_by_volume(vi, p, rgb);
                }
                if shade {
                    rgb = shade_sample(vi, inst, p, rgb, wo + wd * tm, wd);
                }
                let ao = volume_ao(iv.vol, vi, p, pcg(st.seed + (st.samples + samples) * 7919u));
                let alpha = 1.0 - exp(-smp.sigma * (w.end - w.t));
                st.acc = over(st.acc, vec4<f32>(rgb * (alpha * ao), alpha));
            }
        }
        above = above_end;
        prev_end = w.end;
        w.t = w.end;
    }
    st.samples += samples;
    return st;
}
