// Pre-integration table of one transfer-function LUT (lib/preintegration.wgsl): one thread per
// texel (i, j) of the PREINT_TABLE_SIZE^2 table, the segment of the base step length
// (job.base_length reference lengths) over which the LUT coordinate runs linearly from
// xf = i * (n - 1) / (size - 1) (front) to xb = j * ... (back). The segment is split into
// job.substeps equal pieces; each piece's optical depth is exact (preint_mean_sigma) and its
// colour is its extinction-weighted mean colour (the prefix integrals of emission and
// extinction); the pieces are composited front to back, so the result carries the segment's
// self-attenuation up to the weighting inside one piece (second order in the piece's optical
// depth). Output: premultiplied emission C.rgb and opacity A as two pack2x16float words per
// texel, rows of job.pitch_words, copied into layer lut_first / n of `preint_table`
// (Rgba16Float). Rebuilt when a LUT or the step changes.
#import "lib/preintegration.wgsl"

@group(1) @binding(0) var<storage, read_write> table_out: array<u32>;
@group(1) @binding(1) var<uniform> job: PreintJob;

// Integral of colour times extinction over [0, x] (LUT entries), exact for the piecewise-linear
// colour and extinction.
fn emission_prefix(first: u32, n: u32, x: f32) -> vec3<f32> {
    let i0 = min(u32(x), n - 2u);
    let f = x - f32(i0);
    let e0 = lut_at(first + i0);
    let e1 = lut_at(first + i0 + 1u);
    let dc = e1.rgb - e0.rgb;
    let ds = e1.a - e0.a;
    let part = e0.rgb * (e0.a * f) + (e0.rgb * ds + dc * e0.a) * (0.5 * f * f) + dc * (ds * f * f * f / 3.0);
    return preint_sum_at(first + i0).rgb + part;
}

// Extinction-weighted mean colour over the LUT coordinates [lo, hi].
fn piece_colour(first: u32, n: u32, lo: f32, hi: f32) -> vec3<f32> {
    let mid = preint_lut_rgb(first, n, 0.5 * (lo + hi));
    if hi - lo < 2.0 {
        // At most two LUT cells: the middle colour (the pieces are short; no cancellation).
        return mid;
    }
    let ds = preint_prefix(first, n, hi) - preint_prefix(first, n, lo);
    if ds <= 1.0e-6 {
        return mid;
    }
    return (emission_prefix(first, n, hi) - emission_prefix(first, n, lo)) / ds;
}

@compute @workgroup_size(64, 1, 1)
fn main(@builtin(global_invocation_id) gid: vec3<u32>) {
    let size = job.size;
    let w = gid.x + gid.y * (65535u * 64u);
    if w >= size * size {
        return;
    }
    let i = w % size;
    let j = w / size;
    let n = job.lut_size;
    let first = job.lut_first;
    let scale = f32(n - 1u) / f32(size - 1u);
    let xf = f32(i) * scale;
    let xb = f32(j) * scale;
    let k_count = job.substeps;
    let dl = job.base_length / f32(k_count);
    var trans = 1.0;
    var c = vec3<f32>(0.0);
    for (var k = 0u; k < k_count; k++) {
        let xa = mix(xf, xb, f32(k) / f32(k_count));
        let xc = mix(xf, xb, f32(k + 1u) / f32(k_count));
        let tau = preint_mean_sigma(first, n, xa, xc) * dl;
        if tau <= 0.0 {
            continue;
        }
        let a = 1.0 - exp(-tau);
        c += (trans * a) * piece_colour(first, n, min(xa, xc), max(xa, xc));
        trans *= 1.0 - a;
    }
    let o = j * job.pitch_words + 2u * i;
    table_out[o] = pack2x16float(c.rg);
    table_out[o + 1u] = pack2x16float(vec2<f32>(c.b, 1.0 - trans));
}
