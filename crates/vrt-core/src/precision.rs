//! How a volume's voxels are held on the GPU: u8 and i8 volumes exactly in an 8-bit atlas, the
//! others as IEEE half floats (f16, 11 significant bits) of their value normalised to the
//! volume's range. One definition of that normalisation for the uploader (`vrt-gpu`) and for
//! `vrt info`, which states the quantisation error of each map.

use crate::{Volume, VoxelData};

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
    match v.data {
        VoxelData::U8(_) => (0.0, 255.0),
        VoxelData::I8(_) => (-128.0, 255.0),
        _ => {
            let (lo, hi) = (v.stats.min, v.stats.max);
            (lo, if hi > lo { hi - lo } else { 1.0 })
        }
    }
}

/// Whether the volume lives in the 16-bit atlas (else the exact 8-bit one).
pub fn is_wide(v: &Volume) -> bool {
    !matches!(v.data, VoxelData::U8(_) | VoxelData::I8(_))
}

/// The largest difference (data units) between a voxel and the value the GPU holds for it:
/// `None` for the exact 8-bit types, else the f16 quantisation error of the normalised value
/// (at most a 4096th of the range for values in its upper half). Non-finite voxels (drawn as the
/// minimum) are left out.
pub fn gpu_quantisation_error(v: &Volume) -> Option<f32> {
    if !is_wide(v) {
        return None;
    }
    let (lo, range) = atlas_value_range(v);
    let inv = 1.0 / range;
    let mut worst = 0f32;
    v.data.for_each(|x| {
        if x.is_finite() {
            let n = ((x - lo) * inv).clamp(0.0, 1.0);
            let back = lo + f16_to_f32(f32_to_f16(n)) * range;
            worst = worst.max((back - x).abs());
        }
    });
    Some(worst)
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
