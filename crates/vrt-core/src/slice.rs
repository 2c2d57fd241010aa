//! 2D slices of a volume sampled on the CPU (issue 29): axial, coronal and sagittal planes along
//! the grid, thick slabs (the maximum or mean over N neighbouring slices), and the slice's
//! pixels through a transfer function's colours or a grey window (level / width).
//!
//! Orientation: for medical data (a NRRD whose `space` is LPS, RAS or LAS), the plane's screen
//! axes come from the file's space directions: axial shows the patient's left on the right and
//! anterior up, coronal left on the right and superior up, sagittal posterior on the right and
//! superior up (the radiological layout 3D Slicer uses); each screen axis is the grid axis most
//! aligned with that anatomical direction, flipped where the grid runs the other way. For any
//! other volume the planes are the grid's own: axial is the x-y plane (x right, y up), coronal
//! x-z (z up), sagittal y-z (z up).

use glam::Vec3;

use crate::{TransferFunction, Volume, VolumeFileFormat};

/// Which plane.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum View {
    Axial,
    Coronal,
    Sagittal,
}

impl View {
    pub const ALL: [View; 3] = [View::Axial, View::Coronal, View::Sagittal];
    pub fn name(self) -> &'static str {
        match self {
            View::Axial => "axial",
            View::Coronal => "coronal",
            View::Sagittal => "sagittal",
        }
    }
}

/// How the slices of a thick slab combine.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum SlabMode {
    Max,
    Mean,
}

/// What to extract: the plane, its index along the plane's normal grid axis, and the slab's
/// thickness in slices (1 = a single slice; the slab is centred on `index`, clipped to the grid).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SliceSpec {
    pub view: View,
    pub index: u32,
    pub thickness: u32,
    pub mode: SlabMode,
}

/// A grid axis and whether it runs along (+1) or against (-1) a screen direction.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct AxisDir {
    pub axis: usize,
    pub flip: bool,
}

/// How a view lies in the grid: the normal axis, the screen's right and up directions, and the
/// anatomical labels of the left, right, top and bottom edges (empty for non-medical data).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Frame {
    pub normal: usize,
    pub right: AxisDir,
    pub up: AxisDir,
    pub labels: [&'static str; 4],
}

/// A medical coordinate space (the NRRD `space` field).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Space {
    Lps,
    Ras,
    Las,
}

impl Space {
    /// The space named in a NRRD volume's format string, if any.
    pub fn of(v: &Volume) -> Option<Space> {
        if v.file_format != VolumeFileFormat::Nrrd {
            return None;
        }
        let f = v.format.to_ascii_lowercase();
        let s = f.split(", space ").nth(1)?.split(',').next()?.trim().to_string();
        match s.as_str() {
            "left-posterior-superior" | "lps" => Some(Space::Lps),
            "right-anterior-superior" | "ras" => Some(Space::Ras),
            "left-anterior-superior" | "las" => Some(Space::Las),
            _ => None,
        }
    }

    /// World directions of the patient's left, anterior and superior.
    fn left_anterior_superior(self) -> [Vec3; 3] {
        match self {
            Space::Lps => [Vec3::X, -Vec3::Y, Vec3::Z],
            Space::Ras => [-Vec3::X, Vec3::Y, Vec3::Z],
            Space::Las => [Vec3::X, Vec3::Y, Vec3::Z],
        }
    }
}

/// The grid axis most aligned with world direction `d` (among `allowed`), and its sense.
fn best_axis(v: &Volume, d: Vec3, allowed: &[usize]) -> AxisDir {
    let cols = [v.axes.x_axis, v.axes.y_axis, v.axes.z_axis];
    let &axis = allowed.iter().max_by(|&&a, &&b| cols[a].normalize_or_zero().dot(d).abs().total_cmp(&cols[b].normalize_or_zero().dot(d).abs())).expect("axes");
    AxisDir { axis, flip: cols[axis].dot(d) < 0.0 }
}

/// Where `view` lies in the grid of `v`.
pub fn frame(v: &Volume, view: View) -> Frame {
    let Some(space) = Space::of(v) else {
        let (normal, right, up) = match view {
            View::Axial => (2, 0, 1),
            View::Coronal => (1, 0, 2),
            View::Sagittal => (0, 1, 2),
        };
        let d = |axis| AxisDir { axis, flip: false };
        return Frame { normal, right: d(right), up: d(up), labels: [""; 4] };
    };
    let [left, anterior, superior] = space.left_anterior_superior();
    let (normal_dir, right, up, labels) = match view {
        View::Axial => (superior, left, anterior, ["R", "L", "A", "P"]),
        View::Coronal => (anterior, left, superior, ["R", "L", "S", "I"]),
        View::Sagittal => (left, -anterior, superior, ["A", "P", "S", "I"]),
    };
    let n = best_axis(v, normal_dir, &[0, 1, 2]).axis;
    let rest: Vec<usize> = (0..3).filter(|&a| a != n).collect();
    let r = best_axis(v, right, &rest);
    let u = best_axis(v, up, &[rest[0] + rest[1] - r.axis]);
    Frame { normal: n, right: r, up: u, labels }
}

