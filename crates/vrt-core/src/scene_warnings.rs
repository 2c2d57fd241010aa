//! Why a picture would come out empty or different from what was asked, said before it is
//! rendered: an isosurface level outside its data, a clip that keeps nothing of a volume, a
//! selection that matches no atom, a molecule so far from the origin that 32-bit floats cannot
//! draw it, and what the molecule readers noticed (MODEL oddities, capped bonds). The CLI
//! prints these lines on stderr; the viewer shows them among its messages.

use glam::{DVec3, Mat4, Vec3};

use crate::Scene;

/// Farthest molecule coordinate (Å, world) that is drawn without a warning: f32 spacing there
/// is 2^-4 Å (1e6 / 2^23 ≈ 0.12 Å at the limit), below a bond radius.
pub const MAX_MOLECULE_REACH: f64 = 1e6;

/// One line per reason a part of `scene` draws nothing or less than asked (empty when none).
pub fn scene_warnings(scene: &Scene) -> Vec<String> {
    let mut out = Vec::new();
    for m in &scene.molecules {
        for w in &m.warnings {
            out.push(format!("{}: {w}", m.display_name()));
        }
    }
    for v in &scene.volumes {
        for w in &v.warnings {
            out.push(format!("volume {}: {w}", v.name));
        }
    }
    for (i, vi) in scene.volume_instances.iter().enumerate().filter(|(_, vi)| vi.visible) {
        let Some(v) = scene.volumes.get(vi.volume) else { continue };
        let what = format!("volume instance {i} ({})", v.name);
        let (lo, hi) = (v.stats.min, v.stats.max);
        for s in &vi.display.isosurfaces {
            if lo.is_finite() && hi.is_finite() && (s.level < lo || s.level > hi) {
                out.push(format!("{what}: isosurface level {} lies outside the data range [{lo}, {hi}]; it draws nothing", s.level));
            }
        }
        if let Some(b) = &vi.display.clip_box {
            let keeps = (0..3).all(|a| b.max[a] >= -0.5 && b.min[a] <= v.dims[a] as f32 - 0.5 && b.min[a] <= b.max[a]);
            if !keeps {
                out.push(format!(
                    "{what}: the clip box {:?}..{:?} (voxel indices) misses the grid of {:?} voxels on some axis; nothing of the volume is drawn",
                    b.min, b.max, v.dims
                ));
            }
        }
        let corners = world_corners(v.unit_to_world(), vi.transform);
        let planes = vi
            .display
            .clip_planes
            .iter()
            .map(|p| (p.half_space(), "clip plane"))
            .chain(scene.clip_planes.iter().map(|p| (p.plane().half_space(), "scene clip plane")));
        for (h, kind) in planes {
            if corners.iter().all(|c| removed(h, *c)) {
                out.push(format!("{what}: the {kind} n = ({}, {}, {}), d = {} removes the whole volume; nothing of it is drawn", h[0], h[1], h[2], h[3]));
            }
        }
    }
    for (i, mi) in scene.molecule_instances.iter().enumerate().filter(|(_, mi)| mi.visible) {
        let Some(m) = scene.molecules.get(mi.molecule) else { continue };
        let what = format!("molecule instance {i} ({})", m.display_name());
        for (k, rep) in mi.representations.iter().enumerate() {
            if !rep.selection.mask(m).contains(&true) {
                out.push(format!(
                    "{what}: representation {k} selects none of the {} atoms (selection {}); it draws nothing",
                    m.atoms.len(),
                    crate::io::quote::quoted(rep.selection.as_str(), crate::io::quote::MAX_QUOTED_CHARS)
                ));
            }
        }
        if let Some((lo, hi)) = crate::molecule::geometry_bounds(m, &mi.representations) {
            let c = world_corners(Mat4::from_translation(lo) * Mat4::from_scale((hi - lo).max(Vec3::splat(1e-6))), mi.transform);
            let reach = c.iter().map(|p| p.abs().max_element()).fold(0.0, f64::max);
            let near = reach <= MAX_MOLECULE_REACH; // false for NaN as well
            if !near {
                out.push(format!(
                    "{what}: it lies {reach:.3e} Å from the world origin; 32-bit float coordinates cannot draw atoms there (at most {MAX_MOLECULE_REACH:.0e} Å), so it renders blank or blocky. Check its coordinates and transform"
                ));
            }
            let surface_planes = scene.clip_planes.iter().filter(|p| p.surfaces).map(|p| p.plane().half_space());
            for h in surface_planes {
                if c.iter().all(|p| removed(h, *p)) {
                    out.push(format!(
                        "{what}: the scene clip plane n = ({}, {}, {}), d = {} removes the whole molecule; nothing of it is drawn",
                        h[0], h[1], h[2], h[3]
                    ));
                }
            }
        }
    }
    out
}

/// World corners (f64) of the unit cube under `transform * unit_to_world`.
fn world_corners(unit_to_world: Mat4, transform: Mat4) -> [DVec3; 8] {
    let m = transform.as_dmat4() * unit_to_world.as_dmat4();
    std::array::from_fn(|i| m.transform_point3(DVec3::new((i & 1) as f64, ((i >> 1) & 1) as f64, ((i >> 2) & 1) as f64)))
}

/// Whether `p` lies strictly in the removed half of `n . x + d >= 0`.
fn removed(h: [f32; 4], p: DVec3) -> bool {
    let n = DVec3::new(h[0] as f64, h[1] as f64, h[2] as f64);
    n.dot(p) + (h[3] as f64) < 0.0
}
