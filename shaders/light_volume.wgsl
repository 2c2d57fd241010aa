// Precomputed volume self-shadowing: one thread per texel of the light grid of one volume
// instance marches a shadow ray from the texel centre (world space) towards each of the first
// SHADOW_LIGHTS lights through every volume, this one included (volume_transmittance, at the light
// pass's step in its frame uniform), and, with shadows on, through the surfaces
// (light_transmittance). The four transmittances (1 = unshadowed), 8 bits each, go to a
// row-padded buffer that is then copied into the light atlas (Rgba8Unorm). Rebuilt when a light,
// a transfer function, an isosurface, a clipping plane or the shadow settings change.
#import "lib/bvh_functions.wgsl"
#import "lib/shading_functions.wgsl"

@group(1) @binding(0) var<storage, read_write> shadow_out: array<u32>;
@group(1) @binding(1) var<uniform> job: ShadowJob;

@compute @workgroup_size(64, 1, 1)
fn main(@builtin(global_invocation_id) gid: vec3<u32>) {
    let total = job.dims.x * job.dims.y * job.dims.z;
    let w = gid.x + gid.y * (65535u * 64u);
    if w >= total {
        return;
    }
    let x = w % job.dims.x;
    let y = (w / job.dims.x) % job.dims.y;
    let z = w / (job.dims.x * job.dims.y);
    let u = (vec3<f32>(f32(x), f32(y), f32(z)) + 0.5) / vec3<f32>(job.dims);
    let p = xform_point(volume_instance_at(job.slot).object_to_world, u);
    var packed = 0u;
    for (var i = 0u; i < min(frame.light_count, SHADOW_LIGHTS); i++) {
        let t = light_transmittance(p, i);
        packed |= u32(round(clamp(t, 0.0, 1.0) * 255.0)) << (8u * i);
    }
    // Channels of lights that do not exist stay 1 (unshadowed).
    for (var i = min(frame.light_count, SHADOW_LIGHTS); i < SHADOW_LIGHTS; i++) {
        packed |= 255u << (8u * i);
    }
    shadow_out[x + job.pitch_words * (y + job.dims.y * z)] = packed;
}
