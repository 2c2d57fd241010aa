// Surface scattering of the path tracer until the physically based BSDF (lib/pt_bsdf.wgsl) is
// merged: a Lambertian reflector of the surface's diffuse colour, through the same two calls
// the path kernel will make of the BSDF (evaluate, sample).
#import "lib/shading_functions.wgsl"
#import "lib/random_functions.wgsl"

struct SurfaceSample {
    wi: vec3<f32>,
    pdf: f32,
    // f * |cos| / pdf
    weight: vec3<f32>,
};

// f * cos(n, wi) towards wi (0 below the surface).
fn surface_eval(sp: SurfacePoint, wo: vec3<f32>, wi: vec3<f32>) -> vec3<f32> {
    let c = dot(sp.n, wi);
    if c <= 0.0 {
        return vec3<f32>(0.0);
    }
    return sp.albedo * (c / 3.141592653589793);
}

// A cosine-weighted direction about the shading normal: weight = albedo.
fn surface_sample(sp: SurfacePoint, wo: vec3<f32>, u: vec3<f32>) -> SurfaceSample {
    let l = cosine_hemisphere(u.x, u.y);
    let wi = normalize(onb(sp.n) * l);
    return SurfaceSample(wi, max(l.z, 0.0) / 3.141592653589793, sp.albedo);
}
