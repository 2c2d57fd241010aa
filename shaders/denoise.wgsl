// The denoiser (crates/vrt-gpu/src/passes/denoise.rs): an edge-aware a-trous wavelet filter in
// the manner of SVGF (Schied et al. 2017, "Spatiotemporal variance-guided filtering"; Dammertz
// et al. 2010, "Edge-avoiding a-trous wavelet transform"), without the temporal part.
//   prepare: illumination = colour / albedo (demodulated, so albedo edges survive whatever the
//            filter averages), and its variance: from the per-pixel moments (variance of the
//            mean, sigma^2 / n) once 4 or more samples are in, else spatially from the moments
//            of a 7x7 neighbourhood (edge-stopped by normal and depth).
//   atrous:  `iterations` passes of a 5x5 B3-spline kernel (1/16, 1/4, 3/8, 1/4, 1/16) with
//            taps 2^i pixels apart, each tap weighted by the normal (max(0, n.n')^sigma_normal),
//            depth (exp(-relative depth difference / (sigma_depth * tap distance))), albedo
//            (exp(-|a - a'|^2 / ALBEDO_SIGMA2)) and luminance (exp(-|l - l'| / (sigma_color *
//            sqrt(3x3-blurred variance)))) guides; the variance is filtered with the squared weights.
//   finish:  out = filtered illumination * albedo; alpha as it came. Pixels whose primary ray
//            hit nothing (depth < 0) pass through unfiltered and are no one's neighbours.
#import "gen/shared.wgsl"

@group(0) @binding(0) var<uniform> job: DenoiseJob;
@group(0) @binding(1) var<storage, read> color: array<vec4<f32>>;
@group(0) @binding(2) var<storage, read> moments: array<vec2<f32>>;
@group(0) @binding(3) var<storage, read> albedo: array<vec4<f32>>;
@group(0) @binding(4) var<storage, read> normal_depth: array<vec4<f32>>;
@group(0) @binding(5) var<storage, read> src: array<vec4<f32>>;
@group(0) @binding(6) var<storage, read_write> dst: array<vec4<f32>>;
@group(0) @binding(7) var<storage, read_write> out: array<vec4<f32>>;

const ALBEDO_EPS: f32 = 1e-3;
// Albedo differences beyond about 0.1 stop the filter.
const ALBEDO_SIGMA2: f32 = 0.01;

fn lum(c: vec3<f32>) -> f32 {
    return dot(c, vec3<f32>(0.2126, 0.7152, 0.0722));
}

fn pixel_albedo(i: u32) -> vec3<f32> {
    return max(albedo[i].rgb, vec3<f32>(ALBEDO_EPS));
}

fn inside(x: i32, y: i32) -> bool {
    return x >= 0 && y >= 0 && x < i32(job.width) && y < i32(job.height);
}

fn index_of(x: i32, y: i32) -> u32 {
    return u32(y) * job.width + u32(x);
}

// Normal and depth edge-stopping weight between pixels p and q, `dist` pixels apart.
fn geometry_weight(p: vec4<f32>, q: vec4<f32>, dist: f32) -> f32 {
    if q.w < 0.0 {
        return 0.0;
    }
    let wn = pow(max(0.0, dot(p.xyz, q.xyz)), job.sigma_normal);
    let rel = abs(p.w - q.w) / max(p.w, 1e-6);
    let wz = exp(-rel / max(job.sigma_depth * dist, 1e-6));
    return wn * wz;
}

