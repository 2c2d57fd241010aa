//! How a volume's voxels are held on the GPU: u8 and i8 volumes exactly in 8 bits, the others as
//! IEEE half floats (f16, 11 significant bits) of their value normalised to the volume's range,
//! or, asked for with [`Precision`], in 8 bits (half the memory) or as f32 (exact to f32
//! rounding, twice the memory). One definition of that normalisation for the uploader (`vrt-gpu`)
//! and for `vrt info`, which states the quantisation error of each map.

use crate::{Volume, VoxelData};

/// The GPU precision asked for a volume: scene-file `precision = "auto" | "u8" | "f32"` on a
/// `[[volumes]]` entry, or `vrt render --precision` for every volume left at `Auto`. u8 and i8
/// volumes are stored exactly in 8 bits whatever is asked.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash)]
pub enum Precision {
    /// u16, i16 and f32 volumes as f16 of the range-normalised value (R16Float).
    #[default]
    Auto,
    /// 8 bits of the range-normalised value (R8Unorm): 1/255 of the range, half the memory.
    U8,
    /// f32 of the range-normalised value (R32Float): twice the memory of f16; needs an adapter
    /// that filters 32-bit float textures (wgpu `FLOAT32_FILTERABLE`). Such volumes are bricked.
    F32,
}

impl Precision {
    pub fn parse(s: &str) -> Result<Self, String> {
        match s {
            "auto" => Ok(Self::Auto),
            "u8" => Ok(Self::U8),
            "f32" => Ok(Self::F32),
            _ => Err(format!("precision {s:?}: expected auto, u8 or f32")),
        }
    }
    pub fn name(self) -> &'static str {
        match self {
            Self::Auto => "auto",
            Self::U8 => "u8",
            Self::F32 => "f32",
        }
    }
}

/// How a volume's texels are stored on the GPU.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Texels {
    /// R8Unorm: u8, i8 + 128, or another type's normalised value rounded to 1/255.
    Byte,
    /// R16Float of the normalised value.
    Half,
    /// R32Float of the normalised value.
    Float,
}

impl Texels {
    /// Bytes per texel.
    pub fn bytes(self) -> u64 {
        match self {
            Self::Byte => 1,
            Self::Half => 2,
            Self::Float => 4,
        }
    }
    pub fn bits(self) -> u64 {
        8 * self.bytes()
    }
}

/// The texels of volume `v`: its own [`Volume::precision`], or `default` where that is `Auto`.
pub fn texels(v: &Volume, default: Precision) -> Texels {
    if !is_wide(v) {
        return Texels::Byte;
    }
    match if v.precision == Precision::Auto { default } else { v.precision } {
        Precision::Auto => Texels::Half,
        Precision::U8 => Texels::Byte,
        Precision::F32 => Texels::Float,
    }
}

/// IEEE half from f32 (round to nearest even), for R16Float uploads.
pub fn f32_to_f16(x: f32) -> u16 {
    let b = x.to_bits();
    let sign = ((b >> 16) & 0x8000) as u16;
    let exp = ((b >> 23) & 0xff) as i32;
    let man = b & 0x7f_ffff;
    if exp == 0xff {
        return sign | 0x7c00 | if man != 0 { 0x200 } else { 0 };
    }
    let e = exp - 127 + 15;
    if e >= 0x1f {
        return sign | 0x7c00;
    }
    if e <= 0 {
        if e < -10 {
            return sign;
        }
        let m = man | 0x80_0000;
        let shift = (14 - e) as u32;
        let half = 1u32 << (shift - 1);
        let rounded = (m + half - 1 + ((m >> shift) & 1)) >> shift;
        return sign | rounded as u16;
    }
    let half_man = man >> 13;
    let rest = man & 0x1fff;
    let mut h = ((e as u32) << 10) | half_man;
    if rest > 0x1000 || (rest == 0x1000 && (half_man & 1) == 1) {
        h += 1;
    }
    sign | h as u16
}

/// f32 from an IEEE half (finite values).
pub fn f16_to_f32(h: u16) -> f32 {
    let e = ((h >> 10) & 0x1f) as i32;
    let m = (h & 0x3ff) as f32;
    let s = if h & 0x8000 != 0 { -1.0 } else { 1.0 };
    s * match e {
        0 => m * 2f32.powi(-24),
        _ => (1.0 + m / 1024.0) * 2f32.powi(e - 15),
    }
}

/// `(value_min, value_range)` of the atlas: data = value_min + texel * value_range. u8: 0, 255;
/// i8: -128, 255 (both exact in 8 bits); others: the volume's min and range.
pub fn atlas_value_range(v: &Volume) -> (f32, f32) {
    if let Some(l) = &v.levels {
        return l.value_range();
    }
    match v.data {
        VoxelData::U8(_) => (0.0, 255.0),
        VoxelData::I8(_) => (-128.0, 255.0),
        _ => {
            let (lo, hi) = (v.stats.min, v.stats.max);
            (lo, if hi > lo { hi - lo } else { 1.0 })
        }
    }
}

