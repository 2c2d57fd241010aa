// Lit DVR (VolumeInfo.lit): gradient-based Blinn-Phong of volume samples from the scene's
// lights, the common sci-vis "shade" option. The normal is the field's gradient (central
// differences one voxel apart, iso_gradient); lighting is two-sided (a volume sample has no
// outside). The lit colour blends with the unlit one by the gradient magnitude, fully lit from
// LIT_FULL_GRADIENT of the value range per voxel, so homogeneous regions (zero gradient) keep
// exactly their unlit colour. No shadow rays per sample here.
#import "lib/counters.wgsl"
#import "lib/scene_bindings.wgsl"
#import "lib/iso_functions.wgsl"
#import "lib/shading_functions.wgsl"

const LIT_FULL_GRADIENT: f32 = 0.05;
const LIT_SPECULAR: f32 = 0.2;
const LIT_SHININESS: f32 = 32.0;

fn lit_sample_color(vi: VolumeInfo, inst: Instance, u: vec3<f32>, rgb: vec3<f32>, p_world: vec3<f32>, wd: vec3<f32>, tr: vec4<f32>) -> vec3<f32> {
    let base = rgb * shadow_factor(tr);
    let g = iso_gradient(vi, inst, u);
    let mag = length(g);
    // |g| is per world length; per voxel it is |g| * reference length = |g| / clamp_hi.w.
    let w = clamp(mag / (vi.inv_reference_length * LIT_FULL_GRADIENT), 0.0, 1.0);
    if w <= 0.0 {
        return base;
    }
    let n = g / mag;
    var c = rgb * frame.ambient;
    for (var i = 0u; i < frame.light_count; i++) {
        let l = light_at(i);
        var ldir = l.position;
        if l.kind == LIGHT_POINT {
            ldir = normalize(l.position - p_world);
        }
        let ndl = abs(dot(n, ldir));
        let h = normalize(ldir - wd);
        let spec = pow(abs(dot(n, h)), LIT_SHININESS);
        c += light_share(tr, i) * l.color * (rgb * ndl + vec3<f32>(LIT_SPECULAR * spec));
    }
    return mix(base, c, w);
}

// Volume self-shadowing (VolumeDisplay::shadows, VolumeInfo.shadow_slot != NONE): how much of each
// of the first SHADOW_LIGHTS lights reaches a sample, as a transmittance per light (1 =
// unshadowed), through every volume (this one included) and, with shadows on, the surfaces.
// Read from the light atlas (light_volume.wgsl, precomputed per instance on a light grid) or,
// in the SHADOW_RAYS pipeline, marched now: one shadow ray per light and sample (the reference).
override SHADOW_RAYS: bool = false;

fn sample_shadow(vi: VolumeInfo, u: vec3<f32>, p_world: vec3<f32>) -> vec4<f32> {
    if SHADOW_RAYS {
        var t = vec4<f32>(1.0);
        for (var i = 0u; i < min(frame.light_count, SHADOW_LIGHTS); i++) {
            t[i] = light_transmittance(p_world, i);
        }
        return t;
    }
    let tc = clamp(vi.shadow_offset + u * vi.shadow_scale, vi.shadow_lo, vi.shadow_hi);
    table_reads += 1u;
    return textureSampleLevel(shadow_atlas, linear_clamp, tc, 0.0);
}

// Transmittance towards light i (lights past the first SHADOW_LIGHTS are not shadowed).
fn light_share(tr: vec4<f32>, i: u32) -> f32 {
    if i < SHADOW_LIGHTS {
        return tr[i];
    }
    return 1.0;
}

// Shadow factor of a sample's colour, per channel: the share of the light falling on it (the
// ambient term plus each light's colour) that reaches it. Exactly 1 where nothing is in the way,
// so an unshadowed volume keeps its unlit colour; exp(-tau) in the shadow of optical depth tau
// with one white light and no ambient term.
fn shadow_factor(tr: vec4<f32>) -> vec3<f32> {
    var reach = vec3<f32>(frame.ambient);
    var all = vec3<f32>(frame.ambient);
    for (var i = 0u; i < frame.light_count; i++) {
        let c = light_at(i).color;
        all += c;
        reach += c * light_share(tr, i);
    }
    return select(reach / all, vec3<f32>(1.0), all <= vec3<f32>(0.0));
}

// The colour of a DVR sample of instance vi at unit position u (world p_world) before AO: lit
// DVR and self-shadowing applied as the instance asks.
fn shade_sample(vi: VolumeInfo, inst: Instance, u: vec3<f32>, rgb: vec3<f32>, p_world: vec3<f32>, wd: vec3<f32>) -> vec3<f32> {
    var tr = vec4<f32>(1.0);
    if vi.shadow_slot != NONE {
        tr = sample_shadow(vi, u, p_world);
    }
    if vi.lit != 0u {
        return lit_sample_color(vi, inst, u, rgb, p_world, wd, tr);
    }
    if vi.shadow_slot != NONE {
        return rgb * shadow_factor(tr);
    }
    return rgb;
}
