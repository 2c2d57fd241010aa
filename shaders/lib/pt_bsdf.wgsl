// The path tracer's surface material (no bindings, pure functions): a Lambert diffuse base under
// a GGX microfacet coat, GGX conductors (metalness), and dielectric transmission, either a
// rough refracting interface (Walter et al. 2007, "Microfacet models for refraction through
// rough surfaces") or a thin surface whose transmitted share passes straight through (today's
// `opacity < 1`). GGX with alpha = roughness^2 and height-correlated Smith masking-shadowing;
// directions are sampled from the distribution of visible normals (Heitz 2018, "Sampling the
// GGX distribution of visible normals"), the diffuse lobe by cosine.
//
// Lobes and their weights (t = transmission, m = metalness, F_d = exact dielectric Fresnel at
// ior, F_c = Schlick with F0 = base colour):
//   thin:      (1 - t) * [m * conductor + (1 - m) * coat] + t * straight pass (delta, untinted)
//   not thin:  m * conductor + (1 - m) * [(1 - t) * coat + t * dielectric interface (tinted)]
//   coat = GGX reflection with F_d + base/pi * (1 - F_d(cos_i)) * (1 - F_d(cos_o)) (reciprocal;
//          energy <= 1 because the diffuse share never exceeds what the coat leaves)
// ior = 1 gives no coat reflection at all: a pure Lambert surface (the white furnace).
// Sampling picks a lobe with probability proportional to an estimate of its albedo at wo;
// bsdf_eval's pdf is the one-sample mixture of every non-delta lobe, so bsdf_sample's pdf and
// weight equal bsdf_eval's for the direction it returns. Roughness below 0.032 is clamped to it
// (alpha >= 1e-3): no specular delta lobes; the only delta lobe is the thin straight pass.
//
// Orientation: n may face either way. For reflection it is flipped toward wo. For a refracting
// (not thin) material n's side is the outside: wo on the other side is inside the material
// and the relative index is 1 / ior there.
#import "gen/shared.wgsl"

const PT_PI: f32 = 3.141592653589793;
const PT_INV_PI: f32 = 0.3183098861837907;
const PT_ALPHA_MIN: f32 = 1e-3;
const BSDF_DELTA: u32 = 1u;
const BSDF_TRANSMITTED: u32 = 2u;

struct PbrMaterial {
    base_color: vec3<f32>,
    roughness: f32,
    metalness: f32,
    transmission: f32,
    ior: f32,
    thin: u32,
}

struct BsdfSample {
    wi: vec3<f32>,
    pdf: f32,
    weight: vec3<f32>,
    flags: u32,
}

// Defaults for primitives without a material record (molecule atoms, isosurfaces): the
// roughness of vrt_core::Material's default shininess (32), a dielectric of ior 1.5, and
// `1 - opacity` passing straight through (thin).
fn pbr_from_color(color: vec3<f32>, opacity: f32) -> PbrMaterial {
    return PbrMaterial(color, 0.4925, 0.0, clamp(1.0 - opacity, 0.0, 1.0), 1.5, 1u);
}

// The scene's material record (its PBR fields resolved on the CPU: crates/vrt-gpu/src/plan/luts.rs).
fn pbr_from_material(m: Material) -> PbrMaterial {
    return PbrMaterial(m.diffuse, m.roughness, m.metalness, m.transmission, m.ior, m.thin);
}

fn pt_luminance(c: vec3<f32>) -> f32 {
    return dot(c, vec3<f32>(0.2126, 0.7152, 0.0722));
}

// An orthonormal basis with n as its third column (Duff et al. 2017, branchless).
fn pt_basis(n: vec3<f32>) -> mat3x3<f32> {
    let s = select(-1.0, 1.0, n.z >= 0.0);
    let a = -1.0 / (s + n.z);
    let b = n.x * n.y * a;
    return mat3x3<f32>(vec3<f32>(1.0 + s * n.x * n.x * a, s * b, -s * n.x), vec3<f32>(b, s + n.y * n.y * a, -n.y), n);
}

