//! Making a large volume fit: a region of its grid (`crop`) and its average over blocks of
//! `f^3` voxels (`downsample`), each placed in world space where its voxels lie in the original
//! (what `vrt render --region` and `--downsample` do when a map exceeds the GPU's 3D-texture size
//! or memory).

use glam::Vec3;

use crate::{Volume, VoxelData};

/// A region of a grid: voxel index ranges `lo[a]..hi[a]` (end exclusive) per axis.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Region {
    pub lo: [u32; 3],
    pub hi: [u32; 3],
}

impl Region {
    /// Parses `x0:x1,y0:y1,z0:z1` (voxel indices, end exclusive; an empty side means the grid's
    /// start or end, e.g. `:,:,100:200`).
    pub fn parse(text: &str) -> Result<Self, String> {
        let parts: Vec<&str> = text.split(',').map(str::trim).collect();
        if parts.len() != 3 {
            return Err(format!("{text:?}: expected x0:x1,y0:y1,z0:z1"));
        }
        let (mut lo, mut hi) = ([0u32; 3], [u32::MAX; 3]);
        for (a, p) in parts.iter().enumerate() {
            let (l, h) = p.split_once(':').ok_or_else(|| format!("{text:?}: axis {a} ({p:?}) needs a colon, as in 10:200"))?;
            let num = |s: &str, d: u32| if s.trim().is_empty() { Ok(d) } else { s.trim().parse::<u32>().map_err(|e| format!("{text:?}: {s:?}: {e}")) };
            lo[a] = num(l, 0)?;
            hi[a] = num(h, u32::MAX)?;
        }
        Ok(Self { lo, hi })
    }
}

fn map_data(d: &VoxelData, idx: impl Fn(&mut dyn FnMut(usize)), average: Option<usize>) -> VoxelData {
    // Gathers the voxels `idx` visits; with `average = Some(m)`, every m consecutive visits are
    // averaged into one voxel (integer types round to nearest).
    macro_rules! gather {
        ($v:expr, $variant:ident, $t:ty) => {{
            let mut out: Vec<$t> = Vec::new();
            match average {
                None => idx(&mut |i| out.push($v[i])),
                Some(m) => {
                    let (mut sum, mut k) = (0f64, 0usize);
                    idx(&mut |i| {
                        sum += $v[i] as f64;
                        k += 1;
                        if k == m {
                            out.push(round_to::<$t>(sum / m as f64));
                            sum = 0.0;
                            k = 0;
                        }
                    })
                }
            }
            VoxelData::$variant(out)
        }};
    }
    match d {
        VoxelData::U8(v) => gather!(v, U8, u8),
        VoxelData::I8(v) => gather!(v, I8, i8),
        VoxelData::U16(v) => gather!(v, U16, u16),
        VoxelData::I16(v) => gather!(v, I16, i16),
        VoxelData::F32(v) => gather!(v, F32, f32),
    }
}

/// Converts a mean back to the voxel type (integers rounded to nearest, saturating).
trait FromMean {
    fn from_mean(x: f64) -> Self;
}
impl FromMean for f32 {
    fn from_mean(x: f64) -> Self {
        x as f32
    }
}
macro_rules! int_from_mean {
    ($($t:ty),*) => {$(impl FromMean for $t {
        fn from_mean(x: f64) -> Self {
            x.round() as $t
        }
    })*};
}
int_from_mean!(u8, i8, u16, i16);

fn round_to<T: FromMean>(x: f64) -> T {
    T::from_mean(x)
}

impl Volume {
    /// The part of the grid inside `region` (clamped to the grid), placed where it lies in this
    /// volume. Errors on an empty region.
    pub fn crop(&self, region: Region) -> Result<Volume, String> {
        let lo: [u32; 3] = std::array::from_fn(|a| region.lo[a].min(self.dims[a]));
        let hi: [u32; 3] = std::array::from_fn(|a| region.hi[a].min(self.dims[a]));
        if (0..3).any(|a| hi[a] <= lo[a]) {
            return Err(format!(
                "region {}:{},{}:{},{}:{} of {} ({}x{}x{} voxels) is empty",
                region.lo[0], region.hi[0], region.lo[1], region.hi[1], region.lo[2], region.hi[2], self.name, self.dims[0], self.dims[1], self.dims[2]
            ));
        }
        let dims = [hi[0] - lo[0], hi[1] - lo[1], hi[2] - lo[2]];
        let data = map_data(
            &self.data,
            |f: &mut dyn FnMut(usize)| {
                for z in lo[2]..hi[2] {
                    for y in lo[1]..hi[1] {
                        for x in lo[0]..hi[0] {
                            f(self.index(x, y, z));
                        }
                    }
                }
            },
            None,
        );
        let origin = self.index_to_world(Vec3::new(lo[0] as f32, lo[1] as f32, lo[2] as f32));
        Ok(self.derived(format!("{} [{}:{},{}:{},{}:{}]", self.name, lo[0], hi[0], lo[1], hi[1], lo[2], hi[2]), dims, data, origin, self.axes))
    }

