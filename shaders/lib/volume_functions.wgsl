// Volume sampling (dense and bricked atlases, LUTs, colour by a second volume), one march step
// (midpoint or pre-integrated), volume AO, and the segment walk over a volume's step grid that
// skips empty macrocells: what every march (lib/volume_march.wgsl, lib/iso_march.wgsl) and
// every shadow ray (lib/volume_transmittance.wgsl) is built from.
#import "lib/scene_bindings.wgsl"
#import "lib/counters.wgsl"
#import "lib/bvh_functions.wgsl"
#import "lib/random_functions.wgsl"
#import "lib/preintegration.wgsl"
#import "lib/march_types.wgsl"
#import "lib/stream_functions.wgsl"

// Pipeline-overridable: false compiles the isosurface / lit-DVR / self-shadowing march out (the renderer sets it
// from the scene). The megakernel's registers are sized for everything it contains, so a scene
// without isosurfaces or lit volumes must not carry that code: with it the plain 512^3 march ran
// 1.5-1.8x slower on an H200 (BENCHMARKS.md, run 5).
override HAS_ISO: bool = true;

// Pipeline-overridable: false compiles the isosurface crossings out (some instance is lit,
// self-shadowed or coloured, none has isosurface levels), so shading-only scenes do not carry
// the crossing, refinement and surface-shading code.
override HAS_ISO_LEVELS: bool = true;

// Pipeline-overridable: true marches with pre-integrated transfer functions (the renderer sets
// it from RenderSettings::preintegrate when the scene holds its tables); false keeps midpoint
// samples. Passes other than the primary one (AO, light atlas) keep the default.
override PREINT: bool = false;

// Pipeline-overridable: true in the light-grid pass (light_volume.wgsl, LightVolumePass): its
// shadow rays march at the scene block's light_step (the light grid cannot hold what a finer
// step resolves) and leave empty macrocells one at a time (so the grid does not depend on the
// walk setting); false in every other pass.
override LIGHT_GRID: bool = false;

// The step of the segment walk, as a fraction of each instance's reference length.
fn march_step() -> f32 {
    if LIGHT_GRID {
        return frame.light_step;
    }
    return frame.step_size;
}

// Pipeline-overridable: false compiles volume AO by rays per sample out (volume_ao then only reads
// the AO volume): the renderer sets it when AO is off or every volume has its AO volume in the
// atlas (the default, precomputed mode). SwiftShader runs the rays' loops masked at every step
// of every march even where no lane takes them (docs/web.md, Speed).
override AO_RAYS: bool = true;

// Pipeline-overridable: false compiles the bricked-volume path (page table, brick pool) out;
// the renderer sets it when no uploaded volume is bricked (crate::bricks).
override HAS_BRICKS: bool = true;

// The normalised value at texcoord tc of the texture a volume lives in (`kind`: VolumeInfo.atlas16,
// bits ATLAS_WIDE (R16Float, else R8Unorm), ATLAS_BRICKED (the brick pool, else the dense
// atlas) and ATLAS_F32 (the R32Float brick pool)), trilinear.
fn atlas_sample(kind: u32, tc: vec3<f32>) -> f32 {
    if HAS_BRICKS && (kind & ATLAS_BRICKED) != 0u {
        if (kind & ATLAS_F32) != 0u {
            return textureSampleLevel(bricks32, linear_clamp, tc, 0.0).r;
        }
        if (kind & ATLAS_WIDE) != 0u {
            return textureSampleLevel(bricks16, linear_clamp, tc, 0.0).r;
        }
        return textureSampleLevel(bricks, linear_clamp, tc, 0.0).r;
    }
    if (kind & ATLAS_WIDE) != 0u {
        return textureSampleLevel(atlas16, linear_clamp, tc, 0.0).r;
    }
    return textureSampleLevel(atlas, linear_clamp, tc, 0.0).r;
}

