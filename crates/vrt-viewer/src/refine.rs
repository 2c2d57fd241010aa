//! The resolution ladder (issue 17): which resolution the next frame renders at.
//!
//! While the camera moves, frames render at the largest step of [`LADDER`] whose predicted time
//! fits [`MOVING_BUDGET_MS`] (at least the smallest). Once it rests, the picture climbs the
//! ladder to full resolution, one submitted frame per step: the next step is the largest one
//! predicted to fit [`REST_STEP_BUDGET_MS`], and when none fits, the full frame. So a fast GPU
//! goes straight to full resolution, a middling one (full frame 250 ms to 1 s) shows 1/2 first,
//! and a software rasteriser (full frame of seconds) goes from the moving 1/4 to the full frame,
//! as an intermediate 1/2 frame of half a second or more would only delay it. Any camera change
//! starts over from the moving step, so the steps not yet submitted are cancelled; a step that
//! is already on the GPU runs to its end (wgpu cannot cancel submitted work), on the renderer's
//! own device, where it does not hold up the window (`state::present`).
//!
//! Times are predicted from the last measured frame, full resolution or reduced, assuming a
//! frame's time scales with its pixel count (the scale squared).

/// Resolution steps relative to the full-resolution target.
pub const LADDER: [f32; 3] = [0.25, 0.5, 1.0];

/// While the camera moves, frames should take at most this long (ms).
pub const MOVING_BUDGET_MS: f64 = 50.0;
/// At rest, the next step is the largest one predicted to fit this (ms); when none does, the
/// full frame.
pub const REST_STEP_BUDGET_MS: f64 = 250.0;

/// The last measured frame times (submit to completion, ms).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Measured {
    pub full_ms: Option<f64>,
    /// The last reduced frame and its scale.
    pub reduced: Option<(f64, f32)>,
}

impl Measured {
    /// Predicted time of a frame at `scale` (ms), `None` before anything was measured. The full
    /// frame's own measurement is preferred (it includes the fixed cost per frame better).
    pub fn predict(&self, scale: f32) -> Option<f64> {
        let s = scale as f64;
        match (self.full_ms, self.reduced) {
            (Some(f), _) => Some(f * s * s),
            (None, Some((ms, at))) if at > 0.0 => Some(ms * (s / at as f64).powi(2)),
            _ => None,
        }
    }
}

/// The scale to render at while the camera moves.
pub fn moving_scale(m: &Measured) -> f32 {
    LADDER.iter().rev().copied().find(|&s| m.predict(s).is_some_and(|ms| ms <= MOVING_BUDGET_MS)).unwrap_or(LADDER[0])
}

/// The scale of the next frame at rest, given the largest scale already rendered for the
/// current camera (`None`: nothing yet); `None` when the full-resolution frame is done.
pub fn rest_scale(rendered: Option<f32>, m: &Measured) -> Option<f32> {
    let above: Vec<f32> = LADDER.iter().copied().filter(|&s| rendered.is_none_or(|r| s > r + 1e-3)).collect();
    above.first()?;
    // The largest step predicted to fit the budget, else (nothing fits, or nothing was measured
    // yet) the full frame: an intermediate step is only worth it when it comes quickly.
    Some(above.iter().rev().copied().find(|&s| m.predict(s).is_some_and(|ms| ms <= REST_STEP_BUDGET_MS)).unwrap_or(1.0))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn full(ms: f64) -> Measured {
        Measured { full_ms: Some(ms), reduced: None }
    }

    #[test]
    fn a_fast_gpu_renders_full_resolution_always() {
        let m = full(8.0);
        assert_eq!(moving_scale(&m), 1.0);
        assert_eq!(rest_scale(None, &m), Some(1.0));
        assert_eq!(rest_scale(Some(0.25), &m), Some(1.0), "skips 1/2");
        assert_eq!(rest_scale(Some(1.0), &m), None);
    }

    #[test]
    fn a_slow_gpu_goes_from_the_moving_step_to_the_full_frame() {
        // lavapipe-like: a full frame of 2 s, so 1/2 takes about 500 ms and 1/4 about 125 ms:
        // no intermediate step fits 250 ms.
        let m = full(2000.0);
        assert_eq!(moving_scale(&m), 0.25);
        let mut shown = Some(moving_scale(&m));
        let mut steps = Vec::new();
        while let Some(s) = rest_scale(shown, &m) {
            steps.push(s);
            shown = Some(s);
            assert!(steps.len() < 5, "the ladder does not end: {steps:?}");
        }
        assert_eq!(steps, vec![1.0]);
    }

    #[test]
    fn a_medium_gpu_skips_steps_that_fit_the_budget() {
        // Full 600 ms: 1/2 (150 ms) fits the rest budget, so it shows 1/2, then the full frame;
        // moving it renders 1/4 (37.5 ms fits 50 ms).
        let m = full(600.0);
        assert_eq!(moving_scale(&m), 0.25);
        assert_eq!(rest_scale(None, &m), Some(0.5));
        assert_eq!(rest_scale(Some(0.25), &m), Some(0.5));
        assert_eq!(rest_scale(Some(0.5), &m), Some(1.0));
        // Full 180 ms fits the rest budget: straight to full resolution.
        assert_eq!(rest_scale(Some(0.25), &full(180.0)), Some(1.0));
        // 1/2 fits the moving budget at a full frame of 200 ms.
        assert_eq!(moving_scale(&full(200.0)), 0.5);
    }

    #[test]
    fn predictions_come_from_the_last_reduced_frame_before_a_full_one() {
        let m = Measured { full_ms: None, reduced: Some((30.0, 0.25)) };
        assert_eq!(m.predict(0.5), Some(120.0));
        assert_eq!(m.predict(1.0), Some(480.0));
        assert_eq!(moving_scale(&m), 0.25);
        assert_eq!(rest_scale(Some(0.25), &m), Some(0.5));
        // Nothing measured: the smallest step while moving, the full frame at rest.
        let none = Measured::default();
        assert_eq!(moving_scale(&none), 0.25);
        assert_eq!(rest_scale(None, &none), Some(1.0));
    }
}
