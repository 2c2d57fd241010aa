//! Drawn over the view: an axes triad (the world x, y and z axes as the camera sees them) and a
//! scale bar (a round world length at the camera's target distance); and the help window with
//! the keyboard shortcuts (`crate::shortcuts`).

use egui::{pos2, vec2, Color32, Stroke};
use vrt_core::{Camera, Projection};

use crate::shortcuts::{key_label, POINTER, SHORTCUTS};

/// The world x, y, z axes in the bottom-left corner of `rect`, as the camera sees them.
pub fn axes_triad(painter: &egui::Painter, rect: egui::Rect, camera: &Camera) {
    let b = camera.basis(rect.width() / rect.height().max(1.0));
    let (u, v) = (b.u.normalize_or_zero(), b.v.normalize_or_zero());
    let o = rect.left_bottom() + vec2(36.0, -56.0);
    let len = 24.0;
    let axes = [
        (glam::Vec3::X, "x", Color32::from_rgb(235, 80, 70)),
        (glam::Vec3::Y, "y", Color32::from_rgb(90, 200, 90)),
        (glam::Vec3::Z, "z", Color32::from_rgb(90, 140, 255)),
    ];
    // Farthest first, so the nearest axis is drawn on top.
    let mut order: Vec<usize> = (0..3).collect();
    order.sort_by(|&a, &c| b.w.dot(axes[c].0).total_cmp(&b.w.dot(axes[a].0)));
    for k in order {
        let (a, name, color) = axes[k];
        let d = vec2(a.dot(u), -a.dot(v)) * len;
        painter.line_segment([o, o + d], Stroke::new(2.0, color));
        painter.text(o + d * 1.25, egui::Align2::CENTER_CENTER, name, egui::FontId::proportional(12.0), color);
    }
}

/// World units per screen point at the camera's target (perspective) or anywhere (orthographic).
pub fn world_per_point(camera: &Camera, view_height_points: f32) -> f32 {
    let h = match camera.projection {
        Projection::Perspective { fov_y_deg } => 2.0 * (camera.eye - camera.target).length() * (fov_y_deg.to_radians() * 0.5).tan(),
        Projection::Orthographic { height } => height,
    };
    h / view_height_points.max(1.0)
}

/// The largest length of the form 1, 2 or 5 times a power of ten not longer than `max`.
pub fn round_length(max: f32) -> f32 {
    if !(max.is_finite() && max > 0.0) {
        return 0.0;
    }
    let p = 10f32.powf(max.log10().floor());
    [5.0, 2.0, 1.0].iter().map(|m| m * p).find(|&l| l <= max).unwrap_or(p)
}

/// A scale bar in the bottom-right corner of `rect`: a round length at the target distance.
pub fn scale_bar(painter: &egui::Painter, rect: egui::Rect, camera: &Camera, unit: &str) {
    let wpp = world_per_point(camera, rect.height());
    let len = round_length(wpp * 120.0);
    if len <= 0.0 {
        return;
    }
    let px = len / wpp;
    let right = rect.right_bottom() + vec2(-16.0, -40.0);
    let c = Color32::from_gray(230);
    painter.line_segment([right - vec2(px, 0.0), right], Stroke::new(3.0, c));
    let label = if len >= 1.0 { format!("{len:.0} {unit}") } else { format!("{len} {unit}") };
    painter.text(pos2(right.x - px * 0.5, right.y - 4.0), egui::Align2::CENTER_BOTTOM, label, egui::FontId::proportional(12.0), c);
}

/// The help window: the keyboard shortcuts and pointer controls.
pub fn help_window(open: &mut bool, ctx: &egui::Context) {
    egui::Window::new("Help").open(open).default_width(360.0).show(ctx, |ui| {
        ui.strong("Keyboard");
        egui::Grid::new("help-keys").num_columns(2).striped(true).show(ui, |ui| {
            for s in SHORTCUTS {
                ui.monospace(key_label(s));
                ui.label(s.text);
                ui.end_row();
            }
        });
        ui.add_space(6.0);
        ui.strong("Pointer on the view");
        egui::Grid::new("help-pointer").num_columns(2).striped(true).show(ui, |ui| {
            for (k, t) in POINTER {
                ui.monospace(*k);
                ui.label(*t);
                ui.end_row();
            }
        });
        ui.add_space(6.0);
        ui.label("Files: drop them on the window or type a path in the toolbar. Text fields apply on Enter.");
    });
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn round_lengths_are_1_2_or_5_times_a_power_of_ten() {
        assert_eq!(round_length(7.3), 5.0);
        assert_eq!(round_length(19.0), 10.0);
        assert_eq!(round_length(0.25), 0.2);
        assert_eq!(round_length(1.0), 1.0);
        assert_eq!(round_length(0.0), 0.0);
    }

    #[test]
    fn world_per_point_of_a_perspective_camera() {
        // 90 degrees at distance 5: the view is 10 units high.
        let c = Camera::look_at(glam::Vec3::new(0.0, 0.0, 5.0), glam::Vec3::ZERO, glam::Vec3::Y, 90.0);
        assert!((world_per_point(&c, 500.0) - 10.0 / 500.0).abs() < 1e-5);
    }
}
