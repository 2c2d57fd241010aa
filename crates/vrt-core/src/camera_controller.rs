//! Orbit / pan / zoom camera control as pure math on a [`crate::Camera`] (no UI types): the
//! desktop viewer's mouse and the web page's mouse and touch gestures.
//!
//! * Orbit (left drag): rotates the eye about the target around the camera's up axis (yaw) and
//!   the camera's right axis (pitch), keeping the eye-target distance. Pitch stops short of the
//!   poles so the view direction never becomes parallel to `up`.
//! * Pan (right drag): moves eye and target together in the view plane, scaled so that the point
//!   under the cursor at the target depth follows the cursor.
//! * Zoom (wheel): multiplies the eye-target distance (moves the eye toward or away from the
//!   target), never closer than `min_distance`, so the eye never reaches or crosses the target.
//!   Orthographic cameras scale their view height instead.

use crate::{Camera, Projection};
use glam::{Quat, Vec3};

/// Radians of orbit per pixel of drag.
pub const ORBIT_RAD_PER_PIXEL: f32 = 0.01;
/// Zoom factor per unit of wheel delta (points): distance *= exp(-delta * ZOOM_RATE).
pub const ZOOM_RATE: f32 = 0.002;
/// Smallest angle (radians) kept between the view direction and the up axis.
const POLE_MARGIN: f32 = 0.02;

#[derive(Clone, Debug)]
pub struct CameraController {
    pub camera: Camera,
    /// The camera that `reset` returns to.
    pub home: Camera,
    /// The eye never gets closer to the target than this (world units).
    pub min_distance: f32,
    /// Largest eye-target distance (keeps the camera finite).
    pub max_distance: f32,
}

impl CameraController {
    pub fn new(camera: Camera) -> Self {
        let d = (camera.eye - camera.target).length();
        let mut c = Self { camera, home: camera, min_distance: 1e-4, max_distance: 1e7 };
        c.set_scale_from_distance(d);
        c
    }

    /// Sets the distance limits relative to a characteristic scene size.
    pub fn set_scale_from_distance(&mut self, size: f32) {
        let size = if size.is_finite() && size > 0.0 { size } else { 1.0 };
        self.min_distance = (size * 1e-3).max(1e-6);
        self.max_distance = (size * 1e4).max(self.min_distance * 10.0);
    }

    pub fn distance(&self) -> f32 {
        (self.camera.eye - self.camera.target).length()
    }

    fn up_axis(&self) -> Vec3 {
        self.camera.up.normalize_or(Vec3::Y)
    }

    /// Orbits by a drag of `(dx, dy)` pixels (x right, y down on screen).
    pub fn orbit(&mut self, dx: f32, dy: f32) {
        if !(dx.is_finite() && dy.is_finite()) {
            return;
        }
        let up = self.up_axis();
        let target = self.camera.target;
        let offset = self.camera.eye - target;
        let dist = offset.length();
        if dist <= 0.0 {
            return;
        }
        // Yaw: dragging right swings the camera to the left around the target, so the scene
        // appears to turn with the cursor.
        let yaw = Quat::from_axis_angle(up, -dx * ORBIT_RAD_PER_PIXEL);
        let mut off = yaw * offset;
        // Pitch: dragging down raises the camera (scene tilts toward the viewer).
        let cur = off.normalize().dot(up).clamp(-1.0, 1.0).acos(); // angle from up
        let want = (cur - dy * ORBIT_RAD_PER_PIXEL).clamp(POLE_MARGIN, std::f32::consts::PI - POLE_MARGIN);
        let pitch = want - cur;
        let right = (-off).normalize().cross(up);
        if right.length_squared() > 1e-12 && pitch != 0.0 {
            off = Quat::from_axis_angle(right.normalize(), pitch) * off;
        }
        // Restore the exact distance (rotations keep it up to rounding).
        off = off.normalize() * dist;
        self.camera.eye = target + off;
    }

