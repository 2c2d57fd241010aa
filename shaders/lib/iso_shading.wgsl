// The surface point of an isosurface hit returned by the march (iso_march.wgsl), shaded by
// shade_surface like a triangle: position on the ray, normal from the field's gradient facing
// the viewer, the isosurface's material (its colour from the colouring volume when the instance
// is coloured by one).
#import "lib/bvh_functions.wgsl"
#import "lib/scene_bindings.wgsl"
#import "lib/march_types.wgsl"
#import "lib/volume_functions.wgsl"
#import "lib/iso_functions.wgsl"
#import "lib/shading_functions.wgsl"

fn iso_surface_point(st: MarchState, wo: vec3<f32>, wd: vec3<f32>) -> SurfacePoint {
    let inst = volume_instance_at(st.iso_slot);
    let vi = volume_at(st.iso_vol);
    var sp: SurfacePoint;
    sp.p = wo + wd * st.iso_t;
    let u = xform_point(inst.world_to_object, sp.p);
    let g = iso_gradient(vi, inst, u);
    let len = length(g);
    var n = select(-wd, g / len, len > 0.0);
    if dot(n, wd) > 0.0 {
        n = -n;
    }
    sp.n = n;
    sp.ng = n;
    sp.mat = iso_at(st.iso_level).material;
    sp.albedo = material_at(sp.mat).diffuse;
    if vi.color_on != 0u {
        sp.albedo = color_by_volume(vi, u, sp.albedo);
    }
    return sp;
}
