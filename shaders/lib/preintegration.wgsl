// Pre-integrated transfer functions (Engel, Kraus and Ertl 2001, "High-quality pre-integrated
// volume rendering using hardware-accelerated pixel shading"): a march step [t, end) takes the
// field's value at both ends, sf and sb, assumes it linear in between, and composites the
// emission-absorption integral of the transfer function over that segment instead of one
// midpoint sample. Read by the march (volume_functions.wgsl, iso_march.wgsl, behind the PREINT
// override) and by the table build (preint_table.wgsl).
//
// LUT coordinates: x = (texel * lut_scale + lut_offset) * (n - 1), in LUT entries (n = LUT
// entries). The LUT's extinction sigma_ref(x) (per reference length) is piecewise linear in x,
// as lut_lookup reads it, and constant outside [0, n - 1] (lut_lookup clamps).
//
// Opacity, exact for any segment length L: with s linear over the segment, the optical depth is
// L * (mean of sigma_ref over [xf, xb]) / reference length, and the mean is
// (S(xb) - S(xf)) / (xb - xf) with S the prefix integral of sigma_ref, stored per LUT entry in
// `preint_sums` (.a, from the CPU in f64) and completed inside an entry in closed form
// (sigma_ref is linear there). Spans of at most two LUT cells use the trapezoid rule on their
// one or two linear pieces instead (exact too, and free of the cancellation of S(xb) - S(xf)).
// The f32 prefix difference errs by about 6e-8 * S(n - 1) / (xb - xf), with xb - xf > 2
// entries there: below 3e-5 for S(n - 1) < 1000, i.e. a mean sigma_ref over the domain below 1
// (an opacity below 0.63 per voxel on average).
//
// Colour, from a 2D table per LUT (`preint_table`, layer lut_first / n, PREINT_TABLE_SIZE^2
// texels over (xf, xb) in [0, n - 1]^2, bilinear): the emission C (premultiplied rgb) and the
// opacity A of a segment of the base step length (frame.step_size reference lengths), with
// self-attenuation, built by preint_table.wgsl. The segment's colour is C / A: exact for a
// constant-colour transfer function at any length; for a colour that varies inside the segment
// the weighting of front against back is that of the base length (a shorter or adaptive segment
// weighs its back a little differently) and the table's bilinear filter smooths colour changes
// narrower than a texel ((n - 1) / (PREINT_TABLE_SIZE - 1) LUT entries).
// PREINT_TABLE_SIZE comes from crates/vrt-gpu/src/passes/preintegration.rs (TABLE_SIZE).
#import "lib/counters.wgsl"
#import "lib/scene_bindings.wgsl"

// LUT coordinate (in entries) of texel value s, not clamped: values outside the transfer
// function's domain lie outside [0, n - 1], where the extinction is that of the nearer end.
fn preint_x(vi: VolumeInfo, s: f32, n: u32) -> f32 {
    return (s * vi.lut_scale + vi.lut_offset) * f32(n - 1u);
}

// The LUT's extinction (per reference length) at LUT coordinate x of the LUT at `first`.
fn preint_lut_sigma(first: u32, n: u32, x: f32) -> f32 {
    table_reads += 1u;
    let i0 = min(u32(x), n - 2u);
    let f = x - f32(i0);
    return mix(lut_at(first + i0).a, lut_at(first + i0 + 1u).a, f);
}

// S(x) = integral of the extinction over [0, x] (in LUT entries), exact for the piecewise-linear
// extinction.
fn preint_prefix(first: u32, n: u32, x: f32) -> f32 {
    table_reads += 1u;
    let i0 = min(u32(x), n - 2u);
    let f = x - f32(i0);
    let s0 = lut_at(first + i0).a;
    let s1 = lut_at(first + i0 + 1u).a;
    return preint_sum_at(first + i0).a + f * (s0 + 0.5 * (s1 - s0) * f);
}

// Mean extinction (per reference length) over the LUT coordinates between xa and xb (either
// order, not clamped): the optical depth of a segment of length L over which the value runs
// linearly from one to the other is L times this. The parts outside [0, n - 1] have the
// extinction of the nearer end (the LUT clamps), so a segment that leaves the transfer
// function's domain (a map's background below a density threshold) weighs its outside part.
fn preint_mean_sigma(first: u32, n: u32, xa: f32, xb: f32) -> f32 {
    let top = f32(n - 1u);
    let lo = min(xa, xb);
    let hi = max(xa, xb);
    let clo = clamp(lo, 0.0, top);
    let chi = clamp(hi, 0.0, top);
    let len = hi - lo;
    if chi - clo >= len {
        return preint_mean_sigma_inside(first, n, clo, chi);
    }
    let below = max(min(hi, 0.0) - lo, 0.0);
    let above = max(hi - max(lo, top), 0.0);
    var sum = below * lut_at(first).a + above * lut_at(first + n - 1u).a;
    if chi > clo {
        sum += (chi - clo) * preint_mean_sigma_inside(first, n, clo, chi);
    }
    return sum / len;
}

