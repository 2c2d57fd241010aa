//! A resolution pyramid of a volume's GPU texels, built on load for streamed storage (vrt-gpu's
//! `stream`): level 0 holds the texels exactly as the bricked and dense uploads store them
//! ([`TexelMap`]); level l + 1 is the 2x2x2 box mean of level l (an odd edge repeats its last
//! voxel), rounded to the same texel format, until every edge fits one brick. Each coarse level
//! also keeps the min and max of the level-0 texels under each of its voxels, so a coarse
//! brick's range includes every finer value it stands for (empty-space decisions made on a
//! coarse level stay conservative: a mean can hide a bright voxel, the max cannot).

use crate::precision::{f16_to_f32, f32_to_f16, TexelMap, Texels};
use crate::{Volume, VoxelData};

/// The levels of a volume read on demand from its file (an OME-Zarr pyramid streamed from its
/// own levels, `io::zarr::levels`): the [`Volume`] in memory holds only the coarsest level, placed
/// so that it spans level 0's box (each level's voxel is the box over its dims: the streamed
/// sampler's convention), and its [`Volume::levels`] reads blocks of the finer ones.
///
/// A file's coarse levels are means or subsamples of the finer ones, so they bound nothing:
/// residency and empty-space skipping treat every region whose level-0 voxels have not been
/// read as holding any value of the texel range ([`LevelSource::value_range`]).
pub trait LevelSource: Send + Sync + std::fmt::Debug {
    /// Dims (volume order, x first) of every level, finest first; the last is the volume's own.
    fn level_dims(&self) -> &[[u32; 3]];
    /// The voxels `lo .. hi` (exclusive, inside the level) of `level`, x fastest, in the volume's
    /// data type; an error names the file and chunk that failed.
    fn read(&self, level: usize, lo: [u32; 3], hi: [u32; 3]) -> Result<VoxelData, String>;
    /// `(value_min, value_range)` the GPU texels are normalised to: the data type's whole range
    /// for 8- and 16-bit integers (no level-0 value is clamped), the coarsest level's range for
    /// floats (finer values outside it are clamped to it).
    fn value_range(&self) -> (f32, f32);
    /// What [`LevelSource::read`] reported but did not fail on (chunks refilled from coarser
    /// levels), drained.
    fn take_warnings(&self) -> Vec<String> {
        Vec::new()
    }
}

/// Voxel axes (world step per voxel, columns) of level 0 of `v`: `v.axes` itself, or for a volume
/// streamed from its file's levels, the coarsest level's axes scaled to level 0's dims.
pub fn finest_axes(v: &Volume) -> glam::Mat3 {
    match &v.levels {
        Some(l) => {
            let d0 = l.level_dims()[0];
            let s = std::array::from_fn::<f32, 3, _>(|k| v.dims[k] as f32 / d0[k].max(1) as f32);
            glam::Mat3::from_cols(v.axes.x_axis * s[0], v.axes.y_axis * s[1], v.axes.z_axis * s[2])
        }
        None => v.axes,
    }
}

/// Level-0 dims of `v` (its own, or its streamed source's).
pub fn finest_dims(v: &Volume) -> [u32; 3] {
    v.levels.as_ref().map_or(v.dims, |l| l.level_dims()[0])
}

/// Brick `b` of level `l` of `src`, as [`TexelPyramid::brick_texels`] lays it out ((brick+1)³
/// texels with the apron, voxels past the level's edge repeating the edge), stored as `map` says.
pub fn source_brick_texels(src: &dyn LevelSource, map: &TexelMap, l: usize, b: [u32; 3], brick: u32) -> Result<Vec<u8>, String> {
    let dims = src.level_dims()[l];
    let lo: [u32; 3] = std::array::from_fn(|k| (b[k] * brick).min(dims[k] - 1));
    let hi: [u32; 3] = std::array::from_fn(|k| ((b[k] + 1) * brick + 1).min(dims[k]));
    let data = src.read(l, lo, hi)?;
    let n: [usize; 3] = std::array::from_fn(|k| (hi[k] - lo[k]) as usize);
    if data.len() != n[0] * n[1] * n[2] {
        return Err(format!("level {l}: a block of {n:?} voxels read as {} voxels", data.len()));
    }
    let p = brick as usize + 1;
    let mut out = Vec::with_capacity(p * p * p * map.bpp() as usize);
    for z in 0..p {
        let vz = z.min(n[2] - 1);
        for y in 0..p {
            let row = n[0] * (y.min(n[1] - 1) + n[1] * vz);
            for x in 0..p {
                map.push(&data, row + x.min(n[0] - 1), &mut out);
            }
        }
    }
    Ok(out)
}

/// One level: its texels (storage format, x fastest) and, for levels past 0, the min and max of
/// the level-0 texels each voxel covers.
#[derive(Clone, Debug)]
pub struct PyramidLevel {
    pub dims: [u32; 3],
    pub texels: Vec<u8>,
    min: Vec<f32>,
    max: Vec<f32>,
}

