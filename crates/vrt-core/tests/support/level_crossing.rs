//! The CPU reference of an isosurface crossing, shared by the surface tests of vrt-core and
//! vrt-gpu (`#[path]`-included): the trilinear interpolation of a volume's voxel centres (what the
//! renderer's exact isosurface intersects) and the level crossing along a ray, by bisection.

use glam::Vec3;
use vrt_core::Volume;

/// Trilinear interpolation of the voxel centres at world point p (0 outside).
pub fn trilinear(v: &Volume, p: Vec3) -> f32 {
    let u = (p - v.origin) / Vec3::new(v.axes.x_axis.x, v.axes.y_axis.y, v.axes.z_axis.z);
    let f = u.floor();
    let t = u - f;
    let mut s = 0.0;
    for k in 0..8u32 {
        let o = Vec3::new((k & 1) as f32, ((k >> 1) & 1) as f32, ((k >> 2) & 1) as f32);
        let i = f + o;
        if i.min_element() < 0.0 || i.x >= v.dims[0] as f32 || i.y >= v.dims[1] as f32 || i.z >= v.dims[2] as f32 {
            continue;
        }
        let w = (if k & 1 == 1 { t.x } else { 1.0 - t.x }) * (if k & 2 == 2 { t.y } else { 1.0 - t.y }) * (if k & 4 == 4 { t.z } else { 1.0 - t.z });
        s += w * v.value(i.x as u32, i.y as u32, i.z as u32);
    }
    s
}

/// Distance from `from` along `dir` at which the field falls through `level` (bisection; the
/// field must be above the level at `from` and below it at `max`).
pub fn crossing(v: &Volume, from: Vec3, dir: Vec3, level: f32, max: f32) -> f32 {
    let (mut a, mut b) = (0.0f32, max);
    assert!(trilinear(v, from) > level && trilinear(v, from + dir * max) < level);
    for _ in 0..40 {
        let m = 0.5 * (a + b);
        if trilinear(v, from + dir * m) > level {
            a = m;
        } else {
            b = m;
        }
    }
    0.5 * (a + b)
}
