//! The CPU side of transfer functions and materials: LUT contents, the texel-to-LUT mapping, the
//! CPU references of the macrocell passes, pre-integration prefix sums, and the typed key by
//! which instances share a LUT.

use glam::Mat3;
use vrt_core::{ColorByVolume, Light, TransferFunction, Volume, COLOR_LUT_SIZE};

use super::slots::AtlasSlot;
use crate::jobs::{LUT_SIZE, MACROCELL};
use crate::layout::{GpuLight, GpuMaterial, LIGHT_DIRECTIONAL, LIGHT_POINT};

/// What makes two instances' LUT and macrocell classification the same: the volume, the
/// transfer function, the DVR switch and the isosurface levels (bits of each f32, so that the key
/// is `Eq` and `Hash`). Instances share their LUT by this key only when one each would not fit
/// the storage-buffer binding.
#[derive(Clone, Debug, PartialEq, Eq, Hash)]
pub struct LutKey {
    pub volume: usize,
    /// Per control point: its value, rgba and albedo (`u32::MAX`, a NaN, where none), as f32 bits.
    pub points: Vec<[u32; 6]>,
    pub opacity_scale: u32,
    pub dvr: bool,
    pub levels: Vec<u32>,
}

impl LutKey {
    pub fn of(vi: &vrt_core::VolumeInstance) -> Self {
        Self {
            volume: vi.volume,
            points: vi
                .transfer
                .points
                .iter()
                .map(|p| {
                    let albedo = p.albedo.map_or(u32::MAX, f32::to_bits);
                    [p.value.to_bits(), p.rgba[0].to_bits(), p.rgba[1].to_bits(), p.rgba[2].to_bits(), p.rgba[3].to_bits(), albedo]
                })
                .collect(),
            opacity_scale: vi.transfer.opacity_scale.to_bits(),
            dvr: vi.display.dvr,
            levels: vi.display.isosurfaces.iter().map(|s| s.level.to_bits()).collect(),
        }
    }
}

/// Per-cell value range of each volume (with a one-voxel apron for trilinear support).
#[derive(Clone, Debug)]
pub struct MacrocellRanges {
    pub dims: [u32; 3],
    pub min_max: Vec<[f32; 2]>,
}

pub fn material_gpu(m: &vrt_core::Material) -> GpuMaterial {
    GpuMaterial {
        diffuse: m.diffuse,
        opacity: m.opacity,
        specular: m.specular,
        shininess: m.shininess,
        tex_volume: crate::layout::NONE,
        tex_lut_first: 0,
        tex_lut_scale: 0.0,
        tex_lut_offset: 0.0,
        tex_slab_step: [0.0; 3],
        tex_slab: 1,
        ..pbr_fields(m)
    }
}

/// A material record with only the path tracer's fields set from `m` (the rest zero).
pub fn pbr_fields(m: &vrt_core::Material) -> GpuMaterial {
    let p = m.pbr();
    GpuMaterial {
        roughness: p.roughness,
        metalness: p.metalness,
        transmission: p.transmission,
        ior: p.ior,
        thin: p.thin as u32,
        ..bytemuck::Zeroable::zeroed()
    }
}

pub fn light_gpu(l: &Light) -> GpuLight {
    use crate::layout::{LIGHT_SHAPE_NONE, LIGHT_SHAPE_RECT, LIGHT_SHAPE_SPHERE};
    let scaled = |color: [f32; 3], intensity: f32| color.map(|c| c * intensity);
    let base = GpuLight { color: l.point_equivalent(), ..bytemuck::Zeroable::zeroed() };
    match *l {
        Light::Directional { direction, .. } => GpuLight { position: (-direction.normalize()).into(), kind: LIGHT_DIRECTIONAL, ..base },
        Light::Point { position, .. } => GpuLight { position: position.into(), kind: LIGHT_POINT, shape: LIGHT_SHAPE_NONE, ..base },
        Light::Sphere { position, radius, color, intensity } => {
            GpuLight { position: position.into(), kind: LIGHT_POINT, shape: LIGHT_SHAPE_SPHERE, radius, radiance: scaled(color, intensity), ..base }
        }
        Light::Rect { corner, edge_u, edge_v, color, intensity } => GpuLight {
            position: (corner + 0.5 * (edge_u + edge_v)).into(),
            kind: LIGHT_POINT,
            shape: LIGHT_SHAPE_RECT,
            edge_u: edge_u.into(),
            edge_v: edge_v.into(),
            radiance: scaled(color, intensity),
            ..base
        },
    }
}

/// LUT of (rgb, sigma_ref = -ln(1 - alpha)) for a transfer function.
pub fn lut_entries(tf: &TransferFunction) -> Vec<[f32; 4]> {
    tf.lut(LUT_SIZE)
        .into_iter()
        .map(|c| {
            let a = c[3].clamp(0.0, 1.0 - 1e-6);
            // 0.0 - ln(1) is +0.0 (a bare negation would give -0.0).
            [c[0], c[1], c[2], 0.0 - (1.0 - a).ln()]
        })
        .collect()
}

/// The path tracer's albedo LUT of a transfer function whose points give albedos (`None` when
/// none does): `LUT_SIZE` entries at the colour LUT's values, each (own albedo, weight of the
/// volume's or frame's albedo, 0, 0) ([`TransferFunction::albedo_mix`]).
pub fn albedo_lut_entries(tf: &TransferFunction) -> Option<Vec<[f32; 4]>> {
    tf.albedo_lut(LUT_SIZE).map(|l| l.into_iter().map(|[own, w]| [own, w, 0.0, 0.0]).collect())
}

