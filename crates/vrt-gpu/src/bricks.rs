//! Bricked volume storage: a volume too large for one 3D texture (or for the dense atlas stack,
//! or forced by [`StorageOptions`]) is split into bricks of `B`³ voxels, each stored with a
//! one-voxel apron on its high side ((B+1)³ texels) in a brick pool texture of its precision
//! (`bricks`: R8Unorm, `bricks16`: R16Float, `bricks32`: R32Float for volumes of precision
//! f32, which are always bricked), so hardware trilinear filtering inside a brick
//! reads exactly the texels a dense texture would and brick seams are invisible. A page table
//! per volume (the `pages` buffer) maps brick coordinates to pool slots.
//!
//! Sparse residency: a brick whose value range (with the apron, in texel units) is empty under
//! every visible instance's transfer function and holds none of its isosurface levels is not
//! resident; its page holds a constant texel value inside that range (`PAGE_CONSTANT | f16`),
//! which the sampler returns for every point of the brick. Every such value gives zero
//! extinction and no level crossing, so the image is the one of the dense volume. Instances
//! with lit DVR or isosurfaces (whose gradients reach one voxel into the neighbours) keep the
//! bricks around every resident brick resident too.
//!
//! Macrocell ranges of a bricked volume are computed here on the CPU (the GPU pass reads a
//! dense atlas), in the same texel units and rounding as the GPU's, so classification, skipping
//! and the adaptive step are those of the dense volume.

use rayon::prelude::*;
pub use vrt_core::precision::TexelMap;
use vrt_core::precision::{f16_to_f32, f32_to_f16, Precision, Texels};
use vrt_core::Volume;

/// Page-table flag: the brick is not resident; the low 16 bits are the f16 texel value the
/// sampler returns inside it.
pub const PAGE_CONSTANT: u32 = 0x8000_0000;

/// How volumes are stored on the GPU.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
pub enum BrickMode {
    /// Dense when the volume fits one 3D texture and the dense atlas stack fits the adapter;
    /// bricked (sparse) otherwise, or when the dense scene exceeds the memory budget.
    #[default]
    Auto,
    /// Every volume bricked.
    Always,
    /// Every volume dense (a volume that does not fit is an error).
    Never,
    /// Every volume bricked in a resolution pyramid, only the bricks a view wants on the GPU, in
    /// a brick cache of fixed size ([`crate::stream`]; `StorageOptions::stream`).
    Streamed,
}

impl BrickMode {
    /// The mode's names as `--bricks`, the viewer's `--bricks` and Python's `bricks=` take them.
    pub const NAMES: &'static str = "auto, always, never or streamed";

    /// The mode named `s` (`auto`, `always`, `never`, `streamed`).
    pub fn parse(s: &str) -> Option<Self> {
        Some(match s {
            "auto" => Self::Auto,
            "always" => Self::Always,
            "never" => Self::Never,
            "streamed" => Self::Streamed,
            _ => return None,
        })
    }
}

/// GPU storage of volumes: brick size, residency and the limits they are planned against.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct StorageOptions {
    pub mode: BrickMode,
    /// Brick edge in voxels (without the apron); a multiple of the macrocell edge (8).
    pub brick_size: u32,
    /// Leave bricks that every transfer function and level makes empty off the GPU.
    pub sparse: bool,
    /// Plan against this largest 3D texture edge instead of the adapter's (smaller only; tests).
    pub max_texture_3d: Option<u32>,
    /// GPU memory the scene may use (bytes); `None`: only the adapter's limits are checked
    /// (wgpu reports no memory size), and an allocation that fails is reported as it happens.
    pub memory_budget: Option<u64>,
    /// GPU precision of the volumes whose own [`Volume::precision`] is `Auto` (`--precision`):
    /// `Auto` keeps u16, i16 and f32 volumes as R16Float; `U8` stores them in 8 bits, their values
    /// normalised to the volume's range and rounded to 1/255 of it (half the memory); `F32` as
    /// R32Float, bricked (twice the memory; needs `FLOAT32_FILTERABLE`). u8 and i8 volumes are
    /// exact either way.
    pub precision: Precision,
    /// Budgets of streamed storage (`BrickMode::Streamed`).
    pub stream: StreamOptions,
}

impl Default for StorageOptions {
    fn default() -> Self {
        Self {
            mode: BrickMode::Auto,
            brick_size: 64,
            sparse: true,
            max_texture_3d: None,
            memory_budget: None,
            precision: Precision::Auto,
            stream: StreamOptions::default(),
        }
    }
}

