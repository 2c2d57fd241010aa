//! 1D transfer functions: control points over a value domain, sampled to an RGBA lookup table.
//!
//! Colours are straight (not premultiplied) RGB. Alpha is the opacity accumulated over one
//! *reference length*, which is one voxel (the volume's smallest voxel spacing); the marcher
//! corrects it for its actual step `dt` as `1 - (1 - alpha)^(dt / ref)`, so the picture does not
//! depend on the step size. Equivalently the extinction is `sigma = -ln(1 - alpha) / ref`.
//!
//! A point may also give the path tracer's single-scattering albedo (`albedo`, in [0, 1]). Where
//! any point of a function gives one, the albedo is piecewise linear between the points like the
//! colour, a point without one taking the volume's own albedo (or the frame's default) there:
//! see [`TransferFunction::albedo_mix`]. Where no point gives one, the volume's albedo holds over
//! the whole range. The direct integrator ignores it.

use serde::{Deserialize, Serialize};

/// One control point: a value in data units, its colour and opacity, and optionally the path
/// tracer's single-scattering albedo there.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct ControlPoint {
    pub value: f32,
    pub rgba: [f32; 4],
    /// Single-scattering albedo in [0, 1] at this value (path tracer); `None`: the volume's
    /// (or the frame's default) albedo here.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub albedo: Option<f32>,
}

impl ControlPoint {
    /// A point with no albedo of its own.
    pub const fn new(value: f32, rgba: [f32; 4]) -> Self {
        Self { value, rgba, albedo: None }
    }
}

/// A piecewise-linear transfer function.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct TransferFunction {
    /// Control points, sorted by value. Values outside the first and last point clamp.
    pub points: Vec<ControlPoint>,
    /// Multiplies every alpha (before the step correction). 1 = as given.
    #[serde(default = "one")]
    pub opacity_scale: f32,
}

fn one() -> f32 {
    1.0
}

/// Named presets.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Preset {
    /// Black transparent to white opaque over [min, max].
    Grey,
    /// Cryo-EM density: transparent below mean + k*rms, rising to opaque gold above.
    Density,
    /// Red (negative) - white (0) - blue (positive), symmetric about 0, transparent near 0.
    Diverging,
}

impl TransferFunction {
    pub fn new(mut points: Vec<ControlPoint>) -> Self {
        points.sort_by(|a, b| a.value.total_cmp(&b.value));
        Self { points, opacity_scale: 1.0 }
    }

    /// A constant colour and opacity over the domain `[lo, hi]`.
    pub fn constant(lo: f32, hi: f32, rgba: [f32; 4]) -> Self {
        Self::new(vec![ControlPoint::new(lo, rgba), ControlPoint::new(hi, rgba)])
    }

    /// Grey ramp over `[lo, hi]`: transparent black to white with the given peak opacity.
    pub fn grey(lo: f32, hi: f32, max_alpha: f32) -> Self {
        Self::new(vec![ControlPoint::new(lo, [0.0, 0.0, 0.0, 0.0]), ControlPoint::new(hi, [1.0, 1.0, 1.0, max_alpha])])
    }

    /// Density preset for cryo-EM maps: zero below `mean + k*rms`, ramping to a warm opaque
    /// colour by `mean + (k + 3)*rms` and held up to `max`.
    pub fn density(mean: f32, rms: f32, k: f32, max: f32) -> Self {
        let rms = if rms > 0.0 { rms } else { 1.0 };
        let t0 = mean + k * rms;
        let t1 = mean + (k + 1.5) * rms;
        let t2 = (mean + (k + 3.0) * rms).max(t1 + 1e-6);
        let hi = max.max(t2 + 1e-6);
        Self::new(vec![
            ControlPoint::new(t0.min(t1 - 1e-6), [0.9, 0.6, 0.3, 0.0]),
            ControlPoint::new(t1, [0.95, 0.75, 0.4, 0.3]),
            ControlPoint::new(t2, [1.0, 0.9, 0.7, 0.8]),
            ControlPoint::new(hi, [1.0, 0.95, 0.85, 0.9]),
        ])
    }

    /// Diverging red-white-blue preset symmetric about 0 over `[-a, a]`.
    pub fn diverging(a: f32) -> Self {
        let a = if a > 0.0 { a } else { 1.0 };
        Self::new(vec![
            ControlPoint::new(-a, [0.8, 0.05, 0.05, 0.8]),
            ControlPoint::new(-0.2 * a, [1.0, 0.6, 0.6, 0.05]),
            ControlPoint::new(0.0, [1.0, 1.0, 1.0, 0.0]),
            ControlPoint::new(0.2 * a, [0.6, 0.6, 1.0, 0.05]),
            ControlPoint::new(a, [0.05, 0.1, 0.8, 0.8]),
        ])
    }

    /// A preset keyed to a volume's statistics.
    pub fn preset(p: Preset, stats: &crate::VolumeStats) -> Self {
        match p {
            Preset::Grey => Self::grey(stats.min, stats.max.max(stats.min + 1e-6), 0.5),
            // 2 sigma above the mean: the usual first contour of a cryo-EM map.
            Preset::Density => Self::density(stats.mean as f32, stats.std.max(1e-12) as f32, 2.0, stats.max),
            Preset::Diverging => Self::diverging(stats.min.abs().max(stats.max.abs())),
        }
    }

    /// Value domain `[lo, hi]` covered by the control points (never empty).
    pub fn domain(&self) -> (f32, f32) {
        match (self.points.first(), self.points.last()) {
            (Some(a), Some(b)) if b.value > a.value => (a.value, b.value),
            (Some(a), _) => (a.value, a.value + 1.0),
            _ => (0.0, 1.0),
        }
    }

