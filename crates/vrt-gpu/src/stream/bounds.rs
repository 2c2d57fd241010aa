//! What the coarsest level of a file says about the level-0 voxels under it, before any of them
//! is read (a volume streamed from its file's levels: `Volume::levels`). The rule, for integer
//! data whose coarse levels are means rounded to the nearest integer (as ome-zarr-py's `mean`
//! downsampling and vrt's own pyramids make them, each level from the one below): rounding adds
//! at most 1/2 per level, so a coarse voxel of mean `m`, `L` levels above level 0, over `N = 8^L`
//! level-0 voxels, all at least the type's minimum `lo`, has a level-0 sum under
//! `(m + L / 2 - lo) N + lo N`, and no single one of them exceeds `lo + (m + L / 2 - lo) N`. A
//! region's level-0 values therefore lie in `[lo, lo + (M + L / 2 - lo) N]` where `M` is the
//! largest coarse mean over it (one coarse voxel of margin below): a region the coarse level shows near the minimum can be left empty
//! (skipped, not streamed) when the transfer function is empty up to that bound, and a bright
//! level-0 voxel under a dim mean is never skipped. Float data has no such bound: every region
//! counts as holding the whole texel range. A pyramid made by subsampling (not means) breaks
//! the rule: a level-0 value that no coarse voxel sampled can stay hidden until its brick is read.

use vrt_core::precision::TexelMap;
use vrt_core::{Volume, VoxelData};

/// Bounds on the level-0 texels of a streamed volume from its coarsest level (the volume's voxels).
pub struct CoarseBounds<'a> {
    v: &'a Volume,
    map: TexelMap,
    d0: [u32; 3],
    /// Level-0 voxels under one coarse voxel.
    n: f32,
    /// Levels from level 0 to the coarsest (each adds up to 1/2 of rounding).
    steps: f32,
    /// The data type's minimum, or `None` for floats (no bound).
    lo: Option<f32>,
}

impl<'a> CoarseBounds<'a> {
    /// The bounds of `v` (coarsest level in memory) over `levels` (the file's level dims, finest
    /// first, the last `v`'s). A pyramid with a level rounded down (13 -> 6 voxels) leaves
    /// level-0 voxels under no coarse voxel: it bounds nothing.
    pub fn new(v: &'a Volume, map: TexelMap, levels: &[[u32; 3]]) -> Self {
        let d0 = levels[0];
        let n = (0..3).map(|k| d0[k] as f32 / v.dims[k].max(1) as f32).product::<f32>().ceil();
        let halved_up = levels.windows(2).all(|w| (0..3).all(|k| w[1][k] == w[0][k].div_ceil(2)));
        let lo = if !halved_up {
            None
        } else {
            match v.data {
                VoxelData::U8(_) | VoxelData::U16(_) => Some(0.0),
                VoxelData::I8(_) => Some(-128.0),
                VoxelData::I16(_) => Some(-32768.0),
                VoxelData::F32(_) => None,
            }
        };
        Self { v, map, d0, n, steps: levels.len().saturating_sub(1) as f32, lo }
    }

    /// Texel range holding every level-0 voxel of the box `lo ..= hi` (level-0 indices).
    pub fn texel_range(&self, lo: [u32; 3], hi: [u32; 3]) -> [f32; 2] {
        let Some(tmin) = self.lo else { return [0.0, 1.0] };
        let dc = self.v.dims;
        let c = |i: u32, k: usize| (i as u64 * dc[k] as u64 / self.d0[k].max(1) as u64) as u32;
        // Level-0 voxel i lies under coarse voxel floor(i / 2^L), which is c(i) or one below it.
        let c0: [u32; 3] = std::array::from_fn(|k| c(lo[k], k).saturating_sub(1));
        let c1: [u32; 3] = std::array::from_fn(|k| c(hi[k], k).min(dc[k] - 1));
        let mut m = f32::NEG_INFINITY;
        for z in c0[2]..=c1[2] {
            for y in c0[1]..=c1[1] {
                let row = dc[0] as usize * (y as usize + dc[1] as usize * z as usize);
                for x in c0[0]..=c1[0] {
                    m = m.max(self.v.data.get(row + x as usize));
                }
            }
        }
        let bound = tmin + (m + 0.5 * self.steps - tmin) * self.n;
        // A 1/1024 margin over the normalised bound covers the texel format's rounding.
        [0.0, ((bound - self.map.value_min) * self.map.inv_range + 1.0 / 1024.0).clamp(0.0, 1.0)]
    }