/// Whether the volume's type is wider than 8 bits (u16, i16, f32): stored as f16 by default
/// (else exactly in 8 bits).
pub fn is_wide(v: &Volume) -> bool {
    !matches!(v.data, VoxelData::U8(_) | VoxelData::I8(_))
}

/// The largest difference (data units) between a voxel and the value the GPU holds for it:
/// `None` for the exact 8-bit types, else the f16 quantisation error of the normalised value
/// (at most a 4096th of the range for values in its upper half). Non-finite voxels (drawn as the
/// minimum) are left out.
pub fn gpu_quantisation_error(v: &Volume) -> Option<f32> {
    quantisation_error(v, Texels::Half)
}

/// As [`gpu_quantisation_error`] for the texels `t` (`None` for the exact 8-bit types).
pub fn quantisation_error(v: &Volume, t: Texels) -> Option<f32> {
    if !is_wide(v) {
        return None;
    }
    let map = TexelMap::stored(v, t);
    let (_, range) = atlas_value_range(v);
    let mut worst = 0f32;
    v.data.for_each(|x| {
        if x.is_finite() {
            worst = worst.max((map.value_min + map.quantised(x) * range - x).abs());
        }
    });
    Some(worst)
}

/// A volume's voxels as GPU texels (what `vrt-gpu` uploads, and what [`quantisation_error`]
/// measures): for 8-bit texels the byte (u8, i8 + 128, or another type's
/// value normalised to [value_min, value_min + value_range] and rounded to 1/255), for 16- and
/// 32-bit ones the f16 or f32 of the normalised value (non-finite: 0).
#[derive(Clone, Copy, Debug)]
pub struct TexelMap {
    pub texels: Texels,
    pub value_min: f32,
    pub inv_range: f32,
}

impl TexelMap {
    /// As `texels`.
    pub fn stored(v: &Volume, texels: Texels) -> Self {
        let (value_min, range) = atlas_value_range(v);
        Self { texels, value_min, inv_range: 1.0 / range }
    }
    #[inline]
    fn normalised(&self, x: f32) -> f32 {
        if x.is_finite() {
            ((x - self.value_min) * self.inv_range).clamp(0.0, 1.0)
        } else {
            0.0
        }
    }
    #[inline]
    fn byte(&self, x: f32) -> u8 {
        (self.normalised(x) * 255.0).round() as u8
    }
    /// Bytes per texel.
    pub fn bpp(&self) -> u64 {
        self.texels.bytes()
    }
    /// The f16 bits of a wide volume's value.
    #[inline]
    fn half(&self, x: f32) -> u16 {
        f32_to_f16(self.normalised(x))
    }
    /// The texel value (normalised) that a value of a u16, i16 or f32 volume is stored as.
    #[inline]
    pub fn quantised(&self, x: f32) -> f32 {
        match self.texels {
            Texels::Byte => self.byte(x) as f32 / 255.0,
            Texels::Half => f16_to_f32(self.half(x)),
            Texels::Float => self.normalised(x),
        }
    }
    /// The texel value the GPU reads for voxel `i` (what its trilinear filter starts from).
    #[inline]
    pub fn texel(&self, d: &VoxelData, i: usize) -> f32 {
        match d {
            VoxelData::U8(v) => v[i] as f32 / 255.0,
            VoxelData::I8(v) => (v[i] as i16 + 128) as f32 / 255.0,
            _ => self.quantised(d.get(i)),
        }
    }
    /// The texel bytes of voxels `range` (storage order).
    pub fn texel_bytes(&self, d: &VoxelData, range: std::ops::Range<usize>) -> Vec<u8> {
        let mut out = Vec::with_capacity(range.len() * self.bpp() as usize);
        for i in range {
            self.push(d, i, &mut out);
        }
        out
    }
    /// Appends voxel `i`'s texel bytes.
    #[inline]
    pub fn push(&self, d: &VoxelData, i: usize, out: &mut Vec<u8>) {
        match d {
            VoxelData::U8(v) => out.push(v[i]),
            VoxelData::I8(v) => out.push((v[i] as i16 + 128) as u8),
            _ => match self.texels {
                Texels::Byte => out.push(self.byte(d.get(i))),
                Texels::Half => out.extend_from_slice(&self.half(d.get(i)).to_le_bytes()),
                Texels::Float => out.extend_from_slice(&self.normalised(d.get(i)).to_le_bytes()),
            },
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn halves_round_trip() {
        for (x, want) in [(1.0f32, 1.0f32), (0.5, 0.5), (0.0, 0.0), (1.0 / 3.0, 0.333_251_95), (6.1035156e-5, 6.1035156e-5)] {
            assert_eq!(f16_to_f32(f32_to_f16(x)), want, "{x}");
        }
    }
}
