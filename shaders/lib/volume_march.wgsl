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
#import "lib/scene_bindings.wgsl"
#import "lib/volume_functions.wgsl"
#import "lib/march_types.wgsl"
#import "lib/bvh_functions.wgsl"
#import "lib/composite_functions.wgsl"
#import "lib/random_functions.wgsl"
#import "lib/iso_march.wgsl"

// The common case, one volume along the ray: its info is loaded once, and the segment walk skips
// empty macrocells (checking a cell once on entry, not every step). Same step grid, same
// midpoint samples as the general loop below (with the adaptive step off), so the two give the
// same image.
fn march_one(st_in: MarchState, iv: Interval, wo: vec3<f32>, wd: vec3<f32>, a: f32, b: f32) -> MarchState {
    let vi = volume_at(iv.vol);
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

// Pipeline-overridable (passes::primary::Specialisation::OVERLAP): the scene has more than one
// volume instance, so boxes may overlap along a ray. With one, a ray crosses at most one box and
// march_overlap is compiled out: an adapter that runs both sides of every branch under a lane
// mask (SwiftShader, docs/performance.md) would otherwise take a masked pass through its loops
// at every call.
override HAS_OVERLAP: bool = true;

// Composites every volume over [a, b] of the world ray (wo, wd) over st.acc, front to back,
// stopping at the first isosurface crossing (st.iso_t < INF; the caller sets iso_t = INF).
// The ray is cut at every box entry and exit in [a, b]: a span inside one box is marched by
// march_one, a span inside several by march_overlap, each on step grids anchored at the span's
// start (the last entry or exit).
// (State passes by value: naga 30's SPIR-V writer panics on struct pointers used this way.)
fn march_volumes(st_in: MarchState, ivs: Intervals, wo: vec3<f32>, wd: vec3<f32>, a: f32, b: f32) -> MarchState {
    var st = st_in;
    let n = ivs.n;
    if n == 0u {
        return st;
    }
    let term = frame.early_termination;
    var t = max(a, ivs.iv[0].t0);
    var guard = 0u;
    // One call site each of march_one and march_overlap (compilers that inline every call,
    // Mesa's NIR among them, would otherwise compile the single-volume march twice).
    loop {
        // One volume along the whole ray: the single-volume loop over [a, b], once.
        var one = ivs.iv[0];
        var start = a;
        var stop = b;
        var live = 1u; // bit mask over intervals
        var anchor = -INF;
        if HAS_OVERLAP && n > 1u {
            if t >= b || st.acc.a >= term {
                break;
            }
            guard += 1u;
            if guard > 1000000u {
                break;
            }
            // Active set, next event and grid anchor at t.
            var next_event = b;
            live = 0u;
            for (var i = 0u; i < n; i++) {
                let iv = ivs.iv[i];
                if iv.t0 > t {
                    next_event = min(next_event, iv.t0);
                } else if iv.t1 > t {
                    live |= 1u << i;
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
            stop = min(b, next_event);
            start = t;
            // One volume over this span (no overlap): the single-volume loop, on the grid
            // anchored at the span's start event, up to the next event.
            one = ivs.iv[firstTrailingBit(live)];
            one.t0 = anchor;
            one.t1 = min(one.t1, next_event);
        }
        if !HAS_OVERLAP || countOneBits(live) == 1u {
            st = march_one(st, one, wo, wd, start, stop);
        } else {
            st = march_overlap(st, ivs, live, anchor, wo, wd, t, stop);
        }
        if n == 1u || st.iso_t < INF {
            return st; // an isosurface hit: the main loop shades it and resumes behind it
        }
        t = stop;
    }
    return st;
}

// One volume of an overlap: its walk, whose current step is [w.t, s.end) (done when w.t >=
// w.t_end), that step as iso_step took it, and the volume reads the last lane_next took.
struct OverlapLane {
    w: SegmentWalk,
    s: IsoStep,
    reads: u32,
};

// Walks the lane on from its current step (or, when `first`, from the segment's start) to its
// next step that composites something or crosses a level, past steps of zero extinction (so
// the pieces of march_overlap, and where its early termination stops, do not depend on how
// far the walk skips). `count`: the samples taken so far (seeds the AO rays).
fn lane_next(vi: VolumeInfo, iv: Interval, lane: OverlapLane, first: bool, known_level: u32, known_side: u32, seed: u32, count: u32, wo: vec3<f32>, wd: vec3<f32>) -> OverlapLane {
    var l = lane;
    let inst = volume_instance_at(iv.slot);
    var prev_end = -INF;
    var above = 0u;
    var front = StepFront(0.0, -INF);
    var known = known_level;
    if !first {
        prev_end = l.w.end;
        above = l.s.above;
        front = l.s.front;
        l.w.t = l.w.end;
    }
    l.reads = 0u;
    loop {
        l.w = walk_next(vi, l.w);
        if l.w.t >= l.w.t_end {
            break;
        }
        l.s = iso_step(vi, inst, iv.vol, l.w, above, l.w.t != prev_end, known, known_side, front, seed, count + l.reads, wo, wd);
        l.reads += l.s.reads;
        known = NONE;
        if l.s.sigma > 0.0 || l.s.hit < INF {
            break;
        }
        prev_end = l.w.end;
        above = l.s.above;
        front = l.s.front;
        l.w.t = l.w.end;
    }
    return l;
}

// The volumes of `live` (a mask over ivs.iv, two or more) over [a, b], where every one of them
// covers the whole span. Each volume walks its own segment (walk_begin / walk_next on its own
// step grid, anchored at `anchor`, with its own macrocell skipping and adaptive step, as
// march_one walks one volume), and each of its steps is taken by iso_step, as march_one_iso
// takes it (crossings, colour by a second volume, lit DVR and self-shadowing, pre-integration
// with the front carried on). Between consecutive boundaries of the walks' steps that
// composite something, the extinctions of the volumes whose steps cover that piece add and
// their colours mix in proportion to them; the march stops at the first crossing of any volume.
fn march_overlap(st_in: MarchState, ivs: Intervals, live: u32, anchor: f32, wo: vec3<f32>, wd: vec3<f32>, a: f32, b: f32) -> MarchState {
    var st = st_in;
    let term = frame.early_termination;
    var lane_iv: array<Interval, MAX_INTERVALS>;
    var lanes: array<OverlapLane, MAX_INTERVALS>;
    var m = 0u;
    var samples = 0u;
    for (var i = 0u; i < ivs.n; i++) {
        if (live & (1u << i)) == 0u {
            continue;
        }
        var iv = ivs.iv[i];
        iv.t0 = anchor;
        lanes[m].w = walk_begin(volume_at(iv.vol), iv, wo, wd, a, b);
        lane_iv[m] = iv;
        m += 1u;
    }
    // The crossing the caller knows of (the march resumes behind it), for the first steps.
    let known_vol = st.iso_vol;
    let known_level = st.iso_level;
    let known_side = st.iso_side;
    st.iso_vol = NONE;
    var t = a;
    // The first pass (started false) takes each lane's first step; every later pass composites
    // the piece up to the nearest step boundary and walks on the lanes whose steps end there.
    // One call site of lane_next for both: it inlines iso_step.
    var started = false;
    for (var guard = 0u; guard < 1000000u; guard++) {
        if started {
            if st.acc.a >= term {
                break;
            }
            // The piece [t, next): up to the nearest step boundary of any lane.
            var next = INF;
            var sigma = 0.0;
            var col = vec3<f32>(0.0);
            for (var k = 0u; k < m; k++) {
                let l = lanes[k];
                if l.w.t >= l.w.t_end {
                    continue;
                }
                if l.w.t > t {
                    next = min(next, l.w.t); // its next step begins at w.t
                    continue;
                }
                next = min(next, l.s.end);
                if l.s.sigma > 0.0 {
                    sigma += l.s.sigma;
                    col += l.s.rgb * (l.s.sigma * l.s.ao);
                }
            }
            if next == INF {
                break;
            }
            if sigma > 0.0 && next > t {
                let alpha = 1.0 - exp(-sigma * (next - t));
                st.acc = over(st.acc, vec4<f32>(col / sigma * alpha, alpha));
            }
            t = next;
        }
        // The steps ending at t: a crossing there stops the march, the other lanes walk on.
        for (var k = 0u; k < m; k++) {
            let l = lanes[k];
            let iv = lane_iv[k];
            var known = NONE;
            var side = 0u;
            if started {
                if l.w.t >= l.w.t_end || l.w.t > t || l.s.end > t {
                    continue;
                }
                if l.s.hit < INF {
                    st.iso_t = l.s.hit;
                    st.iso_resume = l.s.resume;
                    st.iso_vol = iv.vol;
                    st.iso_slot = iv.slot;
                    st.iso_level = l.s.level;
                    st.iso_side = l.s.side;
                    st.samples += samples;
                    return st;
                }
            } else {
                known = select(NONE, known_level, known_vol == iv.vol);
                side = known_side;
            }
            let next_l = lane_next(volume_at(iv.vol), iv, l, !started, known, side, st.seed, st.samples + samples, wo, wd);
            samples += next_l.reads;
            lanes[k] = next_l;
        }
        started = true;
    }
    st.samples += samples;
    return st;
}