    /// Evaluates at a value (piecewise linear, clamped), alpha scaled by `opacity_scale`.
    pub fn eval(&self, v: f32) -> [f32; 4] {
        let mut c = self.interpolate(v, [0.0; 4], |p| p.rgba);
        c[3] = (c[3] * self.opacity_scale).clamp(0.0, 1.0);
        c
    }

    /// `at(point)` interpolated piecewise linearly between the points at value `v`, clamped to
    /// the first and last point (`empty` without points): colour, and the albedo mix.
    fn interpolate<const N: usize>(&self, v: f32, empty: [f32; N], at: impl Fn(&ControlPoint) -> [f32; N]) -> [f32; N] {
        let p = &self.points;
        match p.len() {
            0 => empty,
            _ if v <= p[0].value => at(&p[0]),
            _ if v >= p[p.len() - 1].value => at(&p[p.len() - 1]),
            _ => {
                let i = p.partition_point(|q| q.value <= v).max(1);
                let (a, b) = (&p[i - 1], &p[i]);
                let t = if b.value > a.value { (v - a.value) / (b.value - a.value) } else { 0.0 };
                let (ca, cb) = (at(a), at(b));
                std::array::from_fn(|k| ca[k] + (cb[k] - ca[k]) * t)
            }
        }
    }

    /// `f` at `n` values uniformly over the domain (`n` at least 2): entry `i` at
    /// `lo + (hi - lo) * i / (n - 1)`.
    fn sample<T>(&self, n: usize, f: impl Fn(f32) -> T) -> Vec<T> {
        let n = n.max(2);
        let (lo, hi) = self.domain();
        (0..n).map(|i| f(lo + (hi - lo) * i as f32 / (n - 1) as f32)).collect()
    }

    /// Samples `n` entries uniformly over the domain: entry `i` is the value at
    /// `lo + (hi - lo) * i / (n - 1)`, so a linearly filtered texture read at
    /// `(0.5 + t * (n - 1)) / n` reproduces the function at normalised value `t`.
    pub fn lut(&self, n: usize) -> Vec<[f32; 4]> {
        self.sample(n, |v| self.eval(v))
    }

    /// Whether any point gives an albedo (then the path tracer reads [`Self::albedo_lut`]).
    pub fn has_albedo(&self) -> bool {
        self.points.iter().any(|p| p.albedo.is_some())
    }

    /// The albedo at a value as `(own, default weight)`: the albedo is `own + weight * d`, with
    /// `d` the volume's (or the frame's default) albedo. Each point contributes `(albedo, 0)`
    /// when it gives one and `(0, 1)` when not, interpolated piecewise linearly (clamped) as
    /// [`Self::eval`] interpolates colour, so between a point of albedo 0.2 and one without, half
    /// way, the albedo is 0.1 + 0.5 d. With no albedo anywhere it is `(0, 1)`: `d` everywhere.
    pub fn albedo_mix(&self, v: f32) -> [f32; 2] {
        self.interpolate(v, [0.0, 1.0], |p| p.albedo.map_or([0.0, 1.0], |a| [a, 0.0]))
    }

    /// The albedo at `v` where the volume's (or the frame's default) albedo is `default`.
    pub fn albedo_at(&self, v: f32, default: f32) -> f32 {
        let [own, w] = self.albedo_mix(v);
        own + w * default
    }

    /// [`Self::albedo_mix`] at the values of [`Self::lut`]'s `n` entries, `None` when no point
    /// gives an albedo.
    pub fn albedo_lut(&self, n: usize) -> Option<Vec<[f32; 2]>> {
        if !self.has_albedo() {
            return None;
        }
        Some(self.sample(n, |v| self.albedo_mix(v)))
    }

    /// Checks that the function is usable: finite values, alpha in [0, 1], albedo (where given)
    /// in [0, 1].
    pub fn validate(&self) -> Result<(), TransferError> {
        if self.points.is_empty() {
            return Err(TransferError::NoPoints);
        }
        check_albedo(&self.points)?;
        for p in &self.points {
            if !p.value.is_finite() || p.rgba.iter().any(|c| !c.is_finite()) {
                return Err(TransferError::NotFinite(*p));
            }
            if !(0.0..=1.0).contains(&p.rgba[3]) {
                return Err(TransferError::Alpha(p.rgba[3]));
            }
        }
        if !(self.opacity_scale.is_finite() && self.opacity_scale >= 0.0) {
            return Err(TransferError::OpacityScale(self.opacity_scale));
        }
        Ok(())
    }
}

/// Each point's albedo, where given, is in [0, 1] (NaN is not); the error names the point's
/// index in `points` (scene files check their points in the file's order, before sorting).
pub fn check_albedo(points: &[ControlPoint]) -> Result<(), TransferError> {
    for (index, p) in points.iter().enumerate() {
        if let Some(albedo) = p.albedo {
            if !(0.0..=1.0).contains(&albedo) {
                return Err(TransferError::Albedo { index, albedo });
            }
        }
    }
    Ok(())
}

/// What [`TransferFunction::validate`] found wrong.
#[derive(Clone, Copy, Debug, PartialEq, thiserror::Error)]
pub enum TransferError {
    #[error("transfer function has no control points")]
    NoPoints,
    #[error("transfer function control point {0:?} is not finite")]
    NotFinite(ControlPoint),
    #[error("transfer function alpha {0} outside [0, 1]")]
    Alpha(f32),
    #[error("opacity scale {0} must be finite and >= 0")]
    OpacityScale(f32),
    #[error("transfer function point {index}: albedo = {albedo}: the single-scattering albedo must be in [0, 1]")]
    Albedo { index: usize, albedo: f32 },
}