// One texel of that texture.
fn atlas_load(kind: u32, p: vec3<i32>) -> f32 {
    if HAS_BRICKS && (kind & ATLAS_BRICKED) != 0u {
        if (kind & ATLAS_F32) != 0u {
            return textureLoad(bricks32, p, 0).r;
        }
        if (kind & ATLAS_WIDE) != 0u {
            return textureLoad(bricks16, p, 0).r;
        }
        return textureLoad(bricks, p, 0).r;
    }
    if (kind & ATLAS_WIDE) != 0u {
        return textureLoad(atlas16, p, 0).r;
    }
    return textureLoad(atlas, p, 0).r;
}

fn atlas_dims(kind: u32) -> vec3<u32> {
    if (kind & ATLAS_WIDE) != 0u {
        return textureDimensions(atlas16);
    }
    return textureDimensions(atlas);
}

// First texel of brick-pool slot s.
fn pool_origin(vi: VolumeInfo, s: u32) -> vec3<u32> {
    let g = vec3<u32>(s % vi.pool_grid_x, (s / vi.pool_grid_x) % vi.pool_grid_y, s / (vi.pool_grid_x * vi.pool_grid_y));
    return g * (vi.brick_size + 1u);
}

// The page of brick b (brick coordinates) of a bricked volume: a pool slot, or PAGE_CONSTANT
// with the f16 texel value of a brick that is not resident.
fn brick_page(vi: VolumeInfo, b: vec3<u32>) -> u32 {
    return page_at(vi.page_first + b.x + vi.brick_dims.x * (b.y + vi.brick_dims.y * b.z));
}

fn page_constant(page: u32) -> f32 {
    return unpack2x16float(page & 0xffffu).x;
}

// Trilinear value of the brick in pool slot s at texel position `local` inside it (0 <= local <
// brick_size on each axis): its eight texels (the slot holds one more on each axis, the apron)
// blended with f32 weights fract(local) in a fixed order. Only brick-local values decide the
// weights, so a brick gives the same bits in every slot; the hardware filter's weights come from
// the pool texture coordinate, whose float rounding (and, on NVIDIA, 8-bit weight quantisation)
// depends on where the slot is. textureLoad of a unorm texel returns the normalised value the
// filter blends.
fn brick_trilinear(vi: VolumeInfo, s: u32, local: vec3<f32>) -> f32 {
    let top = vec3<f32>(f32(vi.brick_size) - 1.0);
    let i0 = clamp(floor(local), vec3<f32>(0.0), top);
    let f = clamp(local - i0, vec3<f32>(0.0), vec3<f32>(1.0));
    let a = vec3<i32>(pool_origin(vi, s)) + vec3<i32>(i0);
    let b = a + vec3<i32>(1);
    return trilinear_loads(vi.atlas16, a, b, f);
}

// The eight texels of the cell from texel a to texel b = a + 1 (clamped by the caller) of the
// texture `kind` names, blended with weights f in a fixed order (x, then y, then z). The loads
// share one call site: a compiler that inlines every call (Mesa's NIR) would otherwise copy
// atlas_load's five texture branches eight times per caller.
fn trilinear_loads(kind: u32, a: vec3<i32>, b: vec3<i32>, f: vec3<f32>) -> f32 {
    var c: array<f32, 8>;
    for (var i = 0u; i < 8u; i++) {
        let corner = vec3<u32>(i, i >> 1u, i >> 2u) & vec3<u32>(1u);
        c[i] = atlas_load(kind, select(a, b, corner != vec3<u32>(0u)));
    }
    let x00 = mix(c[0], c[1], f.x);
    let x10 = mix(c[2], c[3], f.x);
    let x01 = mix(c[4], c[5], f.x);
    let x11 = mix(c[6], c[7], f.x);
    return mix(mix(x00, x10, f.y), mix(x01, x11, f.y), f.z);
}

