// Test-only entry points (crates/vrt-gpu/tests/pt_sampling_gpu.rs): one invocation per sample,
// inputs and outputs as vec4 rows, so the CPU does the statistics. Not used by any renderer.
#import "lib/pt_bsdf.wgsl"
#import "lib/pt_env.wgsl"
#import "lib/pt_light_functions.wgsl"

@group(0) @binding(0) var<storage, read> t_in: array<vec4<f32>>;
@group(0) @binding(1) var<storage, read_write> t_out: array<vec4<f32>>;
@group(0) @binding(2) var<storage, read> t_lights: array<Light>;

// In (6 rows): material (base.rgb, roughness), (metalness, transmission, ior, thin), n, wo,
// u (3), wi (a direction to evaluate). Out (5 rows): sample (wi, pdf), (weight, flags),
// eval(wo, wi), eval(wo, sample.wi), eval(wi, wo).
@compute @workgroup_size(64)
fn bsdf_main(@builtin(global_invocation_id) gid: vec3<u32>) {
    let k = gid.x;
    if 6u * k + 5u >= arrayLength(&t_in) {
        return;
    }
    let a = t_in[6u * k];
    let b = t_in[6u * k + 1u];
    let m = PbrMaterial(a.rgb, a.a, b.x, b.y, b.z, u32(b.w));
    let n = t_in[6u * k + 2u].xyz;
    let wo = t_in[6u * k + 3u].xyz;
    let u = t_in[6u * k + 4u].xyz;
    let wi = t_in[6u * k + 5u].xyz;
    let s = bsdf_sample(m, n, wo, u);
    t_out[5u * k] = vec4<f32>(s.wi, s.pdf);
    t_out[5u * k + 1u] = vec4<f32>(s.weight, f32(s.flags));
    t_out[5u * k + 2u] = bsdf_eval(m, n, wo, wi);
    t_out[5u * k + 3u] = select(vec4<f32>(0.0), bsdf_eval(m, n, wo, s.wi), dot(s.wi, s.wi) > 0.5);
    t_out[5u * k + 4u] = bsdf_eval(m, n, wi, wo);
}

// In (2 rows): (u.xy, 0, 0), a direction. Out (3 rows): env_sample (wi, pdf), (radiance,
// env_present), (env_radiance(dir), env_pdf(dir)).
@compute @workgroup_size(64)
fn env_main(@builtin(global_invocation_id) gid: vec3<u32>) {
    let k = gid.x;
    if 2u * k + 1u >= arrayLength(&t_in) {
        return;
    }
    let s = env_sample(t_in[2u * k].xy);
    let d = t_in[2u * k + 1u].xyz;
    t_out[3u * k] = vec4<f32>(s.wi, s.pdf);
    t_out[3u * k + 1u] = vec4<f32>(s.radiance, select(0.0, 1.0, env_present()));
    t_out[3u * k + 2u] = vec4<f32>(env_radiance(d), env_pdf(d));
}

// In (2 rows): (p, light index), (u.xy, 0, 0). Out (3 rows): (wi, dist), (radiance, pdf),
// (intersect(p, wi).rgb, its t), (pdf_record(p, wi, that t), delta, 0, 0).
@compute @workgroup_size(64)
fn light_main(@builtin(global_invocation_id) gid: vec3<u32>) {
    let k = gid.x;
    if 2u * k + 1u >= arrayLength(&t_in) {
        return;
    }
    let a = t_in[2u * k];
    let l = t_lights[u32(a.w)];
    let s = pt_sample_light_record(l, a.xyz, t_in[2u * k + 1u].xy);
    let h = pt_light_intersect(l, a.xyz, s.wi, 1e30);
    t_out[4u * k] = vec4<f32>(s.wi, s.dist);
    t_out[4u * k + 1u] = vec4<f32>(s.radiance, s.pdf);
    t_out[4u * k + 2u] = h;
    t_out[4u * k + 3u] = vec4<f32>(pt_light_pdf_record(l, a.xyz, s.wi, h.a), f32(s.delta), 0.0, 0.0);
}