/// Texel pyramid of one volume.
#[derive(Clone, Debug)]
pub struct TexelPyramid {
    pub format: Texels,
    pub levels: Vec<PyramidLevel>,
}

/// Level dims of a pyramid over `dims` for bricks of `brick` voxels: halved (rounding up) until
/// every edge is at most one brick.
pub fn level_dims(dims: [u32; 3], brick: u32) -> Vec<[u32; 3]> {
    let mut out = vec![dims];
    while out.last().is_some_and(|d| d.iter().any(|&n| n > brick)) {
        let d = *out.last().unwrap();
        out.push(d.map(|n| n.div_ceil(2)));
    }
    out
}

/// Texel `i` of `bytes` stored as `format`, as the GPU reads it (normalised).
pub fn decode_texel(format: Texels, bytes: &[u8], i: usize) -> f32 {
    decode(format, bytes, i)
}

fn decode(format: Texels, bytes: &[u8], i: usize) -> f32 {
    match format {
        Texels::Byte => bytes[i] as f32 / 255.0,
        Texels::Half => f16_to_f32(u16::from_le_bytes([bytes[2 * i], bytes[2 * i + 1]])),
        Texels::Float => f32::from_le_bytes([bytes[4 * i], bytes[4 * i + 1], bytes[4 * i + 2], bytes[4 * i + 3]]),
    }
}

fn encode(format: Texels, x: f32, out: &mut Vec<u8>) {
    match format {
        Texels::Byte => out.push((x.clamp(0.0, 1.0) * 255.0).round() as u8),
        Texels::Half => out.extend_from_slice(&f32_to_f16(x).to_le_bytes()),
        Texels::Float => out.extend_from_slice(&x.to_le_bytes()),
    }
}

impl TexelPyramid {
    /// The pyramid of `v` stored as `map` says, for bricks of `brick` voxels.
    pub fn build(v: &Volume, map: &TexelMap, brick: u32) -> Self {
        let format = map.texels;
        let n0 = v.voxel_count() as usize;
        let level0 = PyramidLevel { dims: v.dims, texels: map.texel_bytes(&v.data, 0..n0), min: Vec::new(), max: Vec::new() };
        let mut levels = vec![level0];
        for dims in level_dims(v.dims, brick).into_iter().skip(1) {
            let f = levels.last().unwrap();
            let [fx, fy, fz] = f.dims.map(|n| n as usize);
            let [cx, cy, cz] = dims.map(|n| n as usize);
            let cn = cx * cy * cz;
            let (mut texels, mut min, mut max) = (Vec::with_capacity(cn * format.bytes() as usize), Vec::with_capacity(cn), Vec::with_capacity(cn));
            for z in 0..cz {
                for y in 0..cy {
                    for x in 0..cx {
                        let (mut sum, mut lo, mut hi) = (0.0f64, f32::INFINITY, f32::NEG_INFINITY);
                        for dz in 0..2 {
                            for dy in 0..2 {
                                for dx in 0..2 {
                                    let i = (2 * x + dx).min(fx - 1) + fx * ((2 * y + dy).min(fy - 1) + fy * (2 * z + dz).min(fz - 1));
                                    let t = decode(format, &f.texels, i);
                                    sum += t as f64;
                                    let (a, b) = if f.min.is_empty() { (t, t) } else { (f.min[i], f.max[i]) };
                                    lo = lo.min(a);
                                    hi = hi.max(b);
                                }
                            }
                        }
                        let mean = (sum / 8.0) as f32;
                        encode(format, mean, &mut texels);
                        // The stored mean lies in [lo, hi]: both are texels of the format.
                        let stored = decode(format, &texels, texels.len() / format.bytes() as usize - 1);
                        min.push(lo.min(stored));
                        max.push(hi.max(stored));
                    }
                }
            }
            levels.push(PyramidLevel { dims, texels, min, max });
        }
        Self { format, levels }
    }

    /// Bricks per axis of level `l` for bricks of `brick`.
    pub fn brick_dims(&self, l: usize, brick: u32) -> [u32; 3] {
        self.levels[l].dims.map(|n| n.div_ceil(brick))
    }

    /// Brick `b` of level `l`: (brick+1)³ texels with the one-voxel apron, x fastest, voxels past
    /// the level's edge repeating the edge (the layout of vrt-gpu's `BrickGrid::brick_texels`).
    pub fn brick_texels(&self, l: usize, b: [u32; 3], brick: u32) -> Vec<u8> {
        let lev = &self.levels[l];
        let bpp = self.format.bytes() as usize;
        let p = brick as usize + 1;
        let [nx, ny, nz] = lev.dims.map(|n| n as usize);
        let s = brick as usize;
        let mut out = Vec::with_capacity(p * p * p * bpp);
        for z in 0..p {
            let vz = (b[2] as usize * s + z).min(nz - 1);
            for y in 0..p {
                let vy = (b[1] as usize * s + y).min(ny - 1);
                let row = nx * (vy + ny * vz);
                for x in 0..p {
                    let vx = (b[0] as usize * s + x).min(nx - 1);
                    let i = (row + vx) * bpp;
                    out.extend_from_slice(&lev.texels[i..i + bpp]);
                }
            }
        }
        out
    }

