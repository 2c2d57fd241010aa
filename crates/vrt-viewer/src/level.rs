//! The one-slider threshold of a volume (ChimeraX's and VMD's map level, a CT viewer's window):
//! read from and written to the transfer function's control points, so that it always agrees
//! with what the point editor shows.
//!
//! * The **level** is the value where the opacity starts to rise: the last fully transparent
//!   point before the first point with opacity, or the first point when that one is already
//!   opaque. Moving the level shifts every point by the same amount (the shape is kept).
//! * The **width** runs from the level to the first point that reaches the function's largest
//!   opacity. Changing it stretches the points above the level about the level.
//! * In **sigma**, a level is `(level - mean) / std` of the volume's values.
//! * **CT windows** (level/width in Hounsfield units, the centre and width radiologists use) are
//!   offered for data that look like Hounsfield units.
//! * A volume that shows **isosurfaces** is thresholded by its first isosurface instead: the
//!   level is that surface's level (ChimeraX's map level), there is no width, and the transfer
//!   function is left alone ([`volume_level`], [`set_volume_level`]).

use vrt_core::{TransferFunction, VolumeInstance, VolumeStats};

/// Opacities at or below this count as transparent.
const CLEAR: f32 = 1e-6;

/// Whether the function is transparent at its lowest value, so that a level means "visible
/// above this". A function opaque at its bottom (the diverging preset) would, once shifted up,
/// fill everything below its first point with that opacity.
pub fn starts_transparent(tf: &TransferFunction) -> bool {
    tf.points.first().is_some_and(|p| p.rgba[3] <= CLEAR)
}

/// Makes `tf` usable by the level control: a function opaque at its lowest value is replaced by
/// the density preset (transparent below its level). Returns true when it was replaced.
pub fn make_thresholdable(tf: &mut TransferFunction, stats: &VolumeStats) -> bool {
    if starts_transparent(tf) {
        return false;
    }
    *tf = TransferFunction::preset(vrt_core::Preset::Density, stats);
    true
}

/// The value where the opacity starts to rise (see the module notes).
pub fn level(tf: &TransferFunction) -> f32 {
    match tf.points.iter().position(|p| p.rgba[3] > CLEAR) {
        Some(0) => tf.points[0].value,
        Some(i) => tf.points[i - 1].value,
        None => tf.domain().0,
    }
}

/// From the level to the first point of the largest opacity (at least a tiny positive width).
pub fn width(tf: &TransferFunction) -> f32 {
    let l = level(tf);
    let max = tf.points.iter().map(|p| p.rgba[3]).fold(0.0, f32::max);
    let w = tf.points.iter().filter(|p| p.value > l).find(|p| p.rgba[3] >= max - 1e-6).map(|p| p.value - l).unwrap_or(0.0);
    if w > 0.0 {
        w
    } else {
        (tf.domain().1 - l).max(1e-6)
    }
}

/// Moves the whole function so that its level becomes `new`.
pub fn set_level(tf: &mut TransferFunction, new: f32) -> bool {
    let d = new - level(tf);
    if !d.is_finite() || d == 0.0 {
        return false;
    }
    for p in &mut tf.points {
        p.value += d;
    }
    true
}

/// Stretches the points above the level so that the width becomes `new` (> 0).
pub fn set_width(tf: &mut TransferFunction, new: f32) -> bool {
    let (l, w) = (level(tf), width(tf));
    if !(new.is_finite() && new > 0.0 && w > 0.0) || (new - w).abs() <= 1e-9 * w.abs().max(1e-30) {
        return false;
    }
    let k = new / w;
    for p in &mut tf.points {
        if p.value > l {
            p.value = l + (p.value - l) * k;
        }
    }
    true
}

/// What the level control of a volume instance moves.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum LevelTarget {
    /// The level of the first isosurface (the instance shows isosurfaces).
    Isosurface,
    /// The whole transfer function (DVR only).
    Transfer,
}

pub fn level_target(vi: &VolumeInstance) -> LevelTarget {
    if vi.display.isosurfaces.is_empty() {
        LevelTarget::Transfer
    } else {
        LevelTarget::Isosurface
    }
}

/// The instance's level: its first isosurface's, else its transfer function's.
pub fn volume_level(vi: &VolumeInstance) -> f32 {
    match vi.display.isosurfaces.first() {
        Some(s) => s.level,
        None => level(&vi.transfer),
    }
}