// Unpolarised Fresnel reflectance of a dielectric interface, cos_i > 0 on the incident side,
// eta = index of the far side / index of the incident side. 1 under total internal reflection.
fn fresnel_dielectric(cos_i: f32, eta: f32) -> f32 {
    let c = clamp(cos_i, 0.0, 1.0);
    let sin2_t = (1.0 - c * c) / (eta * eta);
    if sin2_t >= 1.0 {
        return 1.0;
    }
    let cos_t = sqrt(1.0 - sin2_t);
    let r_par = (eta * c - cos_t) / (eta * c + cos_t);
    let r_perp = (c - eta * cos_t) / (c + eta * cos_t);
    return 0.5 * (r_par * r_par + r_perp * r_perp);
}

fn fresnel_schlick(f0: vec3<f32>, cos_i: f32) -> vec3<f32> {
    let k = pow(1.0 - clamp(cos_i, 0.0, 1.0), 5.0);
    return f0 + (vec3<f32>(1.0) - f0) * k;
}

// GGX normal distribution (local frame, h.z = cos of the microfacet normal).
fn ggx_d(h: vec3<f32>, alpha: f32) -> f32 {
    if h.z <= 0.0 {
        return 0.0;
    }
    let a2 = alpha * alpha;
    let t = (h.x * h.x + h.y * h.y) / a2 + h.z * h.z;
    return 1.0 / (PT_PI * a2 * t * t);
}

// Smith Lambda of GGX for direction w (local frame).
fn ggx_lambda(w: vec3<f32>, alpha: f32) -> f32 {
    let c2 = w.z * w.z;
    if c2 <= 0.0 {
        return 1e30;
    }
    let tan2 = max(0.0, 1.0 - c2) / c2;
    return 0.5 * (-1.0 + sqrt(1.0 + alpha * alpha * tan2));
}

fn ggx_g1(w: vec3<f32>, alpha: f32) -> f32 {
    return 1.0 / (1.0 + ggx_lambda(w, alpha));
}

// Height-correlated masking-shadowing.
fn ggx_g2(wo: vec3<f32>, wi: vec3<f32>, alpha: f32) -> f32 {
    return 1.0 / (1.0 + ggx_lambda(wo, alpha) + ggx_lambda(wi, alpha));
}

// Density of visible normals seen from wo (wo.z > 0): G1(wo) max(0, wo.h) D(h) / wo.z.
fn ggx_d_visible(wo: vec3<f32>, h: vec3<f32>, alpha: f32) -> f32 {
    return ggx_g1(wo, alpha) * max(0.0, dot(wo, h)) * ggx_d(h, alpha) / wo.z;
}

// A visible normal from wo (wo.z > 0), Heitz 2018.
fn ggx_sample_visible(wo: vec3<f32>, alpha: f32, u: vec2<f32>) -> vec3<f32> {
    let vh = normalize(vec3<f32>(alpha * wo.x, alpha * wo.y, wo.z));
    let len2 = vh.x * vh.x + vh.y * vh.y;
    let t1 = select(vec3<f32>(1.0, 0.0, 0.0), vec3<f32>(-vh.y, vh.x, 0.0) / sqrt(len2), len2 > 1e-12);
    let t2 = cross(vh, t1);
    let r = sqrt(u.x);
    let phi = 2.0 * PT_PI * u.y;
    let p1 = r * cos(phi);
    let s = 0.5 * (1.0 + vh.z);
    let p2 = (1.0 - s) * sqrt(max(0.0, 1.0 - p1 * p1)) + s * r * sin(phi);
    let nh = p1 * t1 + p2 * t2 + sqrt(max(0.0, 1.0 - p1 * p1 - p2 * p2)) * vh;
    return normalize(vec3<f32>(alpha * nh.x, alpha * nh.y, max(1e-7, nh.z)));
}

