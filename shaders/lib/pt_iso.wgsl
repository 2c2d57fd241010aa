// Isosurfaces for the path tracer: the first level crossing along a path segment (a surface hit
// like a triangle's, shaded with the isosurface's material) and the transmittance of the
// isosurfaces along a shadow ray.
//
// The search walks each volume box on the direct march's own step grid (walk_begin / walk_next:
// the same anchor at the box entry, the same skipping, and macrocells holding a level are never
// skipped, ISO_CELL_SIGMA), reads the value at every step end and finds a crossing where the
// "at or above level k" mask changes between two consecutive step ends, then refines it on the
// exact trilinear field (iso_refine, ISO_TOL voxels), as lib/iso_march.wgsl does. So a camera
// ray finds every crossing the direct pass shows, at the same place; what both can miss is a
// feature thinner than one step (the field dipping through a level and back between two step
// ends).
//
// A segment that starts on an isosurface (a path leaving a hit, a shadow ray from it) knows which
// side of that level it leaves into (IsoStart): its first step takes that side instead of the
// field at its origin, which lies within the refinement's tolerance of the level and could read
// either side (the direct march resumes behind a crossing the same way).
//
// HAS_ISO_LEVELS (lib/volume_functions.wgsl) compiles the search out of scenes without levels.
#import "lib/scene_bindings.wgsl"
#import "lib/bvh_functions.wgsl"
#import "lib/volume_functions.wgsl"
#import "lib/march_types.wgsl"
#import "lib/iso_functions.wgsl"
#import "lib/shading_functions.wgsl"

// A crossing on a segment: its t (INF: none), volume (VolumeInfo index), slot in
// volume_instances and level (index into `isos`).
struct IsoHit {
    t: f32,
    vol: u32,
    slot: u32,
    level: u32,
};

fn no_iso_hit() -> IsoHit {
    return IsoHit(INF, NONE, NONE, NONE);
}

// The level a segment starts on (NONE: none) and the side it leaves into (1: at or above).
struct IsoStart {
    level: u32,
    side: u32,
};

fn iso_start_none() -> IsoStart {
    return IsoStart(NONE, 0u);
}

// The start of a segment in direction d leaving level `level` whose field gradient points along
// `up` (towards higher values).
fn iso_start_leaving(level: u32, up: vec3<f32>, d: vec3<f32>) -> IsoStart {
    return IsoStart(level, select(0u, 1u, dot(up, d) > 0.0));
}

// The level mask at the start of a walk's step: read at w.t; on the segment's first step of the
// box the start level (if it is one of this instance's) takes its known side.
fn iso_mask_at(vi: VolumeInfo, w: SegmentWalk, first: bool, start: IsoStart) -> u32 {
    var above = iso_above(vi, volume_texel(vi, w.uo + w.ud * w.t));
    if first && start.level != NONE && start.level >= vi.iso_first && start.level < vi.iso_first + vi.iso_count {
        let bit = 1u << (start.level - vi.iso_first);
        above = (above & ~bit) | select(0u, bit, start.side != 0u);
    }
    return above;
}

// The first crossing in volume box `iv` over [a, b] of the world ray (wo, wd).
fn iso_first_in(iv: Interval, wo: vec3<f32>, wd: vec3<f32>, a: f32, b: f32, start: IsoStart) -> IsoHit {
    let vi = volume_at(iv.vol);
    if vi.iso_count == 0u {
        return no_iso_hit();
    }
    var w = walk_begin(vi, iv, wo, wd, a, b);
    let t_first = w.t;
    var prev_end = -INF;
    var above = 0u;
    for (var guard = 0u; guard < 1000000u; guard++) {
        w = walk_next(vi, w);
        if w.t >= w.t_end {
            break;
        }
        if w.t != prev_end {
            above = iso_mask_at(vi, w, w.t == t_first, start);
        }
        let above_end = iso_above(vi, volume_texel(vi, w.uo + w.ud * w.end));
        let changed = above ^ above_end;
        if changed != 0u {
            // The earliest among the levels crossed in this step.
            let tol = ISO_TOL / vi.inv_reference_length;
            var best = IsoHit(INF, iv.vol, iv.slot, NONE);
            for (var k = 0u; k < vi.iso_count; k++) {
                if (changed & (1u << k)) != 0u {
                    let c = iso_refine(vi, w.uo, w.ud, iso_at(vi.iso_first + k).texel, w.t, w.end, tol);
                    if c.x < best.t {
                        best.t = c.x;
                        best.level = vi.iso_first + k;
                    }
                }
            }
            return best;
        }
        above = above_end;
        prev_end = w.end;
        w.t = w.end;
    }
    return no_iso_hit();
}

