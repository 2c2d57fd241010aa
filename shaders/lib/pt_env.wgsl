// The path tracer's environment light: @group(2), bound from EnvironmentGpu
// (crates/vrt-gpu/src/passes/environment.rs). No environment: black, env_present() false. A
// constant colour is sampled uniformly over the sphere; an equirectangular map by luminance
// times sin(theta) through a marginal CDF over rows and one conditional CDF per row (the
// conventions and the CPU twin: crates/vrt-core/src/environment.rs, EnvironmentSampler).
#import "gen/shared.wgsl"

@group(2) @binding(0) var<uniform> env_params: EnvParams;
@group(2) @binding(1) var env_map: texture_2d<f32>;
// Both CDFs in one binding (one storage buffer of the pass's budget,
// crates/vrt-gpu/src/scene_gpu/budget.rs): the row CDF (height + 1 entries, 0 .. 1), then per
// row its conditional CDF (width + 1 entries, 0 .. 1); read through the two accessors below.
@group(2) @binding(2) var<storage, read> env_cdf: array<f32>;

fn env_marginal_at(i: u32) -> f32 {
    return env_cdf[i];
}

fn env_conditional_at(i: u32) -> f32 {
    return env_cdf[env_params.height + 1u + i];
}

const ENV_PI: f32 = 3.141592653589793;

struct EnvSample {
    wi: vec3<f32>,
    pdf: f32,
    radiance: vec3<f32>,
    _pad: f32,
}

fn env_present() -> bool {
    return env_params.kind != ENV_KIND_NONE;
}

// Image coordinates in [0, 1)^2 of a direction. theta by atan2(sin, cos), not acos(cos): acos
// loses the angle near the poles in f32 (at 6e-4 rad from a pole, 6% of sin(theta), which
// env_pdf divides by, so the pdf next-event estimation sampled with and the one the miss's MIS
// weight looks up disagreed there; crates/vrt-gpu/tests/pt_sampling_gpu.rs checks they agree).
fn env_uv(wi: vec3<f32>) -> vec2<f32> {
    let d = normalize(wi);
    let phi = atan2(d.x, d.z) - env_params.rotation;
    let u = fract(phi / (2.0 * ENV_PI));
    let v = atan2(length(d.xz), d.y) / ENV_PI;
    return vec2<f32>(u, v);
}

fn env_texel(uv: vec2<f32>) -> vec2<u32> {
    let i = min(u32(uv.x * f32(env_params.width)), env_params.width - 1u);
    let j = min(u32(uv.y * f32(env_params.height)), env_params.height - 1u);
    return vec2<u32>(i, j);
}

fn env_texel_radiance(t: vec2<u32>) -> vec3<f32> {
    return textureLoad(env_map, vec2<i32>(t), 0).rgb * env_params.intensity;
}

// Texel probability times the texel count (the image-space density).
fn env_density_uv(t: vec2<u32>) -> f32 {
    let w = env_params.width;
    let pj = env_marginal_at(t.y + 1u) - env_marginal_at(t.y);
    let row = t.y * (w + 1u);
    let pi = env_conditional_at(row + t.x + 1u) - env_conditional_at(row + t.x);
    return pj * pi * f32(w * env_params.height);
}

fn env_radiance(wi: vec3<f32>) -> vec3<f32> {
    if env_params.kind == ENV_KIND_CONSTANT {
        return env_params.constant;
    }
    if env_params.kind == ENV_KIND_MAP {
        return env_texel_radiance(env_texel(env_uv(wi)));
    }
    return vec3<f32>(0.0);
}

fn env_pdf(wi: vec3<f32>) -> f32 {
    if env_params.kind == ENV_KIND_CONSTANT {
        return 0.25 / ENV_PI;
    }
    if env_params.kind != ENV_KIND_MAP {
        return 0.0;
    }
    let uv = env_uv(wi);
    // sin(theta) of the direction itself (exact near the poles, unlike sin of a rounded theta).
    let s = length(wi.xz) / length(wi);
    if s <= 0.0 {
        return 0.0;
    }
    return env_density_uv(env_texel(uv)) / (2.0 * ENV_PI * ENV_PI * s);
}

// Largest i < n with cdf[i] <= u (the marginal CDF); the same search as vrt_core's cdf_find.
fn env_find_row(u: f32) -> u32 {
    var lo = 0u;
    var hi = env_params.height;
    while hi - lo > 1u {
        let mid = (lo + hi) / 2u;
        if env_marginal_at(mid) <= u {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    return lo;
}

// The same in row j's conditional CDF.
fn env_find_column(j: u32, u: f32) -> u32 {
    let base = j * (env_params.width + 1u);
    var lo = 0u;
    var hi = env_params.width;
    while hi - lo > 1u {
        let mid = (lo + hi) / 2u;
        if env_conditional_at(base + mid) <= u {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    return lo;
}

fn env_sample(u: vec2<f32>) -> EnvSample {
    var s: EnvSample;
    if env_params.kind == ENV_KIND_CONSTANT {
        let z = 1.0 - 2.0 * u.y;
        let r = sqrt(max(0.0, 1.0 - z * z));
        let phi = 2.0 * ENV_PI * u.x;
        s.wi = vec3<f32>(r * cos(phi), z, r * sin(phi));
        s.pdf = 0.25 / ENV_PI;
        s.radiance = env_params.constant;
        return s;
    }
    if env_params.kind != ENV_KIND_MAP {
        return s;
    }
    let w = env_params.width;
    let j = env_find_row(u.y);
    let m0 = env_marginal_at(j);
    let dv = (u.y - m0) / max(env_marginal_at(j + 1u) - m0, 1e-30);
    let i = env_find_column(j, u.x);
    let base = j * (w + 1u);
    let c0 = env_conditional_at(base + i);
    let du = (u.x - c0) / max(env_conditional_at(base + i + 1u) - c0, 1e-30);
    let uu = (f32(i) + clamp(du, 0.0, 1.0)) / f32(w);
    let vv = (f32(j) + clamp(dv, 0.0, 1.0)) / f32(env_params.height);
    let theta = ENV_PI * vv;
    let phi = 2.0 * ENV_PI * uu + env_params.rotation;
    let st = sin(theta);
    s.wi = vec3<f32>(st * sin(phi), cos(theta), st * cos(phi));
    let t = vec2<u32>(i, j);
    s.pdf = select(0.0, env_density_uv(t) / (2.0 * ENV_PI * ENV_PI * st), st > 0.0);
    s.radiance = env_texel_radiance(t);
    return s;
}