/// Sets the instance's level (data units): the first isosurface's level when it shows
/// isosurfaces (the transfer function stays as it is), else moves the whole transfer function
/// (replacing one opaque at its bottom first, see [`make_thresholdable`]). Returns true on change.
pub fn set_volume_level(vi: &mut VolumeInstance, stats: &VolumeStats, new: f32) -> bool {
    if !new.is_finite() {
        return false;
    }
    match vi.display.isosurfaces.first_mut() {
        Some(s) if s.level == new => false,
        Some(s) => {
            s.level = new;
            true
        }
        None => {
            let replaced = make_thresholdable(&mut vi.transfer, stats);
            set_level(&mut vi.transfer, new) || replaced
        }
    }
}

/// Standard deviation used for sigma units (never zero).
fn sigma(stats: &VolumeStats) -> f32 {
    let s = stats.std as f32;
    if s.is_finite() && s > 0.0 {
        s
    } else {
        1.0
    }
}

pub fn to_sigma(value: f32, stats: &VolumeStats) -> f32 {
    (value - stats.mean as f32) / sigma(stats)
}

pub fn from_sigma(k: f32, stats: &VolumeStats) -> f32 {
    stats.mean as f32 + k * sigma(stats)
}

/// Do the values look like CT Hounsfield units (air near -1000, bone up to a few thousand)?
pub fn looks_like_hounsfield(stats: &VolumeStats) -> bool {
    (-3100.0..=-900.0).contains(&stats.min) && (200.0..=40_000.0).contains(&stats.max)
}

/// A CT window: its centre and width in Hounsfield units.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct CtWindow {
    pub name: &'static str,
    pub centre: f32,
    pub width: f32,
}

/// The usual windows (centre / width, HU).
pub const CT_WINDOWS: [CtWindow; 4] = [
    CtWindow { name: "Lung", centre: -600.0, width: 1500.0 },
    CtWindow { name: "Soft tissue", centre: 40.0, width: 400.0 },
    CtWindow { name: "Bone", centre: 400.0, width: 1800.0 },
    CtWindow { name: "Brain", centre: 40.0, width: 80.0 },
];