/// A slice's values, row 0 at the top of the screen.
#[derive(Clone, Debug, PartialEq)]
pub struct Slice {
    pub width: u32,
    pub height: u32,
    pub values: Vec<f32>,
    pub frame: Frame,
    /// World size of one pixel along the screen's right and up (for the display's aspect).
    pub pixel_size: [f32; 2],
    /// The slices the slab covered along the normal axis (end exclusive).
    pub slices: std::ops::Range<u32>,
}

/// Why a slice cannot be taken.
#[derive(Debug, thiserror::Error, PartialEq)]
pub enum SliceError {
    #[error("{view} slice {index} is outside the volume ({count} slices along that axis)")]
    OutOfRange { view: &'static str, index: u32, count: u32 },
    #[error("a slab must be at least 1 slice thick")]
    ZeroThickness,
    #[error("the volume has no voxels")]
    Empty,
}

/// Number of slices along `view`'s normal.
pub fn slice_count(v: &Volume, view: View) -> u32 {
    v.dims[frame(v, view).normal]
}

/// Samples the slice (or slab) `spec` of `v`.
pub fn extract(v: &Volume, spec: &SliceSpec) -> Result<Slice, SliceError> {
    if v.data.is_empty() {
        return Err(SliceError::Empty);
    }
    if spec.thickness == 0 {
        return Err(SliceError::ZeroThickness);
    }
    let f = frame(v, spec.view);
    let count = v.dims[f.normal];
    if spec.index >= count {
        return Err(SliceError::OutOfRange { view: spec.view.name(), index: spec.index, count });
    }
    let half = (spec.thickness - 1) / 2;
    let lo = spec.index.saturating_sub(half);
    let hi = (lo + spec.thickness).min(count);
    let (w, h) = (v.dims[f.right.axis], v.dims[f.up.axis]);
    let mut values = Vec::with_capacity((w * h) as usize);
    for row in 0..h {
        // Row 0 is the top: the far end of the up axis (or its start when the grid runs down).
        let gu = if f.up.flip { row } else { h - 1 - row };
        for col in 0..w {
            let gr = if f.right.flip { w - 1 - col } else { col };
            let mut ijk = [0u32; 3];
            ijk[f.right.axis] = gr;
            ijk[f.up.axis] = gu;
            let (mut max, mut sum) = (f32::NEG_INFINITY, 0f64);
            for s in lo..hi {
                ijk[f.normal] = s;
                let x = v.value(ijk[0], ijk[1], ijk[2]);
                max = max.max(x);
                sum += x as f64;
            }
            values.push(match spec.mode {
                SlabMode::Max => max,
                SlabMode::Mean => (sum / (hi - lo) as f64) as f32,
            });
        }
    }
    let vs = v.voxel_size();
    Ok(Slice { width: w, height: h, values, frame: f, pixel_size: [vs[f.right.axis], vs[f.up.axis]], slices: lo..hi })
}

/// How values become colours.
#[derive(Clone, Copy, Debug)]
pub enum Shading<'a> {
    /// The transfer function's colour (its opacity is not applied: a slice is an image).
    Transfer(&'a TransferFunction),
    /// Grey from black at `level - width / 2` to white at `level + width / 2`.
    Window { level: f32, width: f32 },
}

impl Shading<'_> {
    /// The colour of `v` as 8-bit RGB (each channel rounded to nearest).
    pub fn rgb8(&self, v: f32) -> [u8; 3] {
        let q = |c: f32| (c.clamp(0.0, 1.0) * 255.0).round() as u8;
        match *self {
            Shading::Transfer(tf) => {
                let c = tf.eval(v);
                [q(c[0]), q(c[1]), q(c[2])]
            }
            Shading::Window { level, width } => {
                let g = if width > 0.0 {
                    (v - (level - 0.5 * width)) / width
                } else if v >= level {
                    1.0
                } else {
                    0.0
                };
                let g = if g.is_nan() { 0.0 } else { g };
                [q(g); 3]
            }
        }
    }
}

impl Slice {
    /// The slice as opaque RGBA8 pixels, rows top to bottom.
    pub fn rgba8(&self, shading: &Shading) -> Vec<u8> {
        let mut out = Vec::with_capacity(self.values.len() * 4);
        for &v in &self.values {
            let [r, g, b] = shading.rgb8(v);
            out.extend_from_slice(&[r, g, b, 255]);
        }
        out
    }
}