    /// The mean over blocks of `f`^3 voxels (integer types rounded to nearest), each placed at
    /// the centre of its block; voxels past the last whole block along an axis are left out.
    /// Errors when `f` is 0 or larger than an axis.
    pub fn downsample(&self, f: u32) -> Result<Volume, String> {
        if f == 0 {
            return Err("downsample factor 0".into());
        }
        if f == 1 {
            return Ok(self.clone());
        }
        let dims = self.dims.map(|n| n / f);
        if dims.contains(&0) {
            return Err(format!("{} is {}x{}x{} voxels: too small to downsample by {f}", self.name, self.dims[0], self.dims[1], self.dims[2]));
        }
        let data = map_data(
            &self.data,
            |g: &mut dyn FnMut(usize)| {
                for z in 0..dims[2] {
                    for y in 0..dims[1] {
                        for x in 0..dims[0] {
                            for dz in 0..f {
                                for dy in 0..f {
                                    for dx in 0..f {
                                        g(self.index(x * f + dx, y * f + dy, z * f + dz));
                                    }
                                }
                            }
                        }
                    }
                }
            },
            Some((f * f * f) as usize),
        );
        let origin = self.index_to_world(Vec3::splat((f as f32 - 1.0) * 0.5));
        Ok(self.derived(format!("{} (downsampled by {f})", self.name), dims, data, origin, self.axes * f as f32))
    }

    fn derived(&self, name: String, dims: [u32; 3], data: VoxelData, origin: Vec3, axes: glam::Mat3) -> Volume {
        let mut v = Volume::new(name, dims, data, origin, axes, self.format.clone());
        v.file_format = self.file_format;
        v.source = self.source.clone();
        v
    }
}

#[cfg(test)]
mod tests {
    use glam::Mat3;

    use super::*;

    fn ramp() -> Volume {
        let dims = [6u32, 5, 4];
        let d: Vec<f32> = (0..6 * 5 * 4).map(|i| (i % 6) as f32 + 10.0 * ((i / 6) % 5) as f32 + 100.0 * (i / 30) as f32).collect();
        Volume::new(
            "ramp",
            dims,
            VoxelData::F32(d),
            Vec3::new(1.0, 2.0, 3.0),
            Mat3::from_cols(Vec3::new(0.5, 0.0, 0.0), Vec3::new(0.1, 0.5, 0.0), Vec3::new(0.0, 0.0, 2.0)),
            "test",
        )
    }

    #[test]
    fn a_crop_keeps_values_and_world_positions() {
        let v = ramp();
        let c = v.crop(Region { lo: [1, 2, 1], hi: [5, 9, 3] }).unwrap();
        assert_eq!(c.dims, [4, 3, 2]); // y clamped to the grid
        for (x, y, z) in [(0, 0, 0), (3, 2, 1), (1, 1, 0)] {
            assert_eq!(c.value(x, y, z), v.value(x + 1, y + 2, z + 1));
            let (a, b) =
                (c.index_to_world(Vec3::new(x as f32, y as f32, z as f32)), v.index_to_world(Vec3::new((x + 1) as f32, (y + 2) as f32, (z + 1) as f32)));
            assert!((a - b).length() < 1e-5, "{a} vs {b}");
        }
        assert!(v.crop(Region { lo: [6, 0, 0], hi: [9, 5, 4] }).is_err());
    }

    #[test]
    fn a_downsampled_ramp_is_the_block_mean_at_the_block_centre() {
        let v = ramp();
        let d = v.downsample(2).unwrap();
        assert_eq!(d.dims, [3, 2, 2]);
        for (x, y, z) in [(0u32, 0u32, 0u32), (2, 1, 1), (1, 0, 1)] {
            // A linear field's block mean is its value at the block centre.
            let c = Vec3::new(2.0 * x as f32 + 0.5, 2.0 * y as f32 + 0.5, 2.0 * z as f32 + 0.5);
            let want = c.x + 10.0 * c.y + 100.0 * c.z;
            assert!((d.value(x, y, z) - want).abs() < 1e-4, "{} vs {want}", d.value(x, y, z));
            let (a, b) = (d.index_to_world(Vec3::new(x as f32, y as f32, z as f32)), v.index_to_world(c));
            assert!((a - b).length() < 1e-5, "{a} vs {b}");
        }
        assert!(v.downsample(5).is_err(), "4 voxels along z cannot hold a block of 5");
        assert!(v.downsample(0).is_err());
    }

    #[test]
    fn integer_volumes_downsample_to_rounded_means_of_their_type() {
        let v = Volume::new("u8", [2, 2, 2], VoxelData::U8(vec![0, 1, 1, 1, 1, 1, 1, 1]), Vec3::ZERO, Mat3::IDENTITY, "test");
        let d = v.downsample(2).unwrap();
        assert_eq!(d.data, VoxelData::U8(vec![1])); // 7/8 rounds to 1
        let v = Volume::new("i8", [2, 2, 2], VoxelData::I8(vec![-128, -128, -128, -128, 127, 127, 127, 127]), Vec3::ZERO, Mat3::IDENTITY, "test");
        // (4 * -128 + 4 * 127) / 8 = -0.5, rounded half away from zero.
        assert_eq!(v.downsample(2).unwrap().data, VoxelData::I8(vec![-1]));
    }

    #[test]
    fn regions_parse() {
        assert_eq!(Region::parse("1:5, 2:9,:3").unwrap(), Region { lo: [1, 2, 0], hi: [5, 9, 3] });
        assert!(Region::parse("1:5,2:9").is_err());
        assert!(Region::parse("1-5,2:9,0:1").is_err());
        assert!(Region::parse("a:5,2:9,0:1").is_err());
    }
}
