// Isosurface helpers: the exact trilinear field, level crossings and their refinement, the
// surfaces' opacity and the field's gradient (also the normal of lit DVR). How the march finds
// and refines crossings: lib/iso_march.wgsl.
#import "lib/scene_bindings.wgsl"
#import "lib/volume_functions.wgsl"

// Bracket width at which a crossing counts as found, in voxels (the error of the hit point is
// at most this, along the ray).
const ISO_TOL: f32 = 5.0e-4;

// Shadow rays ignore crossings closer than this to their origin (voxels): the surface they leave.
const ISO_SHADOW_START: f32 = 0.25;

// Trilinear interpolation with f32 weights from the eight texels around unit position u, with
// the sampler's addressing (texel centres at (i + 0.5) / dims, clamped to the edge texels).
fn volume_value_exact(vi: VolumeInfo, u: vec3<f32>) -> f32 {
    let dims = vec3<f32>(vi.dims);
    let p = clamp(u * dims - 0.5, vec3<f32>(0.0), dims - 1.0);
    let top = vec3<i32>(vi.dims) - vec3<i32>(1);
    let i0 = min(vec3<i32>(floor(p)), top);
    let f = p - vec3<f32>(i0);
    let i1 = min(i0 + vec3<i32>(1), top);
    var base = vec3<i32>(0);
    if HAS_BRICKS && (vi.atlas16 & ATLAS_BRICKED) != 0u {
        // The brick holding i0; its slot also holds i0 + 1 (the apron).
        let bs = i32(vi.brick_size);
        let b = min(i0 / bs, vec3<i32>(vi.brick_dims) - vec3<i32>(1));
        let page = brick_page(vi, vec3<u32>(b));
        if (page & PAGE_CONSTANT) != 0u {
            return page_constant(page);
        }
        if (page & PAGE_FALLBACK) != 0u {
            return brick_texel(vi, u); // streamed, not resident: the coarser level's (filtered)
        }
        base = vec3<i32>(pool_origin(vi, page)) - b * bs;
    } else {
        base = vec3<i32>(round(vi.atlas_offset * vec3<f32>(atlas_dims(vi.atlas16))));
    }
    return trilinear_loads(vi.atlas16, base + i0, base + i1, f);
}

// Bit k set when texel value v is at or above the instance's level k.
fn iso_above(vi: VolumeInfo, v: f32) -> u32 {
    var m = 0u;
    for (var k = 0u; k < vi.iso_count; k++) {
        if v >= iso_at(vi.iso_first + k).texel {
            m |= 1u << k;
        }
    }
    return m;
}

// The crossing of `level` (texel units) in [t0, t1] of the unit-space ray (uo, ud), refined on
// the exact trilinear field until the bracket is at most `tol` (world t): (t of the crossing,
// the bracket's far end, which lies beyond the crossing on the exact field).
fn iso_refine(vi: VolumeInfo, uo: vec3<f32>, ud: vec3<f32>, level: f32, t0: f32, t1: f32, tol: f32) -> vec2<f32> {
    var a = t0;
    var b = t1;
    var fa = volume_value_exact(vi, uo + ud * a) - level;
    var fb = volume_value_exact(vi, uo + ud * b) - level;
    if (fa >= 0.0) == (fb >= 0.0) {
        // The texture unit saw a crossing that the exact field does not have (its weights are
        // coarser): the end nearer the level.
        return vec2<f32>(select(b, a, abs(fa) < abs(fb)), b);
    }
    var last = 0u; // which end moved last: 1 = a, 2 = b (Illinois: halve the other end's value)
    for (var i = 0u; i < 40u; i++) {
        if b - a <= tol {
            break;
        }
        var m = (a * fb - b * fa) / (fb - fa);
        if !(m > a && m < b) {
            m = 0.5 * (a + b);
        }
        let fm = volume_value_exact(vi, uo + ud * m) - level;
        if (fm >= 0.0) == (fa >= 0.0) {
            a = m;
            fa = fm;
            if last == 1u {
                fb *= 0.5;
            }
            last = 1u;
        } else {
            b = m;
            fb = fm;
            if last == 2u {
                fa *= 0.5;
            }
            last = 2u;
        }
    }
    return vec2<f32>(0.5 * (a + b), b);
}

// Opacity of isosurface `k` (index into `isos`), as triangles see it (1 with transparency off).
fn iso_opacity(k: u32) -> f32 {
    return select(1.0, material_at(iso_at(k).material).opacity, (frame.flags & FLAG_TRANSPARENCY) != 0u);
}

// World-space gradient direction of the field (towards higher values) at unit position u of a
// volume instance, by central differences one voxel apart (the per-cell interpolation error
// cancels to first order at that spacing). Zero where the field is flat.
fn iso_gradient(vi: VolumeInfo, inst: Instance, u: vec3<f32>) -> vec3<f32> {
    let dims = vec3<f32>(vi.dims);
    let d = 1.0 / dims;
    // The six samples through one call site, in the order +x, -x, +y, -y, +z, -z (a compiler
    // that inlines every call would otherwise copy the volume read six times).
    var v: array<f32, 6>;
    for (var i = 0u; i < 6u; i++) {
        let k = i >> 1u;
        var e = vec3<f32>(0.0);
        e[k] = select(d[k], -d[k], (i & 1u) != 0u);
        v[i] = volume_texel(vi, u + e);
    }
    let g = vec3<f32>(v[0] - v[1], v[2] - v[3], v[4] - v[5]) * (0.5 * dims);
    // Unit-space gradient to world: transpose(W2O) * g.
    return inst.world_to_object[0].xyz * g.x + inst.world_to_object[1].xyz * g.y + inst.world_to_object[2].xyz * g.z;
}