/// CPU reference of the GPU `minmax_main` pass (in data values): macrocell value ranges
/// including a one-voxel apron (the support of trilinear samples). Used by tests and benches.
pub fn macrocell_ranges(v: &Volume) -> MacrocellRanges {
    let [nx, ny, nz] = v.dims;
    let mc = |n: u32| n.div_ceil(MACROCELL);
    let dims = [mc(nx), mc(ny), mc(nz)];
    let mut mm = vec![[f32::INFINITY, f32::NEG_INFINITY]; (dims[0] * dims[1] * dims[2]) as usize];
    // Per voxel: contribute to every cell whose apron covers it (cells c with c*M-1 <= i <= (c+1)*M).
    let cells = |i: u32, ncell: u32| {
        let lo = (i.saturating_sub(1)) / MACROCELL;
        let hi = ((i + 1) / MACROCELL).min(ncell - 1);
        lo..=hi
    };
    for z in 0..nz {
        for y in 0..ny {
            for x in 0..nx {
                let mut val = v.value(x, y, z);
                if !val.is_finite() {
                    val = v.stats.min;
                }
                for cz in cells(z, dims[2]) {
                    for cy in cells(y, dims[1]) {
                        for cx in cells(x, dims[0]) {
                            let e = &mut mm[(cx + dims[0] * (cy + dims[1] * cz)) as usize];
                            e[0] = e[0].min(val);
                            e[1] = e[1].max(val);
                        }
                    }
                }
            }
        }
    }
    MacrocellRanges { dims, min_max: mm }
}

/// CPU reference of the GPU `classify_main` pass.
/// Per macrocell, the largest LUT extinction (sigma per reference length) of any value in the
/// cell's range (padded by one LUT entry for linear filtering), as the f32 bits the GPU stores:
/// 0 = empty (skipped), otherwise it also bounds the cell's adaptive step.
pub fn classify(r: &MacrocellRanges, lut: &[[f32; 4]], tf: &TransferFunction) -> Vec<u32> {
    let (lo, hi) = tf.domain();
    let n = lut.len();
    // prefix max of LUT extinction per index range: brute force over the range (cells are few)
    r.min_max
        .iter()
        .map(|&[a, b]| {
            if a > b {
                return 0;
            }
            let to_idx = |v: f32| ((v - lo) / (hi - lo)).clamp(0.0, 1.0) * (n - 1) as f32;
            let i0 = (to_idx(a).floor() as usize).min(n - 1);
            let i1 = (to_idx(b).ceil() as usize).min(n - 1);
            lut[i0..=i1].iter().fold(0.0f32, |m, c| m.max(c[3])).to_bits()
        })
        .collect()
}

/// World length of the shortest voxel edge of a volume instance (of level 0, for a volume
/// streamed from its file's levels).
pub fn reference_length(v: &Volume, transform: &glam::Mat4) -> f32 {
    let l = Mat3::from_mat4(*transform) * vrt_core::pyramid::finest_axes(v);
    l.x_axis.length().min(l.y_axis.length()).min(l.z_axis.length())
}

/// The LUT of an instance: its transfer function's, or all zero when its DVR is off (only
/// isosurfaces are drawn).
pub fn instance_lut(tf: &TransferFunction, display: &vrt_core::VolumeDisplay) -> Vec<[f32; 4]> {
    if display.dvr {
        lut_entries(tf)
    } else {
        vec![[0.0; 4]; LUT_SIZE]
    }
}

/// Texel value to LUT coordinate of an instance: `lc = texel * scale + offset`, from the atlas
/// slot's value range and the transfer function's domain (data = value_min + texel * range;
/// lc = (data - lo) / (hi - lo)).
pub fn lut_mapping(slot: &AtlasSlot, tf: &TransferFunction) -> (f32, f32) {
    let (lo, hi) = tf.domain();
    let span = hi - lo;
    (slot.value_range / span, (slot.value_min - lo) / span)
}

/// The colour-map LUT of an instance coloured by a second volume (rgb, 0).
pub fn color_lut(c: &ColorByVolume) -> Vec<[f32; 4]> {
    c.map.lut(COLOR_LUT_SIZE).into_iter().map(|c| [c[0], c[1], c[2], 0.0]).collect()
}

/// The prefix integrals of a LUT of (rgb, sigma_ref), one per entry, in f64 then rounded:
/// entry i holds (integral of rgb * sigma_ref, integral of sigma_ref) over LUT coordinates
/// [0, i] (in entries), exact for the piecewise-linear colour and extinction the march
/// interpolates (`preint_prefix` and `emission_prefix` in WGSL complete them inside an entry).
pub fn prefix_sums(lut: &[[f32; 4]]) -> Vec<[f32; 4]> {
    let mut out = Vec::with_capacity(lut.len());
    let (mut p, mut s) = ([0f64; 3], 0f64);
    for i in 0..lut.len() {
        out.push([p[0] as f32, p[1] as f32, p[2] as f32, s as f32]);
        let Some(e1) = lut.get(i + 1) else { break };
        let e0 = lut[i];
        let (s0, ds) = (e0[3] as f64, e1[3] as f64 - e0[3] as f64);
        s += s0 + 0.5 * ds;
        for k in 0..3 {
            let (c0, dc) = (e0[k] as f64, e1[k] as f64 - e0[k] as f64);
            p[k] += c0 * s0 + 0.5 * (c0 * ds + dc * s0) + dc * ds / 3.0;
        }
    }
    out
}