impl StorageOptions {
    /// How volume `v` is stored under these options (its own precision, else theirs).
    pub fn texels(&self, v: &Volume) -> Texels {
        vrt_core::precision::texels(v, self.precision)
    }

    pub fn validate(&self) -> Result<(), String> {
        if self.brick_size < 8 || !self.brick_size.is_multiple_of(8) || self.brick_size > 512 {
            return Err(format!("brick size {} must be a multiple of 8 between 8 and 512", self.brick_size));
        }
        if self.max_texture_3d.is_some_and(|m| m < self.brick_size + 1) {
            return Err(format!("a largest 3D texture of {:?} cannot hold one brick of {}³ voxels plus apron", self.max_texture_3d, self.brick_size));
        }
        Ok(())
    }
}

/// Per macrocell of `m`³ voxels, the texel range over its voxels with a one-voxel apron
/// (`c*m - 1 ..= (c+1)*m`, clamped), as the GPU `minmax_main` pass computes it from a dense
/// atlas; separable, in parallel over slabs of cells. Returns the grid dims and [min, max] per cell.
pub fn macrocell_texel_ranges(v: &Volume, map: &TexelMap, m: u32) -> ([u32; 3], Vec<[f32; 2]>) {
    let [nx, ny, nz] = v.dims.map(|d| d as usize);
    let m = m as usize;
    let mc = [nx.div_ceil(m), ny.div_ceil(m), nz.div_ceil(m)];
    let win = |c: usize, n: usize| c.saturating_mul(m).saturating_sub(1)..=((c + 1) * m).min(n - 1);
    let slab = mc[0] * mc[1];
    let mut out = vec![[f32::INFINITY, f32::NEG_INFINITY]; slab * mc[2]];
    out.par_chunks_mut(slab).enumerate().for_each(|(cz, dst)| {
        // Reduce x per row into cells, then y, over the slab's planes.
        let mut rows = vec![[f32::INFINITY, f32::NEG_INFINITY]; mc[0] * ny];
        for z in win(cz, nz) {
            for y in 0..ny {
                let base = nx * (y + ny * z);
                for cx in 0..mc[0] {
                    let e = &mut rows[cx + mc[0] * y];
                    for x in win(cx, nx) {
                        let t = map.texel(&v.data, base + x);
                        e[0] = e[0].min(t);
                        e[1] = e[1].max(t);
                    }
                }
            }
        }
        for cy in 0..mc[1] {
            for cx in 0..mc[0] {
                let e = &mut dst[cx + mc[0] * cy];
                for y in win(cy, ny) {
                    let r = rows[cx + mc[0] * y];
                    e[0] = e[0].min(r[0]);
                    e[1] = e[1].max(r[1]);
                }
            }
        }
    });
    (mc.map(|x| x as u32), out)
}

/// Largest LUT extinction of any texel value in `range` under an instance (`lut`, texel to LUT
/// coordinate `lc = texel * scale + offset`, padded one entry for filtering: the GPU
/// `classify_main` rule), or infinity when one of `levels` (texel units) lies in the range.
pub fn range_sigma(range: [f32; 2], lut: &[[f32; 4]], scale: f32, offset: f32, levels: &[f32]) -> f32 {
    if levels.iter().any(|&l| range[0] <= l && l <= range[1]) {
        return f32::INFINITY;
    }
    let n = lut.len();
    let top = (n - 1) as f32;
    let l0 = (range[0] * scale + offset).clamp(0.0, 1.0) * top;
    let l1 = (range[1] * scale + offset).clamp(0.0, 1.0) * top;
    let i0 = l0.min(l1).floor() as usize;
    let i1 = (l0.max(l1).ceil() as usize).min(n - 1);
    lut[i0.min(n - 1)..=i1].iter().fold(0.0f32, |a, e| a.max(e[3]))
}

/// What residency must keep for one instance of a bricked volume.
pub struct InstanceNeed {
    pub lut: Vec<[f32; 4]>,
    pub scale: f32,
    pub offset: f32,
    /// Isosurface levels in texel units.
    pub levels: Vec<f32>,
    /// Lit DVR or isosurfaces: gradients read one voxel into neighbouring bricks.
    pub gradients: bool,
}

