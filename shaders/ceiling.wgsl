// The texture-rate ceiling of a volume march (`vrt bench --ceiling`): the camera rays of one
// frame through one volume's box, sampled trilinearly at every step of the same world step as
// the renderer's grid (anchored at the box entry, midpoints), with no transfer function, no
// compositing, no early termination and no skipping. The values are summed so the samples are
// not optimised away, and the sum is written once per pixel. What the real march reaches as a
// share of this is what its walk, LUT and compositing cost (crates/vrt-gpu/src/passes/ceiling.rs).

#import "gen/shared.wgsl"

@group(0) @binding(0) var volume: texture_3d<f32>;
@group(0) @binding(1) var linear_clamp: sampler;
@group(0) @binding(2) var<storage, read_write> out_sum: array<f32>;
@group(0) @binding(3) var<storage, read_write> out_stats: array<atomic<u32>>;
@group(0) @binding(4) var<uniform> job: CeilingJob;

var<workgroup> wg_samples: atomic<u32>;

fn to_unit_point(p: vec3<f32>) -> vec3<f32> {
    let m = job.world_to_unit;
    return vec3<f32>(dot(m[0].xyz, p) + m[0].w, dot(m[1].xyz, p) + m[1].w, dot(m[2].xyz, p) + m[2].w);
}

fn to_unit_vector(v: vec3<f32>) -> vec3<f32> {
    let m = job.world_to_unit;
    return vec3<f32>(dot(m[0].xyz, v), dot(m[1].xyz, v), dot(m[2].xyz, v));
}

// Samples taken along pixel px's ray, and their sum in `out_sum`.
fn march_pixel(px: vec2<u32>) -> u32 {
    let sx = 2.0 * (f32(px.x) + 0.5) / f32(job.width) - 1.0;
    let sy = 1.0 - 2.0 * (f32(px.y) + 0.5) / f32(job.height);
    var wo = job.eye;
    var wd = normalize(job.cam_w + job.cam_u * sx + job.cam_v * sy);
    if job.orthographic != 0u {
        wo = job.eye + job.cam_u * sx + job.cam_v * sy;
        wd = job.cam_w;
    }
    // The ray against the unit box (world t, as the renderer's intervals).
    let uo = to_unit_point(wo);
    let ud = to_unit_vector(wd);
    let inv = 1.0 / ud;
    let a = (vec3<f32>(0.0) - uo) * inv;
    let b = (vec3<f32>(1.0) - uo) * inv;
    let lo = min(a, b);
    let hi = max(a, b);
    let t0 = max(max(max(lo.x, lo.y), lo.z), 0.0);
    let t1 = min(min(hi.x, hi.y), hi.z);
    var sum = 0.0;
    var n = 0u;
    if t1 > t0 {
        n = min(u32(ceil((t1 - t0) / job.dt)), job.max_steps);
        for (var k = 0u; k < n; k++) {
            let t = min(t0 + (f32(k) + 0.5) * job.dt, t1);
            let u = clamp(uo + ud * t, job.clamp_lo, job.clamp_hi);
            sum += textureSampleLevel(volume, linear_clamp, u, 0.0).r;
        }
    }
    out_sum[px.x + px.y * job.width] = sum;
    return n;
}

@compute @workgroup_size(8, 8, 1)
fn main(@builtin(global_invocation_id) gid: vec3<u32>, @builtin(local_invocation_index) lid: u32) {
    if lid == 0u {
        atomicStore(&wg_samples, 0u);
    }
    workgroupBarrier();
    if gid.x < job.width && gid.y < job.height {
        let n = march_pixel(gid.xy);
        if n > 0u {
            atomicAdd(&wg_samples, n);
        }
    }
    workgroupBarrier();
    if lid == 0u {
        let total = atomicLoad(&wg_samples);
        if total > 0u {
            atomicAdd(&out_stats[0], total);
        }
    }
}
