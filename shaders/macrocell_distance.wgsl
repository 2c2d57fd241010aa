// Distance to occupied per empty macrocell, for the distance walk (walk_next in
// shaders/lib/volume_functions.wgsl). Run after classify_main on one instance's cells (the
// MacrocellJob's first_cell and mc_dims). Each empty cell gets the Chebyshev distance d, in
// cells, to the nearest occupied cell (macrocell value > 0), capped at MACROCELL_DISTANCE_CAP,
// and stores -d as f32 bits: values <= 0 stay "empty" to every reader, and all cells within
// distance d - 1 of it are empty, so a ray may leave that (2d - 1)^3 cube in one step.
//
// The Chebyshev distance transform is separable because max distributes over min:
//   d(c) = min_oz max(|cz - oz|, min_oy max(|cy - oy|, min_ox { |cx - ox| : o occupied })),
// so three 1D passes (x, then y, then z) compute it exactly. Each looks only within the cap
// along its axis: terms farther than the cap exceed it, and capping every input at the cap
// leaves min(d, cap) unchanged. tests/skip_walk.rs checks it against a brute-force search.

#import "gen/shared.wgsl"

@group(0) @binding(0) var<storage, read_write> cells: array<u32>;
// 2 x the instance's cell count: the x pass's result, then the y pass's.
@group(0) @binding(1) var<storage, read_write> scratch: array<u32>;
@group(0) @binding(2) var<uniform> job: MacrocellJob;

fn cell_count() -> u32 {
    return job.mc_dims.x * job.mc_dims.y * job.mc_dims.z;
}

fn cell_coord(c: u32) -> vec3<u32> {
    let m = job.mc_dims;
    return vec3<u32>(c % m.x, (c / m.x) % m.y, c / (m.x * m.y));
}

fn cell_index(p: vec3<u32>) -> u32 {
    return p.x + job.mc_dims.x * (p.y + job.mc_dims.y * p.z);
}

fn occupied(c: u32) -> bool {
    return bitcast<f32>(cells[job.first_cell + c]) > 0.0;
}

// The cells along `axis` (0, 1, 2) within the cap of p: [lo, hi] on that axis.
fn window(p: vec3<u32>, axis: u32) -> vec2<u32> {
    let v = p[axis];
    let lo = u32(max(i32(v) - i32(MACROCELL_DISTANCE_CAP), 0));
    let hi = min(v + MACROCELL_DISTANCE_CAP, job.mc_dims[axis] - 1u);
    return vec2<u32>(lo, hi);
}

fn cell_id(gid: vec3<u32>) -> u32 {
    return gid.x + gid.y * (65535u * 64u);
}

@compute @workgroup_size(64, 1, 1)
fn distance_x(@builtin(global_invocation_id) gid: vec3<u32>) {
    let c = cell_id(gid);
    if c >= cell_count() {
        return;
    }
    let p = cell_coord(c);
    let win = window(p, 0u);
    var best = MACROCELL_DISTANCE_CAP;
    for (var x = win.x; x <= win.y; x++) {
        if occupied(cell_index(vec3<u32>(x, p.y, p.z))) {
            best = min(best, u32(abs(i32(x) - i32(p.x))));
        }
    }
    scratch[c] = best;
}

@compute @workgroup_size(64, 1, 1)
fn distance_y(@builtin(global_invocation_id) gid: vec3<u32>) {
    let c = cell_id(gid);
    let n = cell_count();
    if c >= n {
        return;
    }
    let p = cell_coord(c);
    let win = window(p, 1u);
    var best = MACROCELL_DISTANCE_CAP;
    for (var y = win.x; y <= win.y; y++) {
        let dy = u32(abs(i32(y) - i32(p.y)));
        best = min(best, max(dy, scratch[cell_index(vec3<u32>(p.x, y, p.z))]));
    }
    scratch[n + c] = best;
}

@compute @workgroup_size(64, 1, 1)
fn distance_z(@builtin(global_invocation_id) gid: vec3<u32>) {
    let c = cell_id(gid);
    let n = cell_count();
    if c >= n || occupied(c) {
        return;
    }
    let p = cell_coord(c);
    let win = window(p, 2u);
    var best = MACROCELL_DISTANCE_CAP;
    for (var z = win.x; z <= win.y; z++) {
        let dz = u32(abs(i32(z) - i32(p.z)));
        best = min(best, max(dz, scratch[n + cell_index(vec3<u32>(p.x, p.y, z))]));
    }
    // An empty cell is at distance >= 1 from every occupied one.
    cells[job.first_cell + c] = bitcast<u32>(-f32(max(best, 1u)));
}