    /// World units per screen pixel at the target's depth for a viewport `height_px` tall.
    pub fn world_per_pixel(&self, height_px: f32) -> f32 {
        let h = height_px.max(1.0);
        match self.camera.projection {
            Projection::Perspective { fov_y_deg } => 2.0 * self.distance() * (fov_y_deg.to_radians() * 0.5).tan() / h,
            Projection::Orthographic { height } => height / h,
        }
    }

    /// Pans by a drag of `(dx, dy)` pixels in a viewport `height_px` pixels tall: the scene follows
    /// the cursor. Eye and target move by the same vector, orthogonal to the view direction.
    pub fn pan(&mut self, dx: f32, dy: f32, height_px: f32) {
        if !(dx.is_finite() && dy.is_finite()) {
            return;
        }
        let f = self.camera.forward();
        let right = f.cross(self.up_axis()).normalize_or(Vec3::X);
        let up = right.cross(f);
        let s = self.world_per_pixel(height_px);
        let delta = (-right * dx + up * dy) * s;
        if delta.is_finite() {
            self.camera.eye += delta;
            self.camera.target += delta;
        }
    }

    /// Zooms by a wheel delta (positive = in). Multiplicative on the distance, clamped to
    /// `[min_distance, max_distance]`; the eye stays on its side of the target.
    pub fn zoom(&mut self, delta: f32) {
        if delta.is_nan() {
            return;
        }
        self.zoom_by((-delta * ZOOM_RATE).clamp(-60.0, 60.0).exp());
    }

    /// Zooms by `factor` of the distance (0.9: 10% closer; a pinch's ratio of finger spans),
    /// clamped as [`Self::zoom`]; an orthographic camera scales its view height. A factor that is
    /// not finite and positive is ignored.
    pub fn zoom_by(&mut self, factor: f32) {
        if !(factor.is_finite() && factor > 0.0) {
            return;
        }
        match &mut self.camera.projection {
            Projection::Orthographic { height } => {
                let h = (*height * factor).clamp(self.min_distance, self.max_distance);
                *height = h;
            }
            Projection::Perspective { .. } => {
                let offset = self.camera.eye - self.camera.target;
                let dist = offset.length();
                if dist <= 0.0 {
                    return;
                }
                // Never closer than min_distance (nor pushed away if already closer), never
                // farther than max_distance (nor pulled in if already farther).
                let d = (dist * factor).clamp(self.min_distance.min(dist), self.max_distance.max(dist));
                self.camera.eye = self.camera.target + offset / dist * d;
            }
        }
    }

    /// Returns to the home camera.
    pub fn reset(&mut self) {
        self.camera = self.home;
    }

