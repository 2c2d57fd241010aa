//! Which bricks a view wants, chosen on the CPU from the camera: every level-0 brick that is
//! needed (its range is seen by a transfer function or holds a level) and whose box meets the
//! view frustum asks for the brick covering it at the level its screen-space voxel footprint
//! asks for (one level-0 voxel to a pixel or finer: level 0; 2 voxels: level 1; ...). Coarse
//! bricks come first, then nearer ones, so the picture refines from coarse to fine. With the
//! rays' feedback (`flagged`: the level-0 bricks that rays sampled while they were not
//! resident), each wanted brick says whether a ray asked for it: occluded or skipped bricks
//! then stay off the GPU.

use glam::{Mat4, Vec3};
use vrt_core::Camera;

use super::cache::BrickKey;
use super::LevelPages;

/// A view: the camera, the image size and the volume's unit-to-world transform.
pub struct View<'a> {
    pub camera: &'a Camera,
    pub width: u32,
    pub height: u32,
    pub unit_to_world: Mat4,
    pub lod_bias: f32,
}

/// The wanted bricks (levels of bricks of `brick` voxels), best first: coarse levels, then near;
/// each with whether a level-0 brick it stands for is in `flagged` (all are without feedback).
pub fn wanted(levels: &[LevelPages], brick: u32, needed: &[Vec<bool>], flagged: Option<&[bool]>, view: &View) -> Vec<(BrickKey, bool)> {
    let basis = view.camera.basis(view.width as f32 / view.height.max(1) as f32);
    let (u2, v2) = (basis.u.length_squared().max(1e-30), basis.v.length_squared().max(1e-30));
    let l0 = &levels[0];
    // World size of a level-0 voxel: the longest voxel edge.
    let m = view.unit_to_world;
    let voxel = (0..3).map(|k| (m.col(k).truncate() / l0.dims[k] as f32).length()).fold(0.0f32, f32::max);
    let pixel_at = |depth: f32| {
        let h = basis.v.length();
        if basis.orthographic {
            2.0 * h / view.height as f32
        } else {
            2.0 * h * depth.max(0.0) / view.height as f32
        }
    };
    let top = levels.len() - 1;
    let mut best: std::collections::HashMap<BrickKey, (f32, bool)> = std::collections::HashMap::new();
    for i in 0..l0.count() {
        if !needed[0][i as usize] {
            continue;
        }
        let b = l0.coords(i);
        let lo = Vec3::from(std::array::from_fn::<f32, 3, _>(|k| (b[k] * brick) as f32 / l0.dims[k] as f32));
        let hi = Vec3::from(std::array::from_fn::<f32, 3, _>(|k| (((b[k] + 1) * brick).min(l0.dims[k])) as f32 / l0.dims[k] as f32));
        // Frustum test of the brick's box: the screen rectangle of its corners (a box with a
        // corner behind the eye counts as seen).
        let (mut sx, mut sy) = ([f32::INFINITY, f32::NEG_INFINITY], [f32::INFINITY, f32::NEG_INFINITY]);
        let (mut behind, mut dmin) = (false, f32::INFINITY);
        for c in 0..8 {
            let p = Vec3::new(if c & 1 == 0 { lo.x } else { hi.x }, if c & 2 == 0 { lo.y } else { hi.y }, if c & 4 == 0 { lo.z } else { hi.z });
            let rel = m.transform_point3(p) - basis.eye;
            let z = rel.dot(basis.w);
            dmin = dmin.min(z);
            let (x, y) = (rel.dot(basis.u) / u2, rel.dot(basis.v) / v2);
            let (x, y) = if basis.orthographic {
                (x, y)
            } else if z <= 1e-6 {
                behind = true;
                (0.0, 0.0)
            } else {
                (x / z, y / z)
            };
            sx = [sx[0].min(x), sx[1].max(x)];
            sy = [sy[0].min(y), sy[1].max(y)];
        }
        if !behind && (sx[0] > 1.0 || sx[1] < -1.0 || sy[0] > 1.0 || sy[1] < -1.0) {
            continue;
        }
        if !basis.orthographic && !behind && dmin <= 0.0 {
            continue;
        }
        let ratio = pixel_at(dmin.max(0.0)) / voxel.max(1e-30);
        let level = ((ratio.max(1e-30).log2() + view.lod_bias).floor().max(0.0) as usize).min(top);
        let lp = &levels[level];
        // A file's level may be rounded down (13 -> 6 voxels): its last brick covers the rest.
        let lb: [u32; 3] = std::array::from_fn(|k| (b[k] >> level).min(lp.bricks[k] - 1));
        let index = lb[0] + lp.bricks[0] * (lb[1] + lp.bricks[1] * lb[2]);
        if !needed[level][index as usize] {
            continue;
        }
        let key = BrickKey { level: level as u32, index };
        let e = best.entry(key).or_insert((f32::INFINITY, false));
        e.0 = e.0.min(dmin);
        e.1 |= flagged.is_none_or(|f| f[i as usize]);
    }
    let mut out: Vec<(BrickKey, (f32, bool))> = best.into_iter().collect();
    out.sort_by(|a, b| b.0.level.cmp(&a.0.level).then(a.1 .0.total_cmp(&b.1 .0)).then(a.0.cmp(&b.0)));
    out.into_iter().map(|(k, (_, f))| (k, f)).collect()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::stream::StreamSlot;
    use vrt_core::Projection;

    fn slot() -> StreamSlot {
        StreamSlot::plan(&vrt_core::pyramid::level_dims([64, 64, 64], 16), 16, 1, 1 << 30, 0, 0, 4096).unwrap()
    }

    fn all(s: &StreamSlot) -> Vec<Vec<bool>> {
        s.levels.iter().map(|l| vec![true; l.count() as usize]).collect()
    }

    /// An orthographic view whose pixel is smaller than a voxel wants all of level 0 in view;
    /// one whose pixel covers 4 voxels wants level 2; a view of one corner culls the rest.
    #[test]
    fn level_by_footprint_and_frustum() {
        let s = slot();
        let unit = Mat4::from_translation(Vec3::splat(-0.5));
        let cam = |h: f32, target: Vec3| Camera { eye: target + Vec3::Z * 5.0, target, up: Vec3::Y, projection: Projection::Orthographic { height: h } };
        let c = cam(1.2, Vec3::ZERO);
        let w = wanted(&s.levels, 16, &all(&s), None, &View { camera: &c, width: 128, height: 128, unit_to_world: unit, lod_bias: 0.0 });
        assert_eq!(w.len(), 64, "1.2 / 128 world per pixel, 1/64 per voxel: level 0, every brick");
        assert!(w.iter().all(|k| k.0.level == 0));
        let w = wanted(&s.levels, 16, &all(&s), None, &View { camera: &c, width: 32, height: 32, unit_to_world: unit, lod_bias: 0.0 });
        assert!(w.iter().all(|k| k.0.level == 1), "2.4 voxels a pixel: level 1");
        let w = wanted(&s.levels, 16, &all(&s), None, &View { camera: &c, width: 32, height: 32, unit_to_world: unit, lod_bias: 1.0 });
        assert!(w.iter().all(|k| k.0.level == 2) && w.len() == 1, "one level coarser with a bias of 1");
        // Looking at the corner (-0.5, -0.5) with a window of 0.2: the bricks at x, y = 0 only.
        let c = cam(0.2, Vec3::new(-0.45, -0.45, 0.0));
        let w = wanted(&s.levels, 16, &all(&s), None, &View { camera: &c, width: 128, height: 128, unit_to_world: unit, lod_bias: 0.0 });
        assert_eq!(w.len(), 4, "{w:?}");
        assert!(w.iter().all(|k| k.0.level == 0 && s.levels[0].coords(k.0.index)[..2] == [0, 0]));
        // Bricks not needed are never wanted.
        let mut need = all(&s);
        need[0][0] = false;
        let w = wanted(&s.levels, 16, &need, None, &View { camera: &c, width: 128, height: 128, unit_to_world: unit, lod_bias: 0.0 });
        assert_eq!(w.len(), 3);
        assert!(w.iter().all(|k| k.1), "without feedback every wanted brick counts as asked for");
        // Feedback: of the corner's four bricks the rays asked for brick 16 (z = 1) only.
        let mut flagged = vec![false; 64];
        flagged[16] = true;
        let w = wanted(&s.levels, 16, &all(&s), Some(&flagged), &View { camera: &c, width: 128, height: 128, unit_to_world: unit, lod_bias: 0.0 });
        let asked: Vec<u32> = w.iter().filter(|k| k.1).map(|k| k.0.index).collect();
        assert_eq!((w.len(), asked), (4, vec![16]));
    }
}
