//! Clipping controls: a volume instance's planes (axis X/Y/Z or a custom normal from two angles,
//! an offset across the instance's extent, a flip) and its box (min/max sliders per axis in
//! voxel indices), and the scene-wide planes with their "clip surfaces" switch. Every change is
//! an edit of the scene that `state::gpu_sync` hands to `Renderer::update`, which rewrites only
//! the clipping buffer (and an instance's record when its count changes): dragging a plane
//! never uploads the scene again.

use glam::Vec3;
use vrt_core::{ClipBox, ClipPlane, Scene, SceneClipPlane, Volume, VolumeInstance, MAX_CLIP_PLANES, MAX_SCENE_CLIP_PLANES};

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Axis {
    X,
    Y,
    Z,
    Custom,
}

/// The axis a unit normal lies along, if any.
fn axis_of(n: Vec3) -> Axis {
    let a = n.abs();
    let tol = 1e-5;
    if (a.x - 1.0).abs() < tol {
        Axis::X
    } else if (a.y - 1.0).abs() < tol {
        Axis::Y
    } else if (a.z - 1.0).abs() < tol {
        Axis::Z
    } else {
        Axis::Custom
    }
}

/// Azimuth (about z, from x) and elevation (from the xy plane) of a unit normal, in degrees.
pub fn angles_of(n: Vec3) -> (f32, f32) {
    (n.y.atan2(n.x).to_degrees(), n.z.clamp(-1.0, 1.0).asin().to_degrees())
}

/// The unit normal of azimuth and elevation in degrees.
pub fn normal_from_angles(azimuth: f32, elevation: f32) -> Vec3 {
    let (a, e) = (azimuth.to_radians(), elevation.to_radians());
    Vec3::new(e.cos() * a.cos(), e.cos() * a.sin(), e.sin())
}

/// Centre of a set of points and the half-extent of their projection onto `n`.
fn extent_along(corners: &[Vec3], n: Vec3) -> (Vec3, f32) {
    let c = corners.iter().fold(Vec3::ZERO, |a, &p| a + p) / corners.len().max(1) as f32;
    let half = corners.iter().map(|&p| (p - c).dot(n).abs()).fold(0.0f32, f32::max);
    (c, half.max(1e-6))
}

/// One plane through `point` keeping the side `normal` points to, over the world points
/// `corners` (the offset slider spans their extent along the normal): the axis, for a custom
/// normal its two angles, the offset from their centre, and a flip. Returns true on change.
pub fn plane_ui(ui: &mut egui::Ui, point: &mut [f32; 3], normal: &mut [f32; 3], corners: &[Vec3]) -> bool {
    let n0 = Vec3::from(*normal).normalize_or(Vec3::X);
    let custom_id = ui.make_persistent_id("custom-normal");
    let custom = ui.data(|d| d.get_temp::<bool>(custom_id)).unwrap_or(false);
    let mut axis = if custom { Axis::Custom } else { axis_of(n0) };
    let (c, _) = extent_along(corners, n0);
    let offset0 = (Vec3::from(*point) - c).dot(n0);
    let mut n = n0;
    let mut changed = false;
    super::fit::row(ui, |ui| {
        let before = axis;
        for (a, name) in [(Axis::X, "X"), (Axis::Y, "Y"), (Axis::Z, "Z"), (Axis::Custom, "custom")] {
            ui.selectable_value(&mut axis, a, name).on_hover_text(match a {
                Axis::Custom => "A normal set by two angles",
                _ => "A plane across this axis",
            });
        }
        if axis != before {
            ui.data_mut(|d| d.insert_temp(custom_id, axis == Axis::Custom));
            // Keep the side: the new axis points the way the old normal leaned.
            let pick = |v: Vec3| if n0.dot(v) < 0.0 { -v } else { v };
            n = match axis {
                Axis::X => pick(Vec3::X),
                Axis::Y => pick(Vec3::Y),
                Axis::Z => pick(Vec3::Z),
                Axis::Custom => n0,
            };
            changed |= n != n0;
        }
        if ui.small_button("flip").on_hover_text("Keep the other side").clicked() {
            n = -n;
            changed = true;
        }
    });
    if axis == Axis::Custom {
        let (mut az, mut el) = angles_of(n);
        super::fit::row(ui, |ui| {
            let a = ui.add(egui::Slider::new(&mut az, -180.0..=180.0).text("azimuth").suffix("°")).on_hover_text("Normal's angle about z, from x");
            let e = ui.add(egui::Slider::new(&mut el, -90.0..=90.0).text("elevation").suffix("°")).on_hover_text("Normal's angle out of the xy plane");
            if (a.changed() || e.changed()) && az.is_finite() && el.is_finite() {
                n = normal_from_angles(az, el);
                changed = true;
            }
        });
    }
    // The offset of the plane from the centre along its (possibly new) normal.
    let (_, half) = extent_along(corners, n);
    let mut offset = if changed { offset0 * n.dot(n0).signum() } else { offset0 };
    let slider = ui
        .add(egui::Slider::new(&mut offset, -half..=half).text("offset").max_decimals(3))
        .on_hover_text("Distance of the plane from the centre, along its normal");
    if (slider.changed() || changed) && offset.is_finite() {
        *point = (c + offset * n).into();
        *normal = n.into();
        changed = true;
    }
    changed
}

/// World corners of a volume instance's box.
fn instance_corners(vi: &VolumeInstance, v: &Volume) -> Vec<Vec3> {
    v.world_corners().iter().map(|&p| vi.transform.transform_point3(p)).collect()
}