// preint_mean_sigma for 0 <= lo <= hi <= n - 1.
fn preint_mean_sigma_inside(first: u32, n: u32, lo: f32, hi: f32) -> f32 {
    let knot = floor(lo) + 1.0;
    if hi <= knot {
        // One LUT cell: the extinction is linear (also lo == hi).
        return 0.5 * (preint_lut_sigma(first, n, lo) + preint_lut_sigma(first, n, hi));
    }
    if hi <= knot + 1.0 {
        // Two linear pieces meeting at the knot.
        let sk = preint_lut_sigma(first, n, knot);
        let a = (preint_lut_sigma(first, n, lo) + sk) * (knot - lo);
        let b = (sk + preint_lut_sigma(first, n, hi)) * (hi - knot);
        return 0.5 * (a + b) / (hi - lo);
    }
    return (preint_prefix(first, n, hi) - preint_prefix(first, n, lo)) / (hi - lo);
}

// The LUT's colour at LUT coordinate x.
fn preint_lut_rgb(first: u32, n: u32, x: f32) -> vec3<f32> {
    table_reads += 1u;
    let i0 = min(u32(x), n - 2u);
    let f = x - f32(i0);
    return mix(lut_at(first + i0).rgb, lut_at(first + i0 + 1u).rgb, f);
}

// The table entry (C rgb, A) of the segment from LUT coordinate xf to xb of the LUT at `first`.
fn preint_table_at(first: u32, n: u32, xf: f32, xb: f32) -> vec4<f32> {
    table_reads += 1u;
    let scale = f32(PREINT_TABLE_SIZE - 1u) / f32(n - 1u);
    let uv = (vec2<f32>(xf, xb) * scale + 0.5) / f32(PREINT_TABLE_SIZE);
    return textureSampleLevel(preint_table, linear_clamp, uv, i32(first / n), 0.0);
}

// The segment whose value runs linearly from texel value sf (front) to sb (back) over world
// length `len`, as a sample to composite over that length like a midpoint sample: its colour
// (rgb; the table's, at the base length) and its mean extinction per world length (a; exact).
// A segment that leaves the transfer function's domain is split where its value crosses the
// domain's ends: the parts outside have the end's constant colour and extinction (exact), the
// part inside takes its colour from the table; the parts composite front to back.
fn preint_segment(vi: VolumeInfo, sf: f32, sb: f32, len: f32) -> vec4<f32> {
    let n = frame.lut_size;
    let first = vi.lut_first;
    let xf = preint_x(vi, sf, n);
    let xb = preint_x(vi, sb, n);
    let sigma = preint_mean_sigma(first, n, xf, xb);
    if sigma <= 0.0 {
        return vec4<f32>(0.0);
    }
    let top = f32(n - 1u);
    let cf = clamp(xf, 0.0, top);
    let cb = clamp(xb, 0.0, top);
    if cf == xf && cb == xb {
        return vec4<f32>(preint_table_rgb(first, n, xf, xb), sigma * vi.inv_reference_length);
    }
    if cf == cb {
        // Wholly outside, on one side: the end's colour.
        return vec4<f32>(preint_lut_rgb(first, n, cf), sigma * vi.inv_reference_length);
    }
    // Segment parameters (0 = front, 1 = back) where the value crosses 0 and n - 1.
    let d = xb - xf;
    var u0 = clamp((0.0 - xf) / d, 0.0, 1.0);
    var u1 = clamp((top - xf) / d, 0.0, 1.0);
    if u0 > u1 {
        let u = u0;
        u0 = u1;
        u1 = u;
    }
    // Three pieces [0, u0), [u0, u1), [u1, 1): the outer two outside (possibly empty).
    var c = vec3<f32>(0.0);
    var trans = 1.0;
    for (var k = 0u; k < 3u; k++) {
        let ua = select(select(u1, u0, k == 1u), 0.0, k == 0u);
        let ub = select(select(1.0, u1, k == 1u), u0, k == 0u);
        if ub <= ua {
            continue;
        }
        let xa = clamp(mix(xf, xb, ua), 0.0, top);
        let xc = clamp(mix(xf, xb, ub), 0.0, top);
        let s = preint_mean_sigma(first, n, xa, xc);
        let a = 1.0 - exp(-s * vi.inv_reference_length * len * (ub - ua));
        var rgb = preint_lut_rgb(first, n, xa);
        if k == 1u {
            rgb = preint_table_rgb(first, n, xa, xc);
        }
        c += (trans * a) * rgb;
        trans *= 1.0 - a;
    }
    var rgb = preint_lut_rgb(first, n, 0.5 * (cf + cb));
    if trans < 1.0 {
        rgb = c / (1.0 - trans);
    }
    return vec4<f32>(rgb, sigma * vi.inv_reference_length);
}

// The colour of a segment from LUT coordinate xf to xb (both in [0, n - 1]) from the table:
// C / A, or where the table has (almost) no opacity but the exact integral has some (a feature
// narrower than a texel) the colour at the segment's middle value.
fn preint_table_rgb(first: u32, n: u32, xf: f32, xb: f32) -> vec3<f32> {
    let e = preint_table_at(first, n, xf, xb);
    if e.a > 1.0e-4 {
        return e.rgb / e.a;
    }
    return preint_lut_rgb(first, n, 0.5 * (xf + xb));
}

// Extinction only (shadow rays): the segment's mean extinction per world length.
fn preint_segment_sigma(vi: VolumeInfo, sf: f32, sb: f32) -> f32 {
    let n = frame.lut_size;
    return preint_mean_sigma(vi.lut_first, n, preint_x(vi, sf, n), preint_x(vi, sb, n)) * vi.inv_reference_length;
}