impl CtWindow {
    /// A grey ramp over the window, transparent black at its bottom to white at its top; every
    /// parameter (opacity scale included) is reset.
    pub fn transfer(&self) -> TransferFunction {
        TransferFunction::grey(self.centre - 0.5 * self.width, self.centre + 0.5 * self.width, 0.5)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use vrt_core::{ControlPoint, Preset};

    fn stats() -> VolumeStats {
        VolumeStats { min: -0.05, max: 0.2, mean: 0.01, rms: 0.02, std: 0.0165, nan_count: 0, inf_count: 0 }
    }

    #[test]
    fn level_and_width_of_the_density_preset() {
        let s = stats();
        let tf = TransferFunction::preset(Preset::Density, &s);
        // The preset starts at mean + 2 sigma and reaches its largest opacity at the data maximum.
        assert!((to_sigma(level(&tf), &s) - 2.0).abs() < 1e-3, "level {} sigma", to_sigma(level(&tf), &s));
        assert!((level(&tf) + width(&tf) - s.max).abs() < 1e-5);
    }

    #[test]
    fn moving_the_level_shifts_every_point() {
        let s = stats();
        let mut tf = TransferFunction::preset(Preset::Density, &s);
        let before = tf.clone();
        let w = width(&tf);
        assert!(set_level(&mut tf, from_sigma(3.0, &s)));
        assert!((to_sigma(level(&tf), &s) - 3.0).abs() < 1e-4);
        assert!((width(&tf) - w).abs() < 1e-5 * w.max(1.0), "the width changed");
        let d = tf.points[0].value - before.points[0].value;
        assert!((d - s.std as f32).abs() < 1e-5, "shift {d}");
        for (a, b) in tf.points.iter().zip(&before.points) {
            assert!((a.value - b.value - d).abs() < 1e-5);
            assert_eq!(a.rgba, b.rgba);
        }
        // Below the new level nothing is visible.
        assert_eq!(tf.eval(from_sigma(2.9, &s))[3], 0.0);
        assert!(tf.eval(from_sigma(4.0, &s))[3] > 0.0);
    }

    #[test]
    fn an_opaque_bottom_is_replaced_before_thresholding() {
        let s = stats();
        let mut tf = TransferFunction::preset(Preset::Diverging, &s);
        assert!(!starts_transparent(&tf));
        assert!(make_thresholdable(&mut tf, &s));
        assert!(starts_transparent(&tf));
        assert!(!make_thresholdable(&mut tf, &s));
        set_level(&mut tf, from_sigma(3.0, &s));
        assert_eq!(tf.eval(s.min)[3], 0.0, "below the level everything is transparent");
    }

    #[test]
    fn width_stretches_above_the_level_only() {
        let mut tf = TransferFunction::new(vec![
            ControlPoint { value: -1.0, rgba: [0.0; 4], albedo: None },
            ControlPoint { value: 0.0, rgba: [0.0; 4], albedo: None },
            ControlPoint { value: 1.0, rgba: [1.0, 1.0, 1.0, 0.4], albedo: None },
            ControlPoint { value: 2.0, rgba: [1.0, 1.0, 1.0, 0.8], albedo: None },
        ]);
        assert_eq!(level(&tf), 0.0);
        assert_eq!(width(&tf), 2.0);
        assert!(set_width(&mut tf, 4.0));
        let v: Vec<f32> = tf.points.iter().map(|p| p.value).collect();
        assert_eq!(v, vec![-1.0, 0.0, 2.0, 4.0]);
        assert!(!set_width(&mut tf, -1.0));
        assert!(!set_width(&mut tf, f32::NAN));
    }

    fn instance(display: vrt_core::VolumeDisplay) -> VolumeInstance {
        VolumeInstance { volume: 0, transform: glam::Mat4::IDENTITY, transfer: TransferFunction::preset(Preset::Density, &stats()), visible: true, display }
    }

    #[test]
    fn the_level_of_an_isosurface_volume_is_its_first_surface() {
        let s = stats();
        let mut vi = instance(vrt_core::VolumeDisplay::isosurfaces(&[0.05, 0.1]));
        let tf = vi.transfer.clone();
        assert_eq!(level_target(&vi), LevelTarget::Isosurface);
        assert_eq!(volume_level(&vi), 0.05);
        assert!(set_volume_level(&mut vi, &s, from_sigma(3.0, &s)));
        assert!((to_sigma(vi.display.isosurfaces[0].level, &s) - 3.0).abs() < 1e-4);
        assert_eq!(vi.display.isosurfaces[1].level, 0.1, "only the first surface follows the slider");
        assert_eq!(vi.transfer, tf, "the transfer function is left alone");
        let same = vi.display.isosurfaces[0].level;
        assert!(!set_volume_level(&mut vi, &s, same), "no change, no re-upload");
        assert!(!set_volume_level(&mut vi, &s, f32::NAN));
    }

    #[test]
    fn the_level_of_a_dvr_volume_moves_its_transfer_function() {
        let s = stats();
        let mut vi = instance(vrt_core::VolumeDisplay::default());
        assert_eq!(level_target(&vi), LevelTarget::Transfer);
        assert!(set_volume_level(&mut vi, &s, from_sigma(3.0, &s)));
        assert!((to_sigma(volume_level(&vi), &s) - 3.0).abs() < 1e-4);
        assert!(vi.display.isosurfaces.is_empty());
    }

    #[test]
    fn hounsfield_detection_and_windows() {
        let ct = VolumeStats { min: -1024.0, max: 3071.0, mean: -500.0, rms: 700.0, std: 600.0, nan_count: 0, inf_count: 0 };
        assert!(looks_like_hounsfield(&ct));
        assert!(!looks_like_hounsfield(&stats()));
        let mri = VolumeStats { min: 0.0, max: 3057.0, mean: 300.0, rms: 400.0, std: 300.0, nan_count: 0, inf_count: 0 };
        assert!(!looks_like_hounsfield(&mri));
        for w in CT_WINDOWS {
            let tf = w.transfer();
            assert_eq!(tf.opacity_scale, 1.0);
            assert!((level(&tf) - (w.centre - 0.5 * w.width)).abs() < 1e-3);
            assert!((width(&tf) - w.width).abs() < 1e-3);
        }
    }
}