// Trilinear texel value of a bricked volume at unit position u: the brick holding the sample's
// lower texel, read from its slot (which holds one more voxel on each axis, so the filter's
// eight texels are all in it and seams match a dense texture), or the brick's constant. With
// ATLAS_SLOT_EXACT (streamed volumes) the shader filters (brick_trilinear), else the sampler.
fn brick_texel(vi: VolumeInfo, u: vec3<f32>) -> f32 {
    let dims = vec3<f32>(vi.dims);
    let x = clamp(u * dims - 0.5, vec3<f32>(0.0), dims - 1.0);
    let bs = f32(vi.brick_size);
    let b = min(vec3<u32>(x / bs), vi.brick_dims - vec3<u32>(1u));
    var hit = StreamHit(brick_page(vi, b), x - vec3<f32>(b) * bs);
    if (hit.page & (PAGE_CONSTANT | PAGE_FALLBACK)) == PAGE_FALLBACK {
        hit = stream_fallback(vi, u, b, hit.page); // streamed, not resident: a coarser level's
    }
    if (hit.page & PAGE_CONSTANT) != 0u {
        return page_constant(hit.page);
    }
    if (vi.atlas16 & ATLAS_SLOT_EXACT) != 0u {
        return brick_trilinear(vi, hit.page, hit.local);
    }
    let tc = (vec3<f32>(pool_origin(vi, hit.page)) + hit.local + 0.5) * vi.pool_inv_size;
    return atlas_sample(vi.atlas16, tc);
}

// The normalised (texel) value of a volume at unit position u, trilinear: dense or bricked.
fn volume_texel(vi: VolumeInfo, u: vec3<f32>) -> f32 {
    texel_reads += 1u;
    if HAS_BRICKS && (vi.atlas16 & ATLAS_BRICKED) != 0u {
        return brick_texel(vi, u);
    }
    return atlas_sample(vi.atlas16, atlas_coord(vi, u));
}

fn atlas_coord(vi: VolumeInfo, u: vec3<f32>) -> vec3<f32> {
    return clamp(vi.atlas_offset + u * vi.atlas_scale, vi.clamp_lo, vi.clamp_hi);
}

fn lut_lookup(vi: VolumeInfo, s: f32) -> vec4<f32> {
    return lut_lookup_in(vi, vi.lut_first, s);
}

// The LUT that starts at table row `first` (one of `vi`'s: its colour LUT, or its path-tracing
// albedo LUT, VolumeInfo.pt_albedo_first) at texel value s, mapped and filtered as lut_lookup.
fn lut_lookup_in(vi: VolumeInfo, first: u32, s: f32) -> vec4<f32> {
    table_reads += 1u;
    let n = frame.lut_size;
    let lc = clamp(s * vi.lut_scale + vi.lut_offset, 0.0, 1.0) * f32(n - 1u);
    let i0 = min(u32(lc), n - 2u);
    let f = lc - f32(i0);
    return mix(lut_at(first + i0), lut_at(first + i0 + 1u), f);
}

// Colour by a second volume (VolumeInfo.color_*, set when color_on != 0): the colour map's
// colour at the colouring volume's value (trilinear) at unit position u of this instance, the
// value mapped linearly from the range to the map's ends and clamped; `fallback` (the instance's
// own colour) where u lies outside the colouring volume's box. Called only where HAS_ISO.
fn color_by_volume(vi: VolumeInfo, u: vec3<f32>, fallback: vec3<f32>) -> vec3<f32> {
    let c = vi.color_ux * u.x + vi.color_uy * u.y + vi.color_uz * u.z + vi.color_u0;
    if any(c < vec3<f32>(0.0)) || any(c > vec3<f32>(1.0)) {
        return fallback;
    }
    let tc = clamp(vi.color_atlas_offset + c * vi.color_atlas_scale, vi.color_clamp_lo, vi.color_clamp_hi);
    let s = atlas_sample(vi.color_atlas16, tc);
    let lc = clamp(s * vi.color_lut_scale + vi.color_lut_offset, 0.0, 1.0) * f32(COLOR_LUT_SIZE - 1u);
    let i0 = min(u32(lc), COLOR_LUT_SIZE - 2u);
    let f = lc - f32(i0);
    let base = vi.color_lut_first;
    return mix(lut_at(base + i0).rgb, lut_at(base + i0 + 1u).rgb, f);
}