    /// Frames world bounds `(lo, hi)` from the current view direction in a view of aspect
    /// `aspect` (width / height), in both the vertical and the horizontal field of view
    /// (`Camera::fit_bounds`, also used by `Scene::fit_camera`).
    pub fn fit(&mut self, bounds: Option<(Vec3, Vec3)>, aspect: f32) {
        let Some((lo, hi)) = bounds else { return };
        if !(lo.is_finite() && hi.is_finite()) {
            return;
        }
        self.camera.fit_bounds(lo, hi, aspect);
        self.set_scale_from_distance(((hi - lo).length() * 0.5).max(1e-6));
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn cam() -> CameraController {
        CameraController::new(Camera::look_at(Vec3::new(0.3, 0.8, 4.6), Vec3::new(-0.2, 0.0, 0.0), Vec3::Y, 40.0))
    }

    fn close(a: f32, b: f32, tol: f32) -> bool {
        (a - b).abs() <= tol * b.abs().max(1.0)
    }

    #[test]
    fn orbit_keeps_distance_to_target() {
        let mut c = cam();
        let d0 = c.distance();
        let t0 = c.camera.target;
        for (dx, dy) in [(10.0, 0.0), (0.0, 25.0), (-300.0, 170.0), (1000.0, -1000.0), (3.0, 4000.0), (0.5, -0.25)] {
            c.orbit(dx, dy);
            assert!(close(c.distance(), d0, 1e-5), "distance {} after orbit ({dx}, {dy}), was {d0}", c.distance());
            assert_eq!(c.camera.target, t0, "orbit moved the target");
            assert!(c.camera.validate().is_ok(), "camera invalid after orbit: {:?}", c.camera);
        }
        // A pure horizontal drag is a rotation about up: the height above the target is unchanged.
        let mut c = cam();
        let h0 = (c.camera.eye - c.camera.target).dot(Vec3::Y);
        c.orbit(123.0, 0.0);
        assert!(close((c.camera.eye - c.camera.target).dot(Vec3::Y), h0, 1e-5));
    }

    #[test]
    fn orbit_stops_before_the_poles() {
        let mut c = cam();
        for _ in 0..100 {
            c.orbit(0.0, 500.0);
            assert!(c.camera.validate().is_ok());
        }
        for _ in 0..100 {
            c.orbit(7.0, -500.0);
            assert!(c.camera.validate().is_ok());
        }
    }

    #[test]
    fn pan_moves_in_the_view_plane() {
        let mut c = cam();
        for (dx, dy) in [(10.0, 0.0), (0.0, -7.0), (55.0, 31.0), (-400.0, 900.0)] {
            let before = c.camera;
            let f = before.forward();
            c.pan(dx, dy, 240.0);
            let d_eye = c.camera.eye - before.eye;
            let d_target = c.camera.target - before.target;
            // Eye and target move together: the eye-target vector is unchanged.
            assert!(((c.camera.target - c.camera.eye) - (before.target - before.eye)).length() < 1e-4, "eye-target vector changed");
            assert!((d_eye - d_target).length() < 1e-5);
            // The displacement is orthogonal to the view direction and nonzero.
            assert!(d_eye.length() > 1e-4);
            assert!(d_eye.normalize().dot(f).abs() < 1e-4, "pan displacement {d_eye} not orthogonal to view {f}");
        }
    }

    #[test]
    fn pan_follows_the_cursor_at_target_depth() {
        // Dragging by the full viewport height moves the target by the visible height.
        let mut c = cam();
        let visible = 2.0 * c.distance() * (20.0f32).to_radians().tan();
        let t0 = c.camera.target;
        c.pan(0.0, 240.0, 240.0);
        assert!(close((c.camera.target - t0).length(), visible, 1e-4));
    }

    #[test]
    fn zoom_never_crosses_the_target() {
        for delta in [1e3, 1e6, 1e30, f32::MAX, f32::INFINITY] {
            let mut c = cam();
            let side = (c.camera.eye - c.camera.target).normalize();
            for _ in 0..10 {
                c.zoom(delta);
                let off = c.camera.eye - c.camera.target;
                assert!(off.length() >= c.min_distance * 0.999, "distance {} below minimum {}", off.length(), c.min_distance);
                assert!(off.normalize().dot(side) > 0.999, "eye crossed the target");
                assert!(c.camera.validate().is_ok());
            }
        }
        // Huge zoom-out stays finite.
        for delta in [-1e30, f32::NEG_INFINITY] {
            let mut c = cam();
            c.zoom(delta);
            assert!(c.camera.eye.is_finite());
            assert!(c.distance() <= c.max_distance * 1.001);
        }
        // NaN is ignored.
        let mut c = cam();
        let e = c.camera.eye;
        c.zoom(f32::NAN);
        assert_eq!(c.camera.eye, e);
    }

    #[test]
    fn zoom_is_multiplicative_toward_the_target() {
        let mut c = cam();
        let d0 = c.distance();
        let dir0 = c.camera.forward();
        c.zoom(100.0);
        let d1 = c.distance();
        assert!(d1 < d0);
        assert!(close(d1 / d0, (-100.0 * ZOOM_RATE).exp(), 1e-4));
        assert!(c.camera.forward().dot(dir0) > 0.9999);
        c.zoom(-100.0);
        assert!(close(c.distance(), d0, 1e-4));
        // A factor (the web page's wheel step and pinch): the distance times it; a factor that
        // is not finite and positive changes nothing.
        c.zoom_by(0.5);
        assert!(close(c.distance(), 0.5 * d0, 1e-4));
        for bad in [0.0, -2.0, f32::NAN, f32::INFINITY] {
            c.zoom_by(bad);
            assert!(close(c.distance(), 0.5 * d0, 1e-4), "zoom_by({bad}) moved the camera");
        }
    }

    #[test]
    fn reset_and_fit() {
        let mut c = cam();
        let home = c.camera;
        c.orbit(50.0, 20.0);
        c.pan(5.0, 5.0, 100.0);
        c.zoom(300.0);
        c.reset();
        assert_eq!(c.camera, home);
        c.fit(Some((Vec3::splat(-1.0), Vec3::splat(1.0))), 1.5);
        assert!(c.camera.target.length() < 1e-6);
        // Outside the cube, and no farther than the bounding-sphere fit would stand.
        let r = 3f32.sqrt();
        assert!(c.distance() > r && c.distance() <= r / (20.0f32).to_radians().sin() * 1.06, "distance {}", c.distance());
        assert!(c.camera.forward().dot(home.forward()) > 0.9999);
    }

    /// Pixel position of a world point in a `w x h` image (same ray basis as the renderer).
    fn project(cam: &Camera, p: Vec3, w: f32, h: f32) -> (f32, f32) {
        let b = cam.basis(w / h);
        let d = p - b.eye;
        let t = d.dot(b.w);
        assert!(t > 0.0, "point behind the camera");
        let (sx, sy) = if b.orthographic {
            (d.dot(b.u) / b.u.length_squared(), d.dot(b.v) / b.v.length_squared())
        } else {
            (d.dot(b.u) / (t * b.u.length_squared()), d.dot(b.v) / (t * b.v.length_squared()))
        };
        ((sx + 1.0) * 0.5 * w, (1.0 - sy) * 0.5 * h)
    }

    #[test]
    fn fit_frames_the_box_on_both_axes() {
        // An elongated box seen from several directions, in tall and wide views: every corner
        // projects inside the image on both axes, and the box is not tiny (it spans at least a
        // third of the limiting axis).
        let (lo, hi) = (Vec3::new(-3.0, -0.5, -1.0), Vec3::new(5.0, 1.5, 0.2));
        for (w, h) in [(400.0f32, 1000.0f32), (1000.0, 400.0), (375.0, 600.0), (600.0, 600.0)] {
            for (proj, eye) in [
                (Projection::Perspective { fov_y_deg: 40.0 }, Vec3::new(0.3, 0.8, 4.6)),
                (Projection::Perspective { fov_y_deg: 70.0 }, Vec3::new(-4.0, 1.0, 0.5)),
                (Projection::Orthographic { height: 3.0 }, Vec3::new(1.0, 5.0, 1.0)),
            ] {
                let mut c = CameraController::new(Camera { eye, target: Vec3::ZERO, up: Vec3::Y, projection: proj });
                c.fit(Some((lo, hi)), w / h);
                let (mut x0, mut y0, mut x1, mut y1) = (f32::MAX, f32::MAX, f32::MIN, f32::MIN);
                for i in 0..8 {
                    let p = Vec3::new(if i & 1 == 0 { lo.x } else { hi.x }, if i & 2 == 0 { lo.y } else { hi.y }, if i & 4 == 0 { lo.z } else { hi.z });
                    let (x, y) = project(&c.camera, p, w, h);
                    (x0, y0, x1, y1) = (x0.min(x), y0.min(y), x1.max(x), y1.max(y));
                }
                assert!(x0 >= 0.0 && x1 <= w && y0 >= 0.0 && y1 <= h, "{w}x{h} {proj:?}: box projects to x {x0:.1}..{x1:.1}, y {y0:.1}..{y1:.1}");
                let fill = ((x1 - x0) / w).max((y1 - y0) / h);
                assert!(fill > 0.33, "{w}x{h} {proj:?}: the box fills only {fill:.2} of the view");
            }
        }
    }
}