/// A bricked volume's layout and residency.
#[derive(Clone, Debug)]
pub struct BrickGrid {
    /// Brick edge in voxels (the stored brick is one more on each axis).
    pub brick: u32,
    /// Bricks per axis.
    pub dims: [u32; 3],
    /// Per brick: texel range over its stored voxels (from the macrocells that cover it).
    pub ranges: Vec<[f32; 2]>,
    /// Per brick: resident.
    pub resident: Vec<bool>,
}

impl BrickGrid {
    /// Bricks of `brick`³ over a volume of `dims` with the macrocell ranges of
    /// [`macrocell_texel_ranges`] (edge `m`, dividing `brick`).
    pub fn new(dims: [u32; 3], brick: u32, m: u32, mc_dims: [u32; 3], mc: &[[f32; 2]]) -> Self {
        let bd = dims.map(|n| n.div_ceil(brick));
        let per = brick / m;
        let mut ranges = vec![[f32::INFINITY, f32::NEG_INFINITY]; (bd[0] * bd[1] * bd[2]) as usize];
        for cz in 0..mc_dims[2] {
            for cy in 0..mc_dims[1] {
                for cx in 0..mc_dims[0] {
                    let r = mc[(cx + mc_dims[0] * (cy + mc_dims[1] * cz)) as usize];
                    let b = (cx / per + bd[0] * (cy / per + bd[1] * (cz / per))) as usize;
                    ranges[b][0] = ranges[b][0].min(r[0]);
                    ranges[b][1] = ranges[b][1].max(r[1]);
                }
            }
        }
        // A brick that is not resident reads as one f16 constant, its range minimum rounded to
        // f16 (`pages`). The range residency is decided on holds that constant too, so leaving a
        // brick off is exact for 8- and 32-bit texels as well (their values need not be f16s).
        for r in ranges.iter_mut().filter(|r| r[0].is_finite()) {
            let c = f16_to_f32(f32_to_f16(r[0]));
            r[0] = r[0].min(c);
            r[1] = r[1].max(c);
        }
        let resident = vec![true; ranges.len()];
        Self { brick, dims: bd, ranges, resident }
    }

    pub fn count(&self) -> usize {
        self.ranges.len()
    }

    /// Which bricks the instances need (all when `sparse` is off or `all` is set: a volume that
    /// colours another is read everywhere).
    pub fn needed(&self, needs: &[InstanceNeed], sparse: bool, all: bool) -> Vec<bool> {
        if !sparse || all {
            return vec![true; self.count()];
        }
        let mut need: Vec<bool> = self.ranges.par_iter().map(|&r| needs.iter().any(|n| range_sigma(r, &n.lut, n.scale, n.offset, &n.levels) > 0.0)).collect();
        if needs.iter().any(|n| n.gradients) {
            let d = self.dims;
            let idx = |x: u32, y: u32, z: u32| (x + d[0] * (y + d[1] * z)) as usize;
            let core = need.clone();
            for z in 0..d[2] {
                for y in 0..d[1] {
                    for x in 0..d[0] {
                        if !core[idx(x, y, z)] {
                            continue;
                        }
                        for zz in z.saturating_sub(1)..=(z + 1).min(d[2] - 1) {
                            for yy in y.saturating_sub(1)..=(y + 1).min(d[1] - 1) {
                                for xx in x.saturating_sub(1)..=(x + 1).min(d[0] - 1) {
                                    need[idx(xx, yy, zz)] = true;
                                }
                            }
                        }
                    }
                }
            }
        }
        need
    }

    /// Whether every brick in `need` is resident (an edit can then be made in place).
    pub fn covers(&self, need: &[bool]) -> bool {
        need.iter().zip(&self.resident).all(|(&n, &r)| !n || r)
    }

    pub fn resident_count(&self) -> usize {
        self.resident.iter().filter(|&&r| r).count()
    }

    /// The page table: resident bricks numbered from `first_slot` in brick order; the others
    /// `PAGE_CONSTANT | f16(range min)` (inside the range: see [`BrickGrid::new`]).
    pub fn pages(&self, first_slot: u32) -> Vec<u32> {
        let mut slot = first_slot;
        self.resident
            .iter()
            .zip(&self.ranges)
            .map(|(&r, range)| {
                if r {
                    slot += 1;
                    slot - 1
                } else {
                    let v = if range[0].is_finite() { range[0] } else { 0.0 };
                    PAGE_CONSTANT | f32_to_f16(v) as u32
                }
            })
            .collect()
    }

