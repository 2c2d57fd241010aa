// Lit DVR (VolumeInfo.lit): gradient-based Blinn-Phong of volume samples from the scene's
// lights, the common sci-vis "shade" option. The normal is the field's gradient (central
// differences one voxel apart, iso_gradient); lighting is two-sided (a volume sample has no
// outside). The lit colour blends with the unlit one by the gradient magnitude, fully lit from
// LIT_FULL_GRADIENT of the value range per voxel, so homogeneous regions (zero gradient) keep
// exactly their unlit colour. No shadow rays per sample here.

const LIT_FULL_GRADIENT: f32 = 0.05;
const LIT_SPECULAR: f32 = 0.2;
const LIT_SHININESS: f32 = 32.0;

fn lit_sample_color(vi: VolumeInfo, inst: Instance, u: vec3<f32>, rgb: vec3<f32>, p_world: vec3<f32>, wd: vec3<f32>) -> vec3<f32> {
    let g = iso_gradient(vi, inst, u);
    let mag = length(g);
    // |g| is per world length; per voxel it is |g| * reference length = |g| / clamp_hi.w.
    let w = clamp(mag / (vi.inv_reference_length * LIT_FULL_GRADIENT), 0.0, 1.0);
    if w <= 0.0 {
        return rgb;
    }
    let n = g / mag;
    var c = rgb * frame.ambient;
    for (var i = 0u; i < frame.light_count; i++) {
        let l = lights[i];
        var ldir = l.position;
        if l.kind == LIGHT_POINT {
            ldir = normalize(l.position - p_world);
        }
        let ndl = abs(dot(n, ldir));
        let h = normalize(ldir - wd);
        let spec = pow(abs(dot(n, h)), LIT_SHININESS);
        c += l.color * (rgb * ndl + vec3<f32>(LIT_SPECULAR * spec));
    }
    return mix(rgb, c, w);
}