    /// Per brick of level `l` (brick order), the texel range over its stored voxels (apron
    /// included) of every level-0 texel they cover; [inf, -inf] for none.
    pub fn brick_ranges(&self, l: usize, brick: u32) -> Vec<[f32; 2]> {
        let lev = &self.levels[l];
        let bd = self.brick_dims(l, brick).map(|n| n as usize);
        let [nx, ny, nz] = lev.dims.map(|n| n as usize);
        let s = brick as usize;
        let mut out = vec![[f32::INFINITY, f32::NEG_INFINITY]; bd[0] * bd[1] * bd[2]];
        for (k, r) in out.iter_mut().enumerate() {
            let (bx, by, bz) = (k % bd[0], (k / bd[0]) % bd[1], k / (bd[0] * bd[1]));
            for z in bz * s..=((bz + 1) * s).min(nz - 1) {
                for y in by * s..=((by + 1) * s).min(ny - 1) {
                    for x in bx * s..=((bx + 1) * s).min(nx - 1) {
                        let i = x + nx * (y + ny * z);
                        let (a, b) = if lev.min.is_empty() {
                            let t = decode(self.format, &lev.texels, i);
                            (t, t)
                        } else {
                            (lev.min[i], lev.max[i])
                        };
                        r[0] = r[0].min(a);
                        r[1] = r[1].max(b);
                    }
                }
            }
        }
        out
    }

    /// Host bytes the pyramid holds.
    pub fn bytes(&self) -> u64 {
        self.levels.iter().map(|l| (l.texels.len() + 4 * (l.min.len() + l.max.len())) as u64).sum()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::VoxelData;
    use glam::{Mat3, Vec3};

    fn vol(dims: [u32; 3], f: impl Fn(u32, u32, u32) -> u16) -> Volume {
        let mut d = Vec::new();
        for z in 0..dims[2] {
            for y in 0..dims[1] {
                for x in 0..dims[0] {
                    d.push(f(x, y, z));
                }
            }
        }
        Volume::new("t", dims, VoxelData::U16(d), Vec3::ZERO, Mat3::IDENTITY, "test")
    }

    #[test]
    fn level_dims_halve_to_one_brick() {
        assert_eq!(level_dims([64, 64, 64], 16), vec![[64; 3], [32; 3], [16; 3]]);
        assert_eq!(level_dims([33, 8, 8], 8), vec![[33, 8, 8], [17, 4, 4], [9, 2, 2], [5, 1, 1]]);
        assert_eq!(level_dims([8, 8, 8], 8), vec![[8; 3]]);
    }

    /// Level 1 is the rounded 2x2x2 mean of level 0 (closed form for a linear ramp: the mean of
    /// x, x+1 is x + 0.5); min/max cover every level-0 texel; brick ranges hold every texel of
    /// the brick at every level and level 0's bricks equal the texel map's bytes.
    #[test]
    fn means_ranges_and_bricks() {
        let v = vol([16, 8, 8], |x, y, z| (x * 1000 + y * 10 + z) as u16);
        let map = TexelMap::stored(&v, Texels::Half);
        let p = TexelPyramid::build(&v, &map, 4);
        assert_eq!(p.levels.iter().map(|l| l.dims).collect::<Vec<_>>(), vec![[16, 8, 8], [8, 4, 4], [4, 2, 2]]);
        let l1 = &p.levels[1];
        for (x, y, z) in [(0usize, 0usize, 0usize), (3, 2, 1), (7, 3, 3)] {
            let mut want = 0.0f64;
            for d in 0..8 {
                let i = (2 * x + (d & 1)) + 16 * ((2 * y + ((d >> 1) & 1)) + 8 * (2 * z + (d >> 2)));
                want += map.texel(&v.data, i) as f64 / 8.0;
            }
            let got = decode(Texels::Half, &l1.texels, x + 8 * (y + 4 * z));
            assert_eq!(got, f16_to_f32(f32_to_f16(want as f32)), "voxel {x},{y},{z}");
        }
        for l in 0..p.levels.len() {
            let bd = p.brick_dims(l, 4);
            let ranges = p.brick_ranges(l, 4);
            for (k, r) in ranges.iter().enumerate() {
                let b = [k as u32 % bd[0], (k as u32 / bd[0]) % bd[1], k as u32 / (bd[0] * bd[1])];
                let t = p.brick_texels(l, b, 4);
                for i in 0..125 {
                    let x = decode(Texels::Half, &t, i);
                    assert!(r[0] <= x && x <= r[1], "level {l} brick {b:?}: texel {x} outside {r:?}");
                }
            }
        }
        // Level 2's single brick spans every level-0 value.
        let all = p.brick_ranges(2, 4)[0];
        assert_eq!(all, [map.texel(&v.data, 0), map.texel(&v.data, v.voxel_count() as usize - 1)]);
        let b0 = p.brick_texels(0, [1, 0, 0], 4);
        assert_eq!(&b0[0..2], &map.texel_bytes(&v.data, 4..5)[..]);
    }
}
