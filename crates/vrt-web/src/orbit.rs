//! Orbit, pan and zoom of a [`Camera`] by pointer motion in pixels: the page's mouse and touch
//! gestures (one finger or the left button orbits, two fingers or the right button pans, the
//! wheel or a pinch zooms). Plain Rust, tested natively.

use glam::{Quat, Vec3};
use vrt_core::Camera;

/// Degrees of orbit per pixel of pointer motion.
pub const ORBIT_DEG_PER_PX: f32 = 0.4;

/// Turns the eye about the target: `dx` pixels about the camera's up axis, `dy` about its right
/// axis (the up vector turns along, so the view can go over the poles without flipping).
pub fn orbit(cam: &mut Camera, dx: f32, dy: f32) {
    let offset = cam.eye - cam.target;
    let f = -offset.normalize_or(Vec3::Z);
    let right = f.cross(cam.up).normalize_or(Vec3::X);
    let up = right.cross(f);
    let q = Quat::from_axis_angle(up, (-dx * ORBIT_DEG_PER_PX).to_radians()) * Quat::from_axis_angle(right, (-dy * ORBIT_DEG_PER_PX).to_radians());
    cam.eye = cam.target + q * offset;
    cam.up = (q * up).normalize_or(Vec3::Y);
}

/// Moves eye and target together so that the point under the pointer follows it: `dx, dy`
/// pixels of a view `height` pixels tall (at the target's depth).
pub fn pan(cam: &mut Camera, dx: f32, dy: f32, height: u32) {
    let offset = cam.eye - cam.target;
    let f = -offset.normalize_or(Vec3::Z);
    let right = f.cross(cam.up).normalize_or(Vec3::X);
    let up = right.cross(f);
    let view_h = match cam.projection {
        vrt_core::camera::Projection::Perspective { fov_y_deg } => 2.0 * offset.length() * (fov_y_deg.to_radians() * 0.5).tan(),
        vrt_core::camera::Projection::Orthographic { height } => height,
    };
    let per_px = view_h / height.max(1) as f32;
    let d = (-dx * right + dy * up) * per_px;
    cam.eye += d;
    cam.target += d;
}

/// Moves the eye towards the target by `factor` of the distance (0.9: 10% closer), never
/// onto it; an orthographic view scales its height instead.
pub fn zoom(cam: &mut Camera, factor: f32) {
    let factor = if factor.is_finite() { factor.clamp(0.05, 20.0) } else { 1.0 };
    match &mut cam.projection {
        vrt_core::camera::Projection::Orthographic { height } => *height *= factor,
        vrt_core::camera::Projection::Perspective { .. } => {
            let offset = cam.eye - cam.target;
            let len = (offset.length() * factor).max(1e-4);
            cam.eye = cam.target + offset.normalize_or(Vec3::Z) * len;
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn cam() -> Camera {
        Camera::look_at(Vec3::new(0.0, 0.0, 10.0), Vec3::ZERO, Vec3::Y, 40.0)
    }

    #[test]
    fn orbit_keeps_the_distance_and_turns_by_the_stated_angle() {
        let mut c = cam();
        orbit(&mut c, 90.0 / ORBIT_DEG_PER_PX, 0.0);
        assert!((c.eye.length() - 10.0).abs() < 1e-4);
        // 90 degrees about +Y, dragging right: the eye goes to -X (the scene turns right).
        assert!((c.eye - Vec3::new(-10.0, 0.0, 0.0)).length() < 1e-3, "{}", c.eye);
        let mut c = cam();
        orbit(&mut c, 0.0, 180.0 / ORBIT_DEG_PER_PX);
        assert!((c.eye - Vec3::new(0.0, 0.0, -10.0)).length() < 1e-3, "{}", c.eye);
        assert!(c.up.y < -0.99, "over the pole the up vector turns: {}", c.up);
    }

    #[test]
    fn pan_moves_the_target_by_the_view_height_per_pixel() {
        let mut c = cam();
        let h = 2.0 * 10.0 * 20f32.to_radians().tan();
        pan(&mut c, -100.0, 0.0, 100);
        assert!((c.target - Vec3::new(h, 0.0, 0.0)).length() < 1e-4, "{}", c.target);
        assert!((c.eye - c.target - Vec3::new(0.0, 0.0, 10.0)).length() < 1e-4);
    }

    #[test]
    fn zoom_scales_the_distance() {
        let mut c = cam();
        zoom(&mut c, 0.5);
        assert!((c.eye.z - 5.0).abs() < 1e-5);
        zoom(&mut c, f32::NAN);
        assert!((c.eye.z - 5.0).abs() < 1e-5);
    }
}
