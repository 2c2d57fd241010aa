//! Light: the head light, and azimuth / elevation of the first directional light, its colour
//! and intensity.

use glam::Vec3;
use vrt_core::Light;

use crate::state::ViewerApp;
use crate::tf_editor::color_edit;

/// (azimuth, elevation) in degrees of the direction *towards* the light, around +Y.
pub fn angles_of(direction: Vec3) -> (f32, f32) {
    let to_light = (-direction).normalize_or(Vec3::Y);
    let el = to_light.y.clamp(-1.0, 1.0).asin().to_degrees();
    let az = to_light.x.atan2(to_light.z).to_degrees();
    (az, el)
}

/// The light's `direction` (from the light into the scene) for azimuth / elevation in degrees.
pub fn direction_of(az_deg: f32, el_deg: f32) -> Vec3 {
    let (az, el) = (az_deg.to_radians(), el_deg.to_radians());
    -Vec3::new(el.cos() * az.sin(), el.sin(), el.cos() * az.cos())
}

pub fn light_panel(app: &mut ViewerApp, ui: &mut egui::Ui) {
    ui.heading("Light");
    ui.checkbox(&mut app.head_light, "head light")
        .on_hover_text("A light from just above and left of the camera that turns with it, added to the scene's lights (not saved in scene files)");
    let lights = &mut app.scene.lights;
    let n_lights = lights.len();
    let Some(k) = lights.iter().position(|l| matches!(l, Light::Directional { .. })) else {
        ui.weak("No directional light.");
        if ui.button("Add a directional light").clicked() {
            lights.push(Light::Directional { direction: direction_of(40.0, 50.0), color: [1.0; 3], intensity: 1.0 });
        }
        return;
    };
    let Light::Directional { direction, color, intensity } = &mut lights[k] else { return };
    // Angles persist in egui memory so the azimuth survives passing through the poles.
    let id = ui.make_persistent_id("light-angles");
    let (mut az, mut el) = ui
        .data_mut(|d| d.get_temp::<(f32, f32, Vec3)>(id))
        .filter(|(_, _, dir)| *dir == *direction)
        .map(|(a, e, _)| (a, e))
        .unwrap_or_else(|| angles_of(*direction));
    let mut changed = false;
    changed |= ui.add(egui::Slider::new(&mut az, -180.0..=180.0).text("azimuth °")).changed();
    changed |= ui.add(egui::Slider::new(&mut el, -89.0..=89.0).text("elevation °")).changed();
    if changed {
        *direction = direction_of(az, el);
    }
    ui.data_mut(|d| d.insert_temp(id, (az, el, *direction)));
    ui.add(egui::Slider::new(intensity, 0.0..=4.0).text("intensity"));
    super::fit::row(ui, |ui| {
        ui.label("colour");
        color_edit(ui, color);
    });
    if n_lights > 1 {
        ui.weak(format!("{n_lights} lights in the scene; the sliders move the first directional one"));
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn angles_round_trip() {
        let d = Vec3::new(-0.4, -0.8, -0.5).normalize();
        let (az, el) = angles_of(d);
        assert!((direction_of(az, el) - d).length() < 1e-5);
        assert!((el - 50.9).abs() < 0.5, "elevation {el}");
    }
}
