// Macrocell grid for empty-space skipping, built on the GPU.
// `minmax_main`: per macrocell of one volume, the texel range over its voxels plus a one-voxel
// apron (the support of trilinear samples taken inside the cell). Run once per volume upload.
// `classify_main`: per macrocell of one volume instance, the largest extinction (LUT sigma per
// reference length, as f32 bits) that any value in its range has under the instance's transfer
// function (the LUT range padded by one entry for linear filtering): 0 = empty, skipped; the
// marcher also sizes its adaptive step from it. Run whenever that transfer function changes.
// These passes write buffers that the scene group binds read-only, so they use their own group.

#import "gen/shared.wgsl"

// Extinction bound stored for a cell that holds an isosurface level (ISO_CELL_SIGMA in
// volume_functions.wgsl): never skipped, and so large that the adaptive step stays at the base step.
const ISO_CELL_SIGMA: f32 = 1.0e20;

@group(0) @binding(0) var atlas: texture_3d<f32>;
@group(0) @binding(1) var<storage, read_write> minmax: array<vec2<f32>>;
// read_write only because `luts` and `cells` are parts of one buffer (the packed scene tables,
// crates/vrt-gpu/src/scene_gpu/pack.rs) and WebGPU forbids one buffer read-only and writable
// in one dispatch; this pass only reads it.
@group(0) @binding(2) var<storage, read_write> luts: array<vec4<f32>>;
@group(0) @binding(3) var<storage, read_write> cells: array<u32>;
@group(0) @binding(4) var<uniform> job: MacrocellJob;

fn cell_coord(c: u32) -> vec3<u32> {
    let m = job.mc_dims;
    return vec3<u32>(c % m.x, (c / m.x) % m.y, c / (m.x * m.y));
}

@compute @workgroup_size(64, 1, 1)
fn minmax_main(@builtin(global_invocation_id) gid: vec3<u32>) {
    let count = job.mc_dims.x * job.mc_dims.y * job.mc_dims.z;
    let c = gid.x + gid.y * (65535u * 64u);
    if c >= count {
        return;
    }
    let cc = cell_coord(c);
    let ms = job.macrocell_size;
    let n = vec3<i32>(job.dims);
    let lo = max(vec3<i32>(cc * ms) - vec3<i32>(1), vec3<i32>(0));
    let hi = min(vec3<i32>((cc + 1u) * ms), n - vec3<i32>(1));
    var mn = 3.0e38;
    var mx = -3.0e38;
    for (var z = lo.z; z <= hi.z; z++) {
        for (var y = lo.y; y <= hi.y; y++) {
            for (var x = lo.x; x <= hi.x; x++) {
                let v = textureLoad(atlas, vec3<i32>(x, y, z + i32(job.atlas_z)), 0).r;
                mn = min(mn, v);
                mx = max(mx, v);
            }
        }
    }
    minmax[job.first_minmax + c] = vec2<f32>(mn, mx);
}

@compute @workgroup_size(64, 1, 1)
fn classify_main(@builtin(global_invocation_id) gid: vec3<u32>) {
    let count = job.mc_dims.x * job.mc_dims.y * job.mc_dims.z;
    let c = gid.x + gid.y * (65535u * 64u);
    if c >= count {
        return;
    }
    let mm = minmax[job.first_minmax + c];
    let n = job.lut_size;
    let top = f32(n - 1u);
    let l0 = clamp(mm.x * job.lut_scale + job.lut_offset, 0.0, 1.0) * top;
    let l1 = clamp(mm.y * job.lut_scale + job.lut_offset, 0.0, 1.0) * top;
    let i0 = u32(floor(min(l0, l1)));
    let i1 = min(u32(ceil(max(l0, l1))), n - 1u);
    let base = job.lut_first;
    var sigma_max = 0.0;
    for (var i = i0; i <= i1; i++) {
        sigma_max = max(sigma_max, luts[base + i].a);
    }
    for (var k = 0u; k < job.iso_count; k++) {
        let level = job.iso_levels[k / 4u][k % 4u];
        if mm.x <= level && level <= mm.y {
            sigma_max = ISO_CELL_SIGMA;
        }
    }
    // LUT extinctions are >= +0.0 (scene_gpu::lut_entries), so an empty cell stores 0u.
    cells[job.first_cell + c] = bitcast<u32>(sigma_max);
}
