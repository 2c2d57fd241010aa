// Pre-integrated transfer functions (Engel, Kraus and Ertl 2001, "High-quality pre-integrated
// volume rendering using hardware-accelerated pixel shading"): a march step [t, end) takes the
// field's value at both ends, sf and sb, assumes it linear in between, and composites the
// emission-absorption integral of the transfer function over that segment instead of one
// midpoint sample. Read by the march (volume_functions.wgsl, iso_march.wgsl, behind the PREINT
// override) and by the table build (preint_table.wgsl).
//
// LUT coordinates: x = clamp(texel * lut_scale + lut_offset, 0, 1) * (n - 1), in LUT entries
// (n = LUT entries). The LUT's extinction sigma_ref(x) (per reference length) is piecewise
// linear in x, as lut_lookup reads it.
//
// Opacity, exact for any segment length L: with s linear over the segment, the optical depth is
// L * (mean of sigma_ref over [xf, xb]) / reference length, and the mean is
// (S(xb) - S(xf)) / (xb - xf) with S the prefix integral of sigma_ref, stored per LUT entry in
// `preint_sums` (.a, from the CPU in f64) and completed inside an entry in closed form
// (sigma_ref is linear there). Spans of at most two LUT cells use the trapezoid rule on their
// one or two linear pieces instead (exact too, and free of the cancellation of S(xb) - S(xf)).
// The f32 prefix difference errs by about 6e-8 * S(1) / (xb - xf) with xb - xf >= 1 entry:
// below 1e-4 for S(1) < 1000, i.e. any transfer function whose mean extinction over the whole
// domain is below one opaque voxel per entry-sum of about 1000 (sigma_ref < 1 on average).
//
// Colour, from a 2D table per LUT (`preint_table`, layer lut_first / n, PREINT_TABLE_SIZE^2
// texels over (xf, xb) in [0, n - 1]^2, bilinear): the emission C (premultiplied rgb) and the
// opacity A of a segment of the base step length (frame.step_size reference lengths), with
// self-attenuation, built by preint_table.wgsl. The segment's colour is C / A: exact for a
// constant-colour transfer function at any length; for a colour that varies inside the segment
// the weighting of front against back is that of the base length (a shorter or adaptive segment
// weighs its back a little differently) and the table's bilinear filter smooths colour changes
// narrower than a texel ((n - 1) / (PREINT_TABLE_SIZE - 1) LUT entries).
#import "lib/scene_bindings.wgsl"

// Texels per side of a pre-integration table (crates/vrt-gpu/src/passes/preintegration.rs has
// the same number as TABLE_SIZE).
const PREINT_TABLE_SIZE: u32 = 256u;

// LUT coordinate (in entries, [0, n - 1]) of texel value s.
fn preint_x(vi: VolumeInfo, s: f32, n: u32) -> f32 {
    return clamp(s * vi.lut_scale + vi.lut_offset, 0.0, 1.0) * f32(n - 1u);
}

// The LUT's extinction (per reference length) at LUT coordinate x of the LUT at `first`.
fn preint_lut_sigma(first: u32, n: u32, x: f32) -> f32 {
    let i0 = min(u32(x), n - 2u);
    let f = x - f32(i0);
    return mix(luts[first + i0].a, luts[first + i0 + 1u].a, f);
}

// S(x) = integral of the extinction over [0, x] (in LUT entries), exact for the piecewise-linear
// extinction.
fn preint_prefix(first: u32, n: u32, x: f32) -> f32 {
    let i0 = min(u32(x), n - 2u);
    let f = x - f32(i0);
    let s0 = luts[first + i0].a;
    let s1 = luts[first + i0 + 1u].a;
    return preint_sums[first + i0].a + f * (s0 + 0.5 * (s1 - s0) * f);
}

// Mean extinction (per reference length) over the LUT coordinates between xa and xb (either
// order): the optical depth of a segment of length L over which the value runs linearly from
// one to the other is L times this.
fn preint_mean_sigma(first: u32, n: u32, xa: f32, xb: f32) -> f32 {
    let lo = min(xa, xb);
    let hi = max(xa, xb);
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
    let i0 = min(u32(x), n - 2u);
    let f = x - f32(i0);
    return mix(luts[first + i0].rgb, luts[first + i0 + 1u].rgb, f);
}

// The table entry (C rgb, A) of the segment from LUT coordinate xf to xb of the LUT at `first`.
fn preint_table_at(first: u32, n: u32, xf: f32, xb: f32) -> vec4<f32> {
    let scale = f32(PREINT_TABLE_SIZE - 1u) / f32(n - 1u);
    let uv = (vec2<f32>(xf, xb) * scale + 0.5) / f32(PREINT_TABLE_SIZE);
    return textureSampleLevel(preint_table, linear_clamp, uv, i32(first / n), 0.0);
}

// The segment whose value runs linearly from texel value sf (front) to sb (back), as a sample
// to composite over the segment's length like a midpoint sample: its colour (from the table at
// the base length; rgb) and its mean extinction per world length (exact; a).
fn preint_segment(vi: VolumeInfo, sf: f32, sb: f32) -> vec4<f32> {
    let n = frame.lut_size;
    let xf = preint_x(vi, sf, n);
    let xb = preint_x(vi, sb, n);
    let sigma = preint_mean_sigma(vi.lut_first, n, xf, xb);
    if sigma <= 0.0 {
        return vec4<f32>(0.0);
    }
    let e = preint_table_at(vi.lut_first, n, xf, xb);
    // Where the table has (almost) no opacity but the exact integral has some (a feature
    // narrower than a texel): the colour at the segment's middle value.
    var rgb = preint_lut_rgb(vi.lut_first, n, 0.5 * (xf + xb));
    if e.a > 1.0e-4 {
        rgb = e.rgb / e.a;
    }
    return vec4<f32>(rgb, sigma * vi.inv_reference_length);
}

// Extinction only (shadow rays): the segment's mean extinction per world length.
fn preint_segment_sigma(vi: VolumeInfo, sf: f32, sb: f32) -> f32 {
    let n = frame.lut_size;
    return preint_mean_sigma(vi.lut_first, n, preint_x(vi, sf, n), preint_x(vi, sb, n)) * vi.inv_reference_length;
}
