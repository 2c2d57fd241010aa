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

// One step [w.t, w.end) of a volume instance's segment walk as march_one_iso and the overlap
// march (march_overlap) take it: the crossing test at its ends, and the DVR sample of the part
// in front of the first crossing (the whole step when there is none), coloured and shaded as
// the instance asks. `above` is the level mask at w.t from the last step, read again on a
// `fresh` start (the segment's first step, or after skipped cells), where `known_level` (an
// index into `isos`, NONE: none) is a level whose side is known, `known_side` (the march
// resumes behind that crossing). `count`: the samples taken so far (seeds the AO rays).
fn iso_step(vi: VolumeInfo, inst: Instance, vol: u32, w: SegmentWalk, above_in: u32, fresh: bool, known_level: u32, known_side: u32, front: StepFront, seed: u32, count: u32, wo: vec3<f32>, wd: vec3<f32>) -> IsoStep {
    let dvr = !HAS_ISO || vi.dvr != 0u;
    // Lit DVR or self-shadowing: the samples are shaded (shade_sample).
    let shade = HAS_ISO && (vi.lit != 0u || vi.shadow_slot != NONE);
    let colored = HAS_ISO && vi.color_on != 0u;
    let has_iso = HAS_ISO && HAS_ISO_LEVELS && vi.iso_count > 0u;
    var r: IsoStep;
    r.rgb = vec3<f32>(0.0);
    r.ao = 1.0;
    r.sigma = 0.0;
    r.end = w.end;
    r.front = front;
    r.reads = 0u;
    r.hit = INF;
    r.resume = INF;
    r.level = NONE;
    r.side = 0u;
    var above = above_in;
    if has_iso && fresh {
        above = iso_above(vi, volume_texel(vi, w.uo + w.ud * w.t));
        r.reads += 1u;
        if known_level != NONE {
            // Resuming behind a crossing of this instance: that level's side is known.
            let bit = 1u << (known_level - vi.iso_first);
            above = (above & ~bit) | select(0u, bit, known_side != 0u);
        }
    }
    var above_end = 0u;
    if has_iso {
        above_end = iso_above(vi, volume_texel(vi, w.uo + w.ud * w.end));
        r.reads += 1u;
    }
    r.above = above_end;
    let changed = above ^ above_end;
    if HAS_ISO_LEVELS && changed != 0u {
        // The earliest crossing among the levels crossed in this step.
        let tol = ISO_TOL / vi.inv_reference_length;
        var best = vec2<f32>(INF, INF);
        var best_k = 0u;
        for (var k = 0u; k < vi.iso_count; k++) {
            if (changed & (1u << k)) != 0u {
                let c = iso_refine(vi, w.uo, w.ud, iso_at(vi.iso_first + k).texel, w.t, w.end, tol);
                if c.x < best.x {
                    best = c;
                    best_k = k;
                }
            }
        }
        r.hit = best.x;
        r.resume = best.y;
        r.level = vi.iso_first + best_k;
        r.side = (above_end >> best_k) & 1u;
        // The volume in front of the surface, [w.t, crossing).
        r.end = best.x;
    }
    if dvr && r.end > w.t {
        let tm = 0.5 * (w.t + r.end);
        let p = w.uo + w.ud * tm;
        let ss = step_sample(vi, w.uo, w.ud, w.t, r.end, front);
        r.reads += ss.reads;
        // (Behind a crossing the march resumes elsewhere, so that front is not carried on.)
        if r.hit == INF {
            r.front = ss.front;
        }
        if ss.smp.sigma > 0.0 {
            var rgb = ss.smp.rgb;
            if colored {
                rgb = color_by_volume(vi, p, rgb);
            }
            if shade {
                rgb = shade_sample(vi, inst, p, rgb, wo + wd * tm, wd);
            }
            r.rgb = rgb;
            r.sigma = ss.smp.sigma;
            r.ao = volume_ao(vol, vi, p, pcg(seed + (count + r.reads) * 7919u));
        }
    }
    return r;
}

// march_one for an instance with isosurfaces, lit DVR, self-shadowing or colour by a second
// volume: the same walk and DVR composite, each step taken by iso_step. Stops at the first
// crossing with st.iso_* set (st.iso_t < INF).
fn march_one_iso(st_in: MarchState, iv: Interval, wo: vec3<f32>, wd: vec3<f32>, a: f32, b: f32) -> MarchState {
    var st = st_in;
    let term = frame.early_termination;
    let vi = volume_at(iv.vol);
    let inst = volume_instance_at(iv.slot);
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
        let known = select(NONE, st.iso_level, st.iso_vol == iv.vol);
        let s = iso_step(vi, inst, iv.vol, w, above, w.t != prev_end, known, st.iso_side, front, st.seed, st.samples + samples, wo, wd);
        samples += s.reads;
        st.iso_vol = NONE;
        if s.sigma > 0.0 {
            let alpha = 1.0 - exp(-s.sigma * (s.end - w.t));
            st.acc = over(st.acc, vec4<f32>(s.rgb * (alpha * s.ao), alpha));
        }
        if s.hit < INF {
            st.iso_t = s.hit;
            st.iso_resume = s.resume;
            st.iso_vol = iv.vol;
            st.iso_slot = iv.slot;
            st.iso_level = s.level;
            st.iso_side = s.side;
            break;
        }
        front = s.front;
        above = s.above;
        prev_end = w.end;
        w.t = w.end;
    }
    st.samples += samples;
    return st;
}