    /// Brick `b`'s texels ((brick+1)³, x fastest; voxels past the volume's edge repeat the edge).
    pub fn brick_texels(&self, v: &Volume, map: &TexelMap, b: usize) -> Vec<u8> {
        let p = self.brick as usize + 1;
        let d = self.dims.map(|x| x as usize);
        let (bx, by, bz) = (b % d[0], (b / d[0]) % d[1], b / (d[0] * d[1]));
        let [nx, ny, nz] = v.dims.map(|x| x as usize);
        let s = self.brick as usize;
        let mut out = Vec::with_capacity(p * p * p * map.bpp() as usize);
        for z in 0..p {
            let vz = (bz * s + z).min(nz - 1);
            for y in 0..p {
                let vy = (by * s + y).min(ny - 1);
                let row = nx * (vy + ny * vz);
                for x in 0..p {
                    let vx = (bx * s + x).min(nx - 1);
                    map.push(&v.data, row + vx, &mut out);
                }
            }
        }
        out
    }
}

/// A brick pool: `slots` bricks of `p`³ texels laid out `grid` slots per axis.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct PoolLayout {
    pub p: u32,
    pub grid: [u32; 3],
}

impl PoolLayout {
    /// The smallest near-cubic grid of `slots` slots of `p`³ whose edge stays within `max3d`;
    /// `None` when they do not fit.
    pub fn plan(slots: u64, p: u32, max3d: u32) -> Option<Self> {
        let per = (max3d / p) as u64;
        if per == 0 {
            return None;
        }
        if slots == 0 {
            return Some(Self { p, grid: [1, 1, 1] });
        }
        let side = ((slots as f64).cbrt().ceil() as u64).clamp(1, per);
        let gx = side.min(slots);
        let gy = slots.div_ceil(gx).min(side);
        let gz = slots.div_ceil(gx * gy);
        if gz > per {
            return None;
        }
        Some(Self { p, grid: [gx as u32, gy as u32, gz as u32] })
    }
    /// Texture size in texels.
    pub fn size(&self) -> [u32; 3] {
        self.grid.map(|g| g * self.p)
    }
    pub fn texels(&self) -> u64 {
        self.size().iter().map(|&x| x as u64).product()
    }
    /// Slot `s`'s first texel.
    pub fn origin(&self, s: u32) -> [u32; 3] {
        let g = self.grid;
        [(s % g[0]) * self.p, ((s / g[0]) % g[1]) * self.p, (s / (g[0] * g[1])) * self.p]
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn ramp(n: u32) -> Volume {
        let mut d = Vec::new();
        for z in 0..n {
            for y in 0..n {
                for x in 0..n {
                    d.push((x * 3 + y * 5 + z * 7) as f32 % 17.0);
                }
            }
        }
        Volume::new("ramp", [n; 3], vrt_core::VoxelData::F32(d), glam::Vec3::ZERO, glam::Mat3::IDENTITY, "test")
    }

    /// The separable macrocell ranges equal a brute-force scan of each cell's apron window.
    #[test]
    fn macrocell_ranges_match_brute_force() {
        let v = ramp(21);
        let map = TexelMap::stored(&v, vrt_core::precision::texels(&v, Precision::Auto));
        let (mc, r) = macrocell_texel_ranges(&v, &map, 8);
        assert_eq!(mc, [3, 3, 3]);
        for cz in 0..3u32 {
            for cy in 0..3u32 {
                for cx in 0..3u32 {
                    let w = |c: u32| (c * 8).saturating_sub(1)..=((c + 1) * 8).min(20);
                    let (mut lo, mut hi) = (f32::INFINITY, f32::NEG_INFINITY);
                    for z in w(cz) {
                        for y in w(cy) {
                            for x in w(cx) {
                                let t = map.texel(&v.data, (x + 21 * (y + 21 * z)) as usize);
                                lo = lo.min(t);
                                hi = hi.max(t);
                            }
                        }
                    }
                    assert_eq!(r[(cx + 3 * (cy + 3 * cz)) as usize], [lo, hi], "cell {cx},{cy},{cz}");
                }
            }
        }
    }

    /// Pools stay within the texture edge and hold every slot; slots do not overlap.
    #[test]
    fn pool_layout_fits() {
        for (slots, p, max) in [(1u64, 17u32, 2048u32), (7, 17, 40), (1000, 65, 2048), (262_144, 65, 16384), (5, 17, 34)] {
            let l = PoolLayout::plan(slots, p, max).unwrap();
            assert!(l.grid.iter().map(|&g| g as u64).product::<u64>() >= slots);
            assert!(l.size().iter().all(|&s| s <= max), "{l:?}");
            let o: std::collections::HashSet<_> = (0..slots as u32).map(|s| l.origin(s)).collect();
            assert_eq!(o.len(), slots as usize);
        }
        assert!(PoolLayout::plan(9, 17, 34).is_none(), "2x2x2 slots of 17 fit in 34, nine do not");
    }

    /// Residency: a brick is kept only where a transfer function sees extinction or a level
    /// lies in its range; non-resident pages carry a value inside the brick's range.
    #[test]
    fn residency_and_pages() {
        let ranges = vec![[0.0, 0.1], [0.5, 0.9], [0.2, 0.3]];
        let g = BrickGrid { brick: 8, dims: [3, 1, 1], ranges, resident: vec![true; 3] };
        let mut lut = vec![[1.0, 1.0, 1.0, 0.0]; 11];
        lut[7] = [1.0, 1.0, 1.0, 2.0]; // extinction only around texel 0.7
        let need = InstanceNeed { lut: lut.clone(), scale: 1.0, offset: 0.0, levels: vec![], gradients: false };
        assert_eq!(g.needed(&[need], true, false), vec![false, true, false]);
        let iso = InstanceNeed { lut, scale: 1.0, offset: 0.0, levels: vec![0.25], gradients: true };
        assert_eq!(g.needed(&[iso], true, false), vec![true, true, true], "level in brick 2, dilated to its neighbour");
        let g = BrickGrid { resident: vec![false, true, false], ..g };
        let p = g.pages(5);
        assert_eq!(p[1], 5);
        assert_eq!(p[0], PAGE_CONSTANT | f32_to_f16(0.0) as u32);
        assert!((f16_to_f32((p[2] & 0xffff) as u16) - 0.2).abs() < 1e-3);
    }

    /// Texel values that are no f16 (8-bit 3/255, a narrow 32-bit range): the grid's ranges hold
    /// the page constant that stands for a brick left off, so residency is decided on it.
    #[test]
    fn page_constants_lie_in_the_ranges_residency_sees() {
        let third = 3.0 / 255.0;
        let narrow = [0.300_000_1, 0.300_000_2];
        assert_ne!(f16_to_f32(f32_to_f16(third)), third);
        let mc = [[third, third], narrow];
        let g = BrickGrid::new([16, 8, 8], 8, 8, [2, 1, 1], &mc);
        let g = BrickGrid { resident: vec![false, false], ..g };
        for (b, page) in g.pages(0).into_iter().enumerate() {
            let c = f16_to_f32((page & 0xffff) as u16);
            let [lo, hi] = g.ranges[b];
            assert!(page & PAGE_CONSTANT != 0 && lo <= c && c <= hi, "brick {b}: constant {c} outside [{lo}, {hi}]");
            assert!(lo <= mc[b][0] && hi >= mc[b][1], "brick {b}: the range still holds its texels");
        }
        // A level between a texel and its f16 constant keeps the brick resident.
        let between = 0.5 * (third + f16_to_f32(f32_to_f16(third)));
        let need = InstanceNeed { lut: vec![[0.0; 4]; 11], scale: 1.0, offset: 0.0, levels: vec![between], gradients: false };
        assert_eq!(g.needed(&[need], true, false), vec![true, false]);
    }
}

/// Budgets of streamed storage (`--gpu-memory`, `--host-cache`).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct StreamOptions {
    /// Bytes of brick pool per streamed volume (its slots: this over one brick's bytes).
    pub gpu_bytes: u64,
    /// Bytes of decoded bricks kept on the host.
    pub host_bytes: u64,
    /// Most bricks uploaded between two frames.
    pub uploads_per_frame: u32,
    /// Added to the level a brick's screen-space voxel footprint asks for (log2; > 0 coarser).
    pub lod_bias: f32,
    /// Loader threads.
    pub threads: u32,
}

impl Default for StreamOptions {
    fn default() -> Self {
        Self { gpu_bytes: 2 << 30, host_bytes: 1 << 30, uploads_per_frame: 512, lod_bias: 0.0, threads: 2 }
    }
}