fn sample_volume(vi: VolumeInfo, u: vec3<f32>) -> Sample {
    return sample_value(vi, volume_texel(vi, u));
}

// The transfer function's colour and extinction per world length at texel value s.
fn sample_value(vi: VolumeInfo, s: f32) -> Sample {
    let c = lut_lookup(vi, s);
    return Sample(c.rgb, c.a * vi.inv_reference_length);
}

// Step [t0, t1) of the unit-space ray (uo, ud): its colour and extinction per world length,
// pre-integrated between the values at its two ends (PREINT; the front is the last step's back
// when that step ended at t0) or sampled at its midpoint.
fn step_sample(vi: VolumeInfo, uo: vec3<f32>, ud: vec3<f32>, t0: f32, t1: f32, f: StepFront) -> StepSample {
    if PREINT {
        var front = f.value;
        var reads = 1u;
        if t0 != f.t {
            front = volume_texel(vi, uo + ud * t0);
            reads += 1u;
        }
        let back = volume_texel(vi, uo + ud * t1);
        let e = preint_segment(vi, front, back, t1 - t0);
        return StepSample(Sample(e.rgb, e.a), StepFront(back, t1), reads);
    }
    return StepSample(sample_volume(vi, uo + ud * (0.5 * (t0 + t1))), f, 1u);
}

// The optical depth of step [t0, t1) as step_sample integrates it (shadow rays: extinction only).
fn step_depth(vi: VolumeInfo, uo: vec3<f32>, ud: vec3<f32>, t0: f32, t1: f32, f: StepFront) -> StepDepth {
    shadow_steps += 1u;
    if PREINT {
        var front = f.value;
        if t0 != f.t {
            front = volume_texel(vi, uo + ud * t0);
        }
        let back = volume_texel(vi, uo + ud * t1);
        return StepDepth(preint_segment_sigma(vi, front, back) * (t1 - t0), StepFront(back, t1));
    }
    return StepDepth(sample_volume(vi, uo + ud * (0.5 * (t0 + t1))).sigma * (t1 - t0), f);
}

// Volume AO factor (1 = unoccluded) at unit position u of instance `vol`: from the precomputed
// AO volume when there is one, else by marching AO rays now (all directions, or a few random
// ones per frame when progressive).
fn volume_ao(vol: u32, vi: VolumeInfo, u: vec3<f32>, seed: u32) -> f32 {
    if (frame.flags & FLAG_AO) == 0u {
        return 1.0;
    }
    if (frame.flags & FLAG_AO_VOLUME_TEX) != 0u && vi.ao_slot != NONE {
        let tc = clamp(vi.ao_offset + u * vi.ao_scale, vi.ao_lo, vi.ao_hi);
        table_reads += 1u;
        return 1.0 - frame.ao_strength * textureSampleLevel(ao_atlas, linear_clamp, tc, 0.0).r;
    }
    if !AO_RAYS {
        return 1.0; // not reached: without AO_RAYS every volume reads its AO volume above
    }
    let progressive = (view.flags & FLAG_AO_PROGRESSIVE) != 0u;
    if progressive {
        return 1.0 - frame.ao_strength * volume_occlusion_random(vi, u, view.ao_directions_per_frame, seed);
    }
    return 1.0 - frame.ao_strength * volume_occlusion(vi, u, frame.ao_directions, 0.0);
}

// Occlusion along one voxel-space direction `dir` from unit position u.
fn occlusion_along(vi: VolumeInfo, u: vec3<f32>, dir: vec3<f32>) -> f32 {
    let nsteps = frame.ao_steps;
    let step_vox = frame.ao_radius_voxels / f32(nsteps);
    let du = dir * (step_vox / vec3<f32>(vi.dims));
    var tau = 0.0;
    for (var k = 0u; k < nsteps; k++) {
        let p = u + du * (f32(k) + 0.5);
        if any(p < vec3<f32>(0.0)) || any(p > vec3<f32>(1.0)) {
            break;
        }
        let s = volume_texel(vi, p);
        tau += lut_lookup(vi, s).a;
    }
    return 1.0 - exp(-tau * step_vox);
}

