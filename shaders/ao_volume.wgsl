// Precomputed volume AO: one thread per 4 consecutive x texels of the AO grid of one volume
// instance computes the Hernell occlusion (all directions) at each texel centre and packs the four
// values as 8-bit into a row-padded buffer, which is then copied into the AO atlas (R8Unorm).
// Rebuilt when the volume's transfer function or the AO parameters change.
#import "lib/volume_functions.wgsl"


@group(1) @binding(0) var<storage, read_write> ao_out: array<u32>;
@group(1) @binding(1) var<uniform> job: AoJob;

@compute @workgroup_size(64, 1, 1)
fn main(@builtin(global_invocation_id) gid: vec3<u32>) {
    let words_x = (job.dims.x + 3u) / 4u;
    let total = words_x * job.dims.y * job.dims.z;
    let w = gid.x + gid.y * (65535u * 64u);
    if w >= total {
        return;
    }
    let wx = w % words_x;
    let y = (w / words_x) % job.dims.y;
    let z = w / (words_x * job.dims.y);
    let vi = volume_at(job.instance);
    var packed = 0u;
    for (var k = 0u; k < 4u; k++) {
        let x = wx * 4u + k;
        if x >= job.dims.x {
            break;
        }
        let u = (vec3<f32>(f32(x), f32(y), f32(z)) + 0.5) / vec3<f32>(job.dims);
        let occ = volume_occlusion(vi, u, frame.ao_directions, 0.0);
        packed |= u32(round(clamp(occ, 0.0, 1.0) * 255.0)) << (8u * k);
    }
    ao_out[wx + job.pitch_words * (y + job.dims.y * z)] = packed;
}