// Everything about a material at one wo that eval and sample share (local frame, wo.z > 0).
struct BsdfLobes {
    alpha: f32,
    // Relative index across the refracting interface seen from wo (far side / wo's side).
    eta: f32,
    // Lobe weights of the formula above.
    w_conductor: f32,
    w_coat: f32,
    w_dielectric: f32,
    w_pass: f32,
    // Selection probabilities: GGX reflection (conductor + coat specular), diffuse, dielectric
    // interface, straight pass; they sum to 1 (or all 0 for a black material).
    p_spec: f32,
    p_diffuse: f32,
    p_dielectric: f32,
    p_pass: f32,
}

fn bsdf_lobes(m: PbrMaterial, wo: vec3<f32>, outside: bool) -> BsdfLobes {
    var l: BsdfLobes;
    l.alpha = max(m.roughness * m.roughness, PT_ALPHA_MIN);
    l.eta = select(1.0 / m.ior, m.ior, outside);
    let t = clamp(m.transmission, 0.0, 1.0);
    let metal = clamp(m.metalness, 0.0, 1.0);
    let thin = m.thin != 0u;
    let opaque = select(1.0, 1.0 - t, thin);
    let t_refract = select(t, 0.0, thin);
    l.w_conductor = opaque * metal;
    l.w_coat = opaque * (1.0 - metal) * (1.0 - t_refract);
    l.w_dielectric = (1.0 - metal) * t_refract;
    l.w_pass = select(0.0, t, thin);
    let fd = fresnel_dielectric(wo.z, m.ior);
    let fde = fresnel_dielectric(wo.z, l.eta);
    let e_spec = l.w_conductor * pt_luminance(fresnel_schlick(m.base_color, wo.z)) + l.w_coat * fd;
    let e_diffuse = l.w_coat * (1.0 - fd) * pt_luminance(m.base_color);
    let e_dielectric = l.w_dielectric * (fde + (1.0 - fde) * pt_luminance(m.base_color));
    let total = e_spec + e_diffuse + e_dielectric + l.w_pass;
    if total > 0.0 {
        l.p_spec = e_spec / total;
        l.p_diffuse = e_diffuse / total;
        l.p_dielectric = e_dielectric / total;
        l.p_pass = l.w_pass / total;
    }
    return l;
}

// f * |cos_i| (rgb) and the mixture pdf (a) in the local frame, wo.z > 0.
fn bsdf_eval_local(m: PbrMaterial, l: BsdfLobes, wo: vec3<f32>, wi: vec3<f32>) -> vec4<f32> {
    if wi.z > 0.0 {
        // Reflection: GGX (conductor, coat, dielectric interface) and diffuse.
        let h = normalize(wo + wi);
        let oh = dot(wo, h);
        let d = ggx_d(h, l.alpha);
        let g = ggx_g2(wo, wi, l.alpha);
        let spec = d * g / (4.0 * wo.z);
        let fd_o = fresnel_dielectric(wo.z, m.ior);
        let fd_i = fresnel_dielectric(wi.z, m.ior);
        var f = l.w_conductor * fresnel_schlick(m.base_color, oh) * spec;
        f += vec3<f32>(l.w_coat * fresnel_dielectric(oh, m.ior) * spec);
        let fi = fresnel_dielectric(oh, l.eta);
        f += vec3<f32>(l.w_dielectric * fi * spec);
        f += l.w_coat * m.base_color * PT_INV_PI * (1.0 - fd_i) * (1.0 - fd_o) * wi.z;
        let refl_pdf = ggx_d_visible(wo, h, l.alpha) / (4.0 * oh);
        let pdf = (l.p_spec + l.p_dielectric * fi) * refl_pdf + l.p_diffuse * wi.z * PT_INV_PI;
        return vec4<f32>(f, select(0.0, pdf, oh > 0.0));
    }
    if wi.z < 0.0 && l.w_dielectric > 0.0 {
        // Refraction through the rough interface (generalised half vector, pbrt-v4's form).
        var h = normalize(wo + wi * l.eta);
        h = select(h, -h, h.z < 0.0);
        let oh = dot(wo, h);
        let ih = dot(wi, h);
        if oh <= 0.0 || ih >= 0.0 {
            return vec4<f32>(0.0);
        }
        let denom = (ih + oh / l.eta) * (ih + oh / l.eta);
        let fr = fresnel_dielectric(oh, l.eta);
        let d = ggx_d(h, l.alpha);
        let g = ggx_g2(wo, wi, l.alpha);
        // Radiance crossing into a denser medium is compressed: the 1 / eta^2 factor.
        let ft = (1.0 - fr) * d * g * abs(ih * oh / (wo.z * denom)) / (l.eta * l.eta);
        let pdf = l.p_dielectric * (1.0 - fr) * ggx_d_visible(wo, h, l.alpha) * abs(ih) / denom;
        return vec4<f32>(l.w_dielectric * m.base_color * ft, pdf);
    }
    return vec4<f32>(0.0);
}