// Monte Carlo estimate with `ndir` uniformly random directions (progressive refinement: the mean
// over frames converges to the full integral as 1/sqrt(frames * ndir)).
fn volume_occlusion_random(vi: VolumeInfo, u: vec3<f32>, ndir: u32, seed: u32) -> f32 {
    var s = seed;
    var occ = 0.0;
    for (var i = 0u; i < ndir; i++) {
        let z = 1.0 - 2.0 * rand01(&s);
        let phi = 6.283185307179586 * rand01(&s);
        let r = sqrt(max(0.0, 1.0 - z * z));
        occ += occlusion_along(vi, u, vec3<f32>(r * cos(phi), r * sin(phi), z));
    }
    return occ / f32(ndir);
}

// Hernell et al. 2010 local AO: for a sample, rays in `ndir` directions march a radius of R
// voxels (frame.ao_radius_voxels, in frame.ao_steps steps) through the volume accumulating the transfer
// function's opacity; the result is the mean opacity over directions (0 = unoccluded). Defined in
// voxel space, so it does not depend on the instance transform. `rot` rotates the spherical
// Fibonacci direction set (random per frame and pixel when progressive).
fn volume_occlusion(vi: VolumeInfo, u: vec3<f32>, ndir: u32, rot: f32) -> f32 {
    var occ = 0.0;
    for (var i = 0u; i < ndir; i++) {
        occ += occlusion_along(vi, u, fibonacci_sphere(i, ndir, rot));
    }
    return occ / f32(ndir);
}

// Macrocells examined by the skipping walks of this invocation (walk_next, for every march and
// shadow ray): primary.wgsl adds it to the statistics counter once per workgroup. Private
// variables start at zero in every invocation.
var<private> cells_visited: u32;

// The macrocell holding unit position u of instance vi.
fn macrocell_cell(vi: VolumeInfo, u: vec3<f32>) -> vec3<u32> {
    let mcs = f32(frame.macrocell_size);
    let c = vec3<i32>(floor(u * vec3<f32>(vi.dims) / mcs));
    return vec3<u32>(clamp(c, vec3<i32>(0), vec3<i32>(vi.mc_dims) - vec3<i32>(1)));
}

// Largest extinction (per reference length) the transfer function gives any value in cell c,
// > 0 for an occupied cell; <= 0 for an empty one, where -value is the Chebyshev distance in
// cells to the nearest occupied cell of the instance's grid (1 ..= MACROCELL_DISTANCE_CAP;
// shaders/macrocell_distance.wgsl), so every cell within distance - 1 of it is empty too.
fn macrocell_sigma(vi: VolumeInfo, c: vec3<u32>) -> f32 {
    let idx = vi.first_macrocell + c.x + vi.mc_dims.x * (c.y + vi.mc_dims.y * c.z);
    return bitcast<f32>(macrocell_at(idx));
}

// Adaptive step: how many base steps one step may span in a cell whose extinction is at most
// sigma_ref (per reference length): the largest power of two up to MAX_STEP_MULT for which one
// step's optical depth stays within frame.adaptive_depth (0: adaptive step off). Low-opacity cells
// are marched coarser, and no step there composites more than that opacity.
const MAX_STEP_MULT: f32 = 8.0;

fn step_multiplier(vi: VolumeInfo, sigma_ref: f32, dt: f32) -> f32 {
    let tau = frame.adaptive_depth;
    let depth = sigma_ref * vi.inv_reference_length * dt;
    if tau <= 0.0 || depth * 2.0 > tau {
        return 1.0;
    }
    return min(MAX_STEP_MULT, exp2(floor(log2(tau / depth))));
}

