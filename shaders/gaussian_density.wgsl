// Gaussian molecular surface density (vrt_core::molecule::surface, VMD QuickSurf's idea): every
// voxel of one z slab sums the Gaussians of the atoms within their cutoff. The atoms come sorted
// by the cell of a coarse grid built on the CPU (passes/gaussian_density.rs: cells of half the
// largest cutoff, x fastest), so one voxel reads, for each (y, z) row of the cells within reach,
// one contiguous run of atoms: cell_start[first cell] .. cell_start[last cell + 1].
// The sum is the CPU reference's (surface.rs `fill_cpu`): exp(d^2 * inv) - tail within the
// cutoff, with d = (lo + index * spacing) - centre in the same order of operations.

#import "gen/shared.wgsl"

// The job uniform; its layout is checked against the Rust `DensityJob` (passes/gaussian_density.rs)
// by tests/gaussian_density_gpu.rs. Declared here rather than in gen/shared.wgsl so the shared
// prelude, and with it every other pass's compiled pipeline, stays as it is.
struct DensityJob {
    // World position of voxel (0, 0, 0) and the voxel spacing.
    lo: vec3<f32>,
    spacing: f32,
    // Grid size in voxels and the first z slice of this slab.
    dims: vec3<u32>,
    z_first: u32,
    // Cell grid size and the voxels of this slab.
    cell_dims: vec3<u32>,
    slab_voxels: u32,
    // Cell edge (Å), the largest cutoff distance, the smallest exponent summed (-CUTOFF^2 / 2)
    // and each Gaussian's value at its cutoff.
    cell_size: f32,
    reach: f32,
    min_exponent: f32,
    tail: f32,
}

// Per atom: centre and -1 / (2 sigma^2).
@group(0) @binding(0) var<storage, read> atoms: array<vec4<f32>>;
@group(0) @binding(1) var<storage, read> cell_start: array<u32>;
@group(0) @binding(2) var<storage, read_write> density: array<f32>;
@group(0) @binding(3) var<uniform> job: DensityJob;
// Per cell: 1 where an atom is within two cells (the reach of its voxels), else 0.
@group(0) @binding(4) var<storage, read> near: array<u32>;

@compute @workgroup_size(64, 1, 1)
fn main(@builtin(global_invocation_id) gid: vec3<u32>) {
    let v = gid.x + gid.y * (65535u * 64u);
    if v >= job.slab_voxels {
        return;
    }
    let nx = job.dims.x;
    let ny = job.dims.y;
    let idx = vec3<u32>(v % nx, (v / nx) % ny, v / (nx * ny) + job.z_first);
    let p = job.lo + vec3<f32>(idx) * job.spacing;
    let top = vec3<f32>(job.cell_dims - vec3<u32>(1u));
    let home = vec3<u32>(clamp(floor((p - job.lo) / job.cell_size), vec3<f32>(0.0), top));
    if near[(home.z * job.cell_dims.y + home.y) * job.cell_dims.x + home.x] == 0u {
        // No atom within reach: the CPU's sum is an exact 0 there too.
        density[v] = 0.0;
        return;
    }
    let c0 = vec3<u32>(clamp(floor((p - job.reach - job.lo) / job.cell_size), vec3<f32>(0.0), top));
    let c1 = vec3<u32>(clamp(floor((p + job.reach - job.lo) / job.cell_size), vec3<f32>(0.0), top));
    var sum = 0.0;
    for (var cz = c0.z; cz <= c1.z; cz++) {
        for (var cy = c0.y; cy <= c1.y; cy++) {
            let row = (cz * job.cell_dims.y + cy) * job.cell_dims.x;
            let end = cell_start[row + c1.x + 1u];
            for (var a = cell_start[row + c0.x]; a < end; a++) {
                let atom = atoms[a];
                let d = p - atom.xyz;
                let e = (d.x * d.x + (d.y * d.y + d.z * d.z)) * atom.w;
                if e >= job.min_exponent {
                    sum += exp(e) - job.tail;
                }
            }
        }
    }
    density[v] = sum;
}
