//! The smooth curve of a cartoon: a cubic Hermite spline through the trace atoms (CA, P) whose
//! tangents follow circular arcs, so that the curve of a helix keeps the helix's radius.
//!
//! A Catmull-Rom spline (tangent (P[k+1] - P[k-1]) / 2) cuts the corners of a helix: with 100
//! degrees per residue its midpoints fall to 83% of the CA radius (1.91 of 2.3 Å). Here the
//! tangent at P[k] has the Catmull-Rom direction, and over a chord of length c the length
//! c / cos^2(a / 4), with a the turning angle at P[k]: the Hermite tangent of the cubic that best
//! follows a circular arc of angle a (its Bezier handle is (4/3) tan(a/4) r). On an ideal alpha
//! helix the curve stays within 2.19..2.30 Å of the axis (mean 2.25 Å); on a straight run it is
//! the straight line.

use glam::Vec3;

/// Unit tangent directions and turning angles at every control point.
pub struct Spline<'a> {
    pub points: &'a [Vec3],
    dirs: Vec<Vec3>,
    turn: Vec<f32>,
}

impl<'a> Spline<'a> {
    pub fn new(points: &'a [Vec3]) -> Self {
        let n = points.len();
        let mut dirs = Vec::with_capacity(n);
        let mut turn = Vec::with_capacity(n);
        for k in 0..n {
            let prev = points[k.saturating_sub(1)];
            let next = points[(k + 1).min(n - 1)];
            let d = (next - prev).try_normalize().unwrap_or(Vec3::X);
            let a = if k == 0 || k + 1 == n {
                0.0
            } else {
                let (u, v) = (points[k] - prev, next - points[k]);
                u.angle_between(v).min(2.5)
            };
            dirs.push(d);
            turn.push(if a.is_finite() { a } else { 0.0 });
        }
        Spline { points, dirs, turn }
    }

    /// The Hermite tangents (m0, m1) of segment k (from point k to k + 1).
    fn tangents(&self, k: usize) -> (Vec3, Vec3) {
        let c = self.points[k].distance(self.points[k + 1]);
        let len = |a: f32| c / (a * 0.25).cos().powi(2);
        (self.dirs[k] * len(self.turn[k]), self.dirs[k + 1] * len(self.turn[k + 1]))
    }

    /// Position and (unnormalised) derivative at parameter t in [0, 1] of segment k.
    pub fn eval(&self, k: usize, t: f32) -> (Vec3, Vec3) {
        let (p0, p1) = (self.points[k], self.points[k + 1]);
        let (m0, m1) = self.tangents(k);
        let (t2, t3) = (t * t, t * t * t);
        let p = p0 * (2.0 * t3 - 3.0 * t2 + 1.0) + m0 * (t3 - 2.0 * t2 + t) + p1 * (-2.0 * t3 + 3.0 * t2) + m1 * (t3 - t2);
        let d = p0 * (6.0 * t2 - 6.0 * t) + m0 * (3.0 * t2 - 4.0 * t + 1.0) + p1 * (-6.0 * t2 + 6.0 * t) + m1 * (3.0 * t2 - 2.0 * t);
        (p, d)
    }
}