/// The clipping planes and box of volume instance `i` (of volume `v`). Returns true on change.
pub fn instance_clip_ui(ui: &mut egui::Ui, i: usize, vi: &mut VolumeInstance, v: &Volume) -> bool {
    let mut changed = false;
    let corners = instance_corners(vi, v);
    let d = &mut vi.display;
    let title = format!("Clipping ({} planes{})", d.clip_planes.len(), if d.clip_box.is_some() { ", box" } else { "" });
    egui::CollapsingHeader::new(title).id_salt(("clip", i)).show(ui, |ui| {
        let mut remove = None;
        for (k, p) in d.clip_planes.iter_mut().enumerate() {
            ui.push_id(("clip-plane", i, k), |ui| {
                super::fit::row(ui, |ui| {
                    ui.label(format!("plane {k}"));
                    if ui.small_button("remove").on_hover_text("Remove this plane").clicked() {
                        remove = Some(k);
                    }
                });
                changed |= plane_ui(ui, &mut p.point, &mut p.normal, &corners);
            });
        }
        if let Some(k) = remove {
            d.clip_planes.remove(k);
            changed = true;
        }
        super::fit::row(ui, |ui| {
            if ui
                .add_enabled(d.clip_planes.len() < MAX_CLIP_PLANES, egui::Button::new("+ plane"))
                .on_hover_text(format!("Add a clipping plane through the centre (at most {MAX_CLIP_PLANES}); the side its normal points to is kept"))
                .clicked()
            {
                let (c, _) = extent_along(&corners, Vec3::X);
                d.clip_planes.push(ClipPlane { point: c.into(), normal: [1.0, 0.0, 0.0] });
                changed = true;
            }
            let mut on = d.clip_box.is_some();
            if ui.checkbox(&mut on, "box").on_hover_text("Clip to a box in voxel indices").changed() {
                d.clip_box = on.then(|| ClipBox { min: [-0.5; 3], max: v.dims.map(|n| n as f32 - 0.5) });
                changed = true;
            }
        });
        if let Some(b) = &mut d.clip_box {
            for (a, name) in ["i", "j", "k"].into_iter().enumerate() {
                let hi = v.dims[a] as f32 - 0.5;
                super::fit::row(ui, |ui| {
                    ui.label(name);
                    let lo_changed = ui.add(egui::Slider::new(&mut b.min[a], -0.5..=hi).text("min").max_decimals(1)).changed();
                    let hi_changed = ui.add(egui::Slider::new(&mut b.max[a], -0.5..=hi).text("max").max_decimals(1)).changed();
                    // min <= max: the slider just moved pushes the other one.
                    if lo_changed && b.min[a] > b.max[a] {
                        b.max[a] = b.min[a];
                    }
                    if hi_changed && b.max[a] < b.min[a] {
                        b.min[a] = b.max[a];
                    }
                    changed |= lo_changed || hi_changed;
                });
            }
        }
    });
    changed
}

/// The 8 corners of the scene's bounds (a unit box when empty).
fn scene_corners(scene: &Scene) -> Vec<Vec3> {
    let (lo, hi) = scene.bounds().unwrap_or((Vec3::splat(-0.5), Vec3::splat(0.5)));
    (0..8).map(|i| Vec3::new(if i & 1 == 0 { lo.x } else { hi.x }, if i & 2 == 0 { lo.y } else { hi.y }, if i & 4 == 0 { lo.z } else { hi.z })).collect()
}

/// The scene-wide clipping planes (`Scene::clip_planes`). Returns true on change.
pub fn scene_clip_ui(ui: &mut egui::Ui, scene: &mut Scene) -> bool {
    let mut changed = false;
    let corners = scene_corners(scene);
    let title = format!("Scene clipping ({} planes)", scene.clip_planes.len());
    egui::CollapsingHeader::new(title).id_salt("scene-clip").show(ui, |ui| {
        let mut remove = None;
        for (k, p) in scene.clip_planes.iter_mut().enumerate() {
            ui.push_id(("scene-clip-plane", k), |ui| {
                super::fit::row(ui, |ui| {
                    ui.label(format!("plane {k}"));
                    changed |= ui
                        .checkbox(&mut p.surfaces, "clip surfaces")
                        .on_hover_text("Also clip meshes and molecules: their inside shows through the cut, and the clipped part casts no shadow")
                        .changed();
                    if ui.small_button("remove").on_hover_text("Remove this plane").clicked() {
                        remove = Some(k);
                    }
                });
                changed |= plane_ui(ui, &mut p.point, &mut p.normal, &corners);
            });
        }
        if let Some(k) = remove {
            scene.clip_planes.remove(k);
            changed = true;
        }
        if ui
            .add_enabled(scene.clip_planes.len() < MAX_SCENE_CLIP_PLANES, egui::Button::new("+ scene plane"))
            .on_hover_text(format!(
                "Add a plane clipping every volume (and, with \"clip surfaces\", the meshes and molecules); at most {MAX_SCENE_CLIP_PLANES}"
            ))
            .clicked()
        {
            let (c, _) = extent_along(&corners, Vec3::X);
            scene.clip_planes.push(SceneClipPlane { point: c.into(), normal: [1.0, 0.0, 0.0], surfaces: true });
            changed = true;
        }
    });
    changed
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn angles_round_trip() {
        for n in [Vec3::new(1.0, 2.0, -0.5).normalize(), Vec3::new(-0.3, -0.1, 0.9).normalize(), Vec3::X] {
            let (a, e) = angles_of(n);
            assert!((normal_from_angles(a, e) - n).length() < 1e-5, "{n}");
        }
        assert_eq!(axis_of(-Vec3::Y), Axis::Y);
        assert_eq!(axis_of(Vec3::new(1.0, 1.0, 0.0).normalize()), Axis::Custom);
    }
}