fn bsdf_eval(m: PbrMaterial, n: vec3<f32>, wo: vec3<f32>, wi: vec3<f32>) -> vec4<f32> {
    let c = dot(n, wo);
    if c == 0.0 {
        return vec4<f32>(0.0);
    }
    let nn = select(-n, n, c > 0.0);
    let b = transpose(pt_basis(nn));
    let lo = b * wo;
    let l = bsdf_lobes(m, lo, c > 0.0);
    return bsdf_eval_local(m, l, lo, b * wi);
}

fn bsdf_sample(m: PbrMaterial, n: vec3<f32>, wo: vec3<f32>, u: vec3<f32>) -> BsdfSample {
    var s: BsdfSample;
    let c = dot(n, wo);
    if c == 0.0 {
        return s;
    }
    let nn = select(-n, n, c > 0.0);
    let basis = pt_basis(nn);
    let lo = transpose(basis) * wo;
    let l = bsdf_lobes(m, lo, c > 0.0);
    var x = u.x;
    var wi = vec3<f32>(0.0);
    // A reflection must leave on wo's side, a refraction on the other: a sampled microfacet
    // can send either the wrong way (the sample is then lost, as in pbrt).
    var transmit = false;
    if x < l.p_pass {
        // Straight through, untinted: weight = w_pass / p_pass.
        s.wi = -wo;
        s.weight = vec3<f32>(l.w_pass / l.p_pass);
        s.flags = BSDF_DELTA | BSDF_TRANSMITTED;
        return s;
    }
    x -= l.p_pass;
    if x < l.p_diffuse {
        wi = vec3<f32>(0.0, 0.0, 1.0);
        let r = sqrt(u.y);
        let phi = 2.0 * PT_PI * u.z;
        wi = vec3<f32>(r * cos(phi), r * sin(phi), sqrt(max(0.0, 1.0 - u.y)));
    } else if x < l.p_diffuse + l.p_spec {
        let h = ggx_sample_visible(lo, l.alpha, u.yz);
        wi = reflect(-lo, h);
    } else if l.p_dielectric > 0.0 {
        // Reflect with probability F(wo.h), else refract; x rescaled to [0, 1) picks.
        let h = ggx_sample_visible(lo, l.alpha, u.yz);
        let fr = fresnel_dielectric(dot(lo, h), l.eta);
        let xr = clamp((x - l.p_diffuse - l.p_spec) / l.p_dielectric, 0.0, 1.0);
        if xr < fr {
            wi = reflect(-lo, h);
        } else {
            wi = refract(-lo, h, 1.0 / l.eta);
            transmit = true;
        }
    }
    if dot(wi, wi) < 0.5 || (transmit && wi.z >= 0.0) || (!transmit && wi.z <= 0.0) {
        return s;
    }
    let e = bsdf_eval_local(m, l, lo, wi);
    if e.a <= 0.0 {
        return s;
    }
    s.wi = normalize(basis * wi);
    s.pdf = e.a;
    s.weight = e.rgb / e.a;
    s.flags = select(0u, BSDF_TRANSMITTED, wi.z < 0.0);
    return s;
}