// The transmittance of the isosurfaces of volume box `iv` over [a, b]: every crossing of level k
// passes 1 - its opacity (iso_opacity: 0 for an opaque one, and with transparency off).
fn iso_transmittance_in(iv: Interval, wo: vec3<f32>, wd: vec3<f32>, a: f32, b: f32, start: IsoStart) -> f32 {
    let vi = volume_at(iv.vol);
    if vi.iso_count == 0u {
        return 1.0;
    }
    var w = walk_begin(vi, iv, wo, wd, a, b);
    let t_first = w.t;
    var prev_end = -INF;
    var above = 0u;
    var tr = 1.0;
    for (var guard = 0u; guard < 1000000u; guard++) {
        w = walk_next(vi, w);
        if w.t >= w.t_end {
            break;
        }
        if w.t != prev_end {
            above = iso_mask_at(vi, w, w.t == t_first, start);
        }
        let above_end = iso_above(vi, volume_texel(vi, w.uo + w.ud * w.end));
        let changed = above ^ above_end;
        for (var k = 0u; k < vi.iso_count; k++) {
            if (changed & (1u << k)) != 0u {
                tr *= 1.0 - iso_opacity(vi.iso_first + k);
            }
        }
        if tr <= 0.0 {
            return 0.0;
        }
        above = above_end;
        prev_end = w.end;
        w.t = w.end;
    }
    return tr;
}

// The first isosurface crossing along (o, d) before tmax (t = INF: none), box list window by
// window as media_collision walks it.
fn iso_first_hit(o: vec3<f32>, d: vec3<f32>, tmax: f32, start: IsoStart) -> IsoHit {
    var best = no_iso_hit();
    if !HAS_ISO_LEVELS {
        return best;
    }
    var a = 0.0;
    for (var guard = 0u; guard < 100000u; guard++) {
        let ivs = volume_intervals(o, d, 0.0, tmax, a);
        let b = min(tmax, ivs.t_trunc);
        for (var i = 0u; i < ivs.n; i++) {
            let h = iso_first_in(ivs.iv[i], o, d, a, min(b, best.t), start);
            if h.t < best.t {
                best = h;
            }
        }
        if b >= tmax || best.t < INF {
            break;
        }
        a = b;
    }
    return best;
}

// The isosurfaces' transmittance along (o, d) up to tmax (product over boxes).
fn iso_transmittance(o: vec3<f32>, d: vec3<f32>, tmax: f32, start: IsoStart) -> f32 {
    if !HAS_ISO_LEVELS {
        return 1.0;
    }
    var tr = 1.0;
    var a = 0.0;
    for (var guard = 0u; guard < 100000u; guard++) {
        let ivs = volume_intervals(o, d, 0.0, tmax, a);
        let b = min(tmax, ivs.t_trunc);
        for (var i = 0u; i < ivs.n; i++) {
            tr *= iso_transmittance_in(ivs.iv[i], o, d, a, b, start);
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

// The surface point of crossing h of the ray (o, d): normal from the field's gradient (facing
// the ray), the isosurface's material and colour (from the colouring volume when the instance is
// coloured by one), as lib/iso_shading.wgsl makes it for the direct integrator; and (up) the
// gradient's direction, towards higher values (-d where the field is flat).
struct IsoPoint {
    sp: SurfacePoint,
    up: vec3<f32>,
};

fn iso_point(h: IsoHit, o: vec3<f32>, d: vec3<f32>) -> IsoPoint {
    let inst = volume_instance_at(h.slot);
    let vi = volume_at(h.vol);
    var r: IsoPoint;
    r.sp.p = o + d * h.t;
    let u = xform_point(inst.world_to_object, r.sp.p);
    let g = iso_gradient(vi, inst, u);
    let len = length(g);
    r.up = select(-d, g / len, len > 0.0);
    r.sp.n = select(r.up, -r.up, dot(r.up, d) > 0.0);
    r.sp.ng = r.sp.n;
    r.sp.mat = iso_at(h.level).material;
    r.sp.albedo = material_at(r.sp.mat).diffuse;
    if HAS_ISO && vi.color_on != 0u {
        r.sp.albedo = color_by_volume(vi, u, r.sp.albedo);
    }
    return r;
}
