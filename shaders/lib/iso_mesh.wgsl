// Mesh style of an isosurface (vrt_core::IsoStyle::Mesh): the surface is drawn only along the
// curves where it crosses the voxel grid planes (x = i, y = j, z = k in voxel coordinates, the
// planes through voxel centres), `line_width` pixels wide on screen; elsewhere the ray goes on
// through the crossing as if there were no surface. The primary loop asks iso_mesh_hides for every
// crossing the march returns (primary.wgsl) before shading it.
//
// Width on screen: for grid axis a, f(x) = voxel coordinate a of world point x, whose distance
// to the nearest plane is d = |f - round(f)| voxels. Moving the pixel by a world offset e in the
// image plane moves the hit along the surface by e - wd (n . e) / (n . wd), so f changes by
// e . q with q = grad f - n (grad f . wd) / (n . wd); the pixel lies on the line where
// d <= (line_width / 2) * pixel * |q projected on the image plane| (the analytic twin of a
// fragment shader's fwidth). Uses iso_march's gradient and the view's camera.
#import "lib/scene_bindings.wgsl"
#import "lib/bvh_functions.wgsl"
#import "lib/march_types.wgsl"
#import "lib/iso_functions.wgsl"

// World size of one pixel at ray parameter t along unit direction wd (at the depth t (wd . w)
// for a perspective camera; the same everywhere for an orthographic one).
// Over the whole image's height (view.window.w): a tile's window spans part of it.
fn pixel_world_size(t: f32, wd: vec3<f32>) -> f32 {
    let h = 2.0 * length(view.cam_v) / f32(view.window.w);
    if (view.flags & FLAG_ORTHO) != 0u {
        return h;
    }
    return h * t * max(dot(wd, view.cam_w), 1e-6);
}

// True when the crossing the march stopped at (st.iso_*) belongs to a mesh-style isosurface and
// the pixel lies between its lines: the caller resumes the march behind it without shading.
fn iso_mesh_hides(st: MarchState, wo: vec3<f32>, wd: vec3<f32>) -> bool {
    let lvl = iso_at(st.iso_level);
    if lvl.style != 1u {
        return false;
    }
    let inst = volume_instance_at(st.iso_slot);
    let vi = volume_at(st.iso_vol);
    let u = xform_point(inst.world_to_object, wo + wd * st.iso_t);
    let g = iso_gradient(vi, inst, u);
    let len = length(g);
    if len <= 0.0 {
        return false;
    }
    let n = g / len;
    let ndw = dot(n, wd);
    if abs(ndw) < 1e-4 {
        // Seen edge-on: every grid line crosses the pixel.
        return false;
    }
    let half = 0.5 * lvl.line_width * pixel_world_size(st.iso_t, wd);
    let dims = vec3<f32>(vi.dims);
    let vox = u * dims - 0.5;
    for (var a = 0u; a < 3u; a++) {
        let grad = inst.world_to_object[a].xyz * dims[a];
        var q = grad - n * (dot(grad, wd) / ndw);
        q -= wd * dot(q, wd);
        let d = abs(vox[a] - round(vox[a]));
        if d <= half * length(q) {
            return false;
        }
    }
    return true;
}
