// Planes (vrt_core::planes): triangles whose material is textured from a volume instance
// (Material.tex_volume != NONE). At the hit point the volume's value is read with f32 trilinear
// weights (iso_march's volume_value_exact; over `slab` samples along the plane's normal, their
// maximum or mean) and shown through the material's colour-map LUT, unlit: a slice shows the
// volume's values exactly as the colour map gives them, whatever the lights.
#import "lib/scene_bindings.wgsl"
#import "lib/bvh_functions.wgsl"
#import "lib/iso_functions.wgsl"
#import "lib/shading_functions.wgsl"

fn is_plane_material(m: u32) -> bool {
    return material_at(m).tex_volume != NONE;
}

// The colour of a plane hit (straight, not premultiplied).
fn plane_color(hit: Hit, sp: SurfacePoint) -> vec3<f32> {
    let m = material_at(sp.mat);
    let vi = volume_at(m.tex_volume);
    let u = xform_point(surface_instance_at(hit.inst).world_to_object, sp.p);
    let n = max(m.tex_slab & 0xffffu, 1u);
    let use_max = (m.tex_slab & 0x10000u) != 0u;
    var acc = 0.0;
    if use_max {
        acc = -INF;
    }
    for (var k = 0u; k < n; k++) {
        let uk = clamp(u + m.tex_slab_step * (f32(k) - 0.5 * f32(n - 1u)), vec3<f32>(0.0), vec3<f32>(1.0));
        let s = volume_value_exact(vi, uk);
        if use_max {
            acc = max(acc, s);
        } else {
            acc += s;
        }
    }
    if !use_max {
        acc /= f32(n);
    }
    let lc = clamp(acc * m.tex_lut_scale + m.tex_lut_offset, 0.0, 1.0) * f32(COLOR_LUT_SIZE - 1u);
    let i0 = min(u32(lc), COLOR_LUT_SIZE - 2u);
    let f = lc - f32(i0);
    return mix(lut_at(m.tex_lut_first + i0).rgb, lut_at(m.tex_lut_first + i0 + 1u).rgb, f);
}