    /// Per macrocell of `m`³ level-0 voxels (with the one-voxel apron), its texel range bound.
    pub fn macrocells(&self, m: u32) -> ([u32; 3], Vec<[f32; 2]>) {
        let d = self.d0.map(|n| n.div_ceil(m));
        let mut out = Vec::with_capacity(d.iter().map(|&x| x as usize).product());
        for z in 0..d[2] {
            for y in 0..d[1] {
                for x in 0..d[0] {
                    let c = [x, y, z];
                    let lo = c.map(|i| (i * m).saturating_sub(1));
                    let hi: [u32; 3] = std::array::from_fn(|k| ((c[k] + 1) * m).min(self.d0[k] - 1));
                    out.push(self.texel_range(lo, hi));
                }
            }
        }
        (d, out)
    }

    /// Per brick of a level of `dims` voxels in bricks of `brick` (apron included), its bound.
    pub fn bricks(&self, dims: [u32; 3], brick: u32) -> Vec<[f32; 2]> {
        let bd = dims.map(|n| n.div_ceil(brick));
        let mut out = Vec::with_capacity(bd.iter().map(|&x| x as usize).product());
        for z in 0..bd[2] {
            for y in 0..bd[1] {
                for x in 0..bd[0] {
                    let b = [x, y, z];
                    // The brick's level voxels, then the level-0 voxels they cover.
                    let lo: [u32; 3] = std::array::from_fn(|k| (b[k] * brick) as u64 * self.d0[k] as u64 / dims[k] as u64).map(|v| v as u32);
                    let hi: [u32; 3] = std::array::from_fn(|k| {
                        let end = ((b[k] + 1) * brick + 1).min(dims[k]) as u64;
                        ((end * self.d0[k] as u64).div_ceil(dims[k] as u64) as u32).clamp(1, self.d0[k]) - 1
                    });
                    out.push(self.texel_range(lo, hi));
                }
            }
        }
        out
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use glam::{Mat3, Vec3};
    use vrt_core::precision::Texels;

    /// A 4³ coarsest level over a 16³ level 0 (N = 64, 2 levels up): a coarse mean of 1024 (a
    /// single level-0 voxel of 65535 among 63 zeros) bounds its region at the whole range, a zero
    /// region at 64 / 65535 (plus the margin); a float volume, or a pyramid rounded down, bounds nothing.
    #[test]
    fn mean_bounds() {
        let mut d = vec![0u16; 64];
        d[63] = 1024;
        let v = Volume::new("c", [4; 3], VoxelData::U16(d), Vec3::ZERO, Mat3::IDENTITY, "t");
        let map = TexelMap { texels: Texels::Half, value_min: 0.0, inv_range: 1.0 / 65535.0 };
        let levels = [[16; 3], [8; 3], [4; 3]];
        let b = CoarseBounds::new(&v, map, &levels);
        assert_eq!(b.texel_range([12; 3], [15; 3]), [0.0, 1.0], "under the bright mean");
        let far = b.texel_range([0; 3], [3; 3]);
        assert!((far[1] - (64.0 / 65535.0 + 1.0 / 1024.0)).abs() < 1e-6, "{far:?}");
        let (dims, cells) = b.macrocells(8);
        assert_eq!(dims, [2; 3]);
        assert_eq!(cells[7], [0.0, 1.0], "the cell over the bright coarse voxel");
        assert!(cells[0][1] < 0.002, "the far cell: {:?}", cells[0]);
        let f = Volume::new("f", [4; 3], VoxelData::F32(vec![0.0; 64]), Vec3::ZERO, Mat3::IDENTITY, "t");
        assert_eq!(CoarseBounds::new(&f, map, &levels).texel_range([0; 3], [3; 3]), [0.0, 1.0]);
        let down = [[17, 16, 16], [8, 8, 8], [4, 4, 4]];
        let v17 = Volume::new("c", [4; 3], VoxelData::U16(vec![0; 64]), Vec3::ZERO, Mat3::IDENTITY, "t");
        assert_eq!(CoarseBounds::new(&v17, map, &down).texel_range([0; 3], [3; 3]), [0.0, 1.0]);
    }
}