// Parametric exit of the ray (unit space uo + t * ud) from the cube of macrocells within Chebyshev distance r of cell c,
// clipped to the grid (r = 0: the cell itself; its faces are computed exactly as the cell's).
fn macrocell_cube_exit(vi: VolumeInfo, c: vec3<u32>, r: u32, uo: vec3<f32>, ud: vec3<f32>) -> f32 {
    let mcs = f32(frame.macrocell_size);
    let dims = vec3<f32>(vi.dims);
    let c_lo = vec3<u32>(max(vec3<i32>(c) - vec3<i32>(i32(r)), vec3<i32>(0)));
    let c_hi = min(c + vec3<u32>(r + 1u), vi.mc_dims);
    let lo = vec3<f32>(c_lo) * mcs / dims;
    let hi = min(vec3<f32>(c_hi) * mcs / dims, vec3<f32>(1.0));
    let inv = vec3<f32>(safe_inverse(ud.x), safe_inverse(ud.y), safe_inverse(ud.z));
    let a = (lo - uo) * inv;
    let b = (hi - uo) * inv;
    let m = max(a, b);
    return min(min(m.x, m.y), m.z);
}

// How far the walk may leave an empty cell whose macrocell value is sigma_cell (<= 0) in one
// step: the Chebyshev radius of the empty cube around it (distance - 1) with the distance walk
// (FLAG_DISTANCE_WALK), 0 (the cell alone) with the cell-by-cell walk.
fn empty_cube_radius(sigma_cell: f32) -> u32 {
    if LIGHT_GRID || (frame.flags & FLAG_DISTANCE_WALK) == 0u || sigma_cell >= 0.0 {
        return 0u;
    }
    return u32(max(-sigma_cell, 1.0)) - 1u;
}

fn walk_begin(vi: VolumeInfo, iv: Interval, wo: vec3<f32>, wd: vec3<f32>, a: f32, b: f32) -> SegmentWalk {
    let inst = volume_instance_at(iv.slot);
    var w: SegmentWalk;
    w.uo = xform_point(inst.world_to_object, wo);
    w.ud = xform_vector(inst.world_to_object, wd);
    w.dt = march_step() * vi.reference_length;
    w.anchor = iv.t0;
    w.t_end = min(b, iv.t1);
    w.t = max(a, iv.t0);
    w.end = w.t;
    w.cell_until = -INF;
    w.mult = 1.0;
    w.cell_grid_end = INF;
    return w;
}

// Moves to the next step to sample, [w.t, w.end), past empty macrocells; w.t >= w.t_end when the
// segment is done.
fn walk_next(vi: VolumeInfo, w_in: SegmentWalk) -> SegmentWalk {
    var w = w_in;
    let ess = (frame.flags & FLAG_ESS) != 0u;
    loop {
        if w.t >= w.t_end {
            break;
        }
        if ess && w.t >= w.cell_until {
            let c = macrocell_cell(vi, w.uo + w.ud * w.t);
            cells_visited += 1u;
            let sigma_cell = macrocell_sigma(vi, c);
            w.mult = 1.0;
            // The exit of the cell, or of the empty cube around an empty one: one call for
            // both (an adapter that runs both branches under a lane mask pays for each copy).
            let exit = macrocell_cube_exit(vi, c, empty_cube_radius(sigma_cell), w.uo, w.ud);
            if sigma_cell <= 0.0 {
                // Leave the empty cell, or with the distance walk the whole empty cube around
                // it, at the last grid point before its exit.
                let snapped = w.anchor + floor((min(exit, w.t_end) - w.anchor) / w.dt) * w.dt;
                if snapped > w.t {
                    w.t = snapped;
                    continue;
                }
                w.cell_until = w.t; // exit within this step: march it and look again after
            } else {
                w.cell_until = exit;
                w.mult = step_multiplier(vi, sigma_cell, w.dt);
                w.cell_grid_end = w.anchor + ceil((exit - w.anchor) / w.dt) * w.dt;
            }
        }
        let k = floor((w.t - w.anchor) / w.dt);
        w.end = min(w.anchor + (k + w.mult) * w.dt, w.t_end);
        if w.mult > 1.0 {
            w.end = min(w.end, max(w.cell_grid_end, w.anchor + (k + 1.0) * w.dt));
        }
        if w.end <= w.t {
            w.end = min(w.t + w.dt, w.t_end);
        }
        break;
    }
    return w;
}