@compute @workgroup_size(8, 8)
fn prepare(@builtin(global_invocation_id) gid: vec3<u32>) {
    if gid.x >= job.width || gid.y >= job.height {
        return;
    }
    let i = gid.y * job.width + gid.x;
    let nd = normal_depth[i];
    let a = pixel_albedo(i);
    let illum = color[i].rgb / a;
    let la = max(lum(a), ALBEDO_EPS);
    var var_lum = 0.0;
    if job.samples >= 4u {
        let m = moments[i];
        let n = f32(job.samples);
        var_lum = max(0.0, m.y - m.x * m.x) * n / (n - 1.0) / n;
    } else if nd.w >= 0.0 {
        var s1 = 0.0;
        var s2 = 0.0;
        var sw = 0.0;
        for (var dy = -3; dy <= 3; dy++) {
            for (var dx = -3; dx <= 3; dx++) {
                let x = i32(gid.x) + dx;
                let y = i32(gid.y) + dy;
                if !inside(x, y) {
                    continue;
                }
                let q = index_of(x, y);
                let w = select(geometry_weight(nd, normal_depth[q], length(vec2<f32>(f32(dx), f32(dy)))), 1.0, q == i);
                let m = moments[q];
                s1 += w * m.x;
                s2 += w * m.y;
                sw += w;
            }
        }
        s1 /= sw;
        s2 /= sw;
        // The spread of the neighbourhood's samples, each pixel a mean of `samples` of them.
        var_lum = max(0.0, s2 - s1 * s1) / f32(max(job.samples, 1u));
    }
    dst[i] = vec4<f32>(illum, var_lum / (la * la));
}

@compute @workgroup_size(8, 8)
fn atrous(@builtin(global_invocation_id) gid: vec3<u32>) {
    if gid.x >= job.width || gid.y >= job.height {
        return;
    }
    let i = gid.y * job.width + gid.x;
    let nd = normal_depth[i];
    let c = src[i];
    if nd.w < 0.0 {
        dst[i] = c;
        return;
    }
    // The variance at p, blurred 3x3 (Gaussian 1/4, 1/2, 1/4), scales the luminance weight.
    var var_blur = 0.0;
    var vw = 0.0;
    for (var dy = -1; dy <= 1; dy++) {
        for (var dx = -1; dx <= 1; dx++) {
            let x = i32(gid.x) + dx;
            let y = i32(gid.y) + dy;
            if inside(x, y) {
                let w = (0.5 - 0.25 * f32(abs(dx))) * (0.5 - 0.25 * f32(abs(dy)));
                var_blur += w * src[index_of(x, y)].w;
                vw += w;
            }
        }
    }
    var_blur /= vw;
    let l_p = lum(c.rgb);
    let a_p = albedo[i].rgb;
    let scale = job.sigma_color * sqrt(var_blur) + 1e-10;
    let kernel = array<f32, 5>(0.0625, 0.25, 0.375, 0.25, 0.0625);
    var sum = vec3<f32>(0.0);
    var sum_var = 0.0;
    var sum_w = 0.0;
    for (var ky = 0; ky < 5; ky++) {
        for (var kx = 0; kx < 5; kx++) {
            let ox = (kx - 2) * i32(job.step);
            let oy = (ky - 2) * i32(job.step);
            let x = i32(gid.x) + ox;
            let y = i32(gid.y) + oy;
            if !inside(x, y) {
                continue;
            }
            let q = index_of(x, y);
            let cq = src[q];
            var w = kernel[kx] * kernel[ky];
            if q != i {
                let da = albedo[q].rgb - a_p;
                w *= geometry_weight(nd, normal_depth[q], length(vec2<f32>(f32(ox), f32(oy))));
                w *= exp(-dot(da, da) / ALBEDO_SIGMA2);
                w *= exp(-abs(lum(cq.rgb) - l_p) / scale);
            }
            sum += w * cq.rgb;
            sum_var += w * w * cq.w;
            sum_w += w;
        }
    }
    dst[i] = vec4<f32>(sum / sum_w, sum_var / (sum_w * sum_w));
}

@compute @workgroup_size(8, 8)
fn finish(@builtin(global_invocation_id) gid: vec3<u32>) {
    if gid.x >= job.width || gid.y >= job.height {
        return;
    }
    let i = gid.y * job.width + gid.x;
    let c = color[i];
    if normal_depth[i].w < 0.0 {
        out[i] = c;
        return;
    }
    out[i] = vec4<f32>(src[i].rgb * pixel_albedo(i), c.a);
}
