//! Empty-space skipping of a volume streamed from its file's levels, refined as level-0 bricks
//! arrive. The rule: a file's coarse levels are means of the finer ones and bound their values
//! only loosely, so a level-0 macrocell starts at the bound its coarsest level gives
//! ([`super::bounds`]: the whole texel range [0, 1] under any coarse mean a transfer function
//! could show, and for float data everywhere), and keeps it until every level-0 brick under its
//! window (its voxels and the one-voxel apron) has been read; it then holds the exact texel range
//! of those voxels, the range the CPU computes for a volume in memory
//! (`bricks::macrocell_texel_ranges`), and is classified like one. A region that holds data is
//! therefore never skipped before its data is seen; once seen, it is skipped exactly where the
//! fully resident volume is. Pure Rust, unit-tested.

use vrt_core::precision::Texels;
use vrt_core::pyramid::decode_texel;

use crate::jobs::MACROCELL;

pub struct Tightener {
    dims: [u32; 3],
    brick: u32,
    bricks: [u32; 3],
    mc_dims: [u32; 3],
    initial: Vec<[f32; 2]>,
    /// Union of the texel ranges seen so far under each macrocell.
    seen_range: Vec<[f32; 2]>,
    /// Level-0 bricks under each macrocell's window not read yet.
    pending: Vec<u32>,
    seen: Vec<bool>,
}

/// Macrocells whose window (`c*M - 1 ..= (c+1)*M`, clamped to `n`) holds voxel `i`.
fn cells_of(i: u32, ncell: u32) -> std::ops::RangeInclusive<u32> {
    i.saturating_sub(1) / MACROCELL..=((i + 1) / MACROCELL).min(ncell - 1)
}

impl Tightener {
    /// Level 0 of `dims` voxels in bricks of `brick`, each macrocell at its `initial` range until
    /// it is exact.
    pub fn new(dims: [u32; 3], brick: u32, initial: Vec<[f32; 2]>) -> Self {
        let mc_dims = dims.map(|n| n.div_ceil(MACROCELL));
        let bricks = dims.map(|n| n.div_ceil(brick));
        let n = mc_dims.iter().map(|&x| x as usize).product();
        let mut pending = vec![0u32; n];
        // Bricks under cell c along an axis: those holding voxels c*M - 1 ..= (c+1)*M.
        let span = |c: u32, k: usize| {
            let lo = (c * MACROCELL).saturating_sub(1);
            let hi = ((c + 1) * MACROCELL).min(dims[k] - 1);
            hi / brick - lo / brick + 1
        };
        for z in 0..mc_dims[2] {
            for y in 0..mc_dims[1] {
                for x in 0..mc_dims[0] {
                    pending[(x + mc_dims[0] * (y + mc_dims[1] * z)) as usize] = span(x, 0) * span(y, 1) * span(z, 2);
                }
            }
        }
        let count = bricks.iter().map(|&x| x as usize).product();
        assert_eq!(initial.len(), n, "one initial range per macrocell");
        Self { dims, brick, bricks, mc_dims, initial, seen_range: vec![[f32::INFINITY, f32::NEG_INFINITY]; n], pending, seen: vec![false; count] }
    }

    /// Whether level-0 brick `index` was read.
    pub fn seen(&self, index: u32) -> bool {
        self.seen.get(index as usize).copied().unwrap_or(false)
    }

    pub fn mc_dims(&self) -> [u32; 3] {
        self.mc_dims
    }

    /// The range of macrocell `i` now: exact once every brick under it was read, else its
    /// initial bound.
    pub fn range(&self, i: usize) -> [f32; 2] {
        if self.pending[i] == 0 {
            self.seen_range[i]
        } else {
            self.initial[i]
        }
    }

    /// Every macrocell's range now.
    pub fn ranges(&self) -> Vec<[f32; 2]> {
        (0..self.pending.len()).map(|i| self.range(i)).collect()
    }

    /// Level-0 brick `index` was read: `texels` is its (brick+1)³ texels with the apron (format
    /// `format`). Folds its voxels into the macrocells over them; returns the macrocells that
    /// became exact (each once; a brick read again changes nothing).
    pub fn add(&mut self, index: u32, texels: &[u8], format: Texels) -> Vec<u32> {
        let Some(seen) = self.seen.get_mut(index as usize) else { return Vec::new() };
        if *seen {
            return Vec::new();
        }
        *seen = true;
        let bd = self.bricks;
        let b = [index % bd[0], (index / bd[0]) % bd[1], index / (bd[0] * bd[1])];
        let (s, p) = (self.brick, self.brick + 1);
        let lo = b.map(|x| x * s);
        let hi: [u32; 3] = std::array::from_fn(|k| ((b[k] + 1) * s).min(self.dims[k]));
        let m = self.mc_dims;
        for z in lo[2]..hi[2] {
            for y in lo[1]..hi[1] {
                let row = ((y - lo[1]) + p * (z - lo[2])) * p;
                for x in lo[0]..hi[0] {
                    let t = decode_texel(format, texels, (row + x - lo[0]) as usize);
                    for cz in cells_of(z, m[2]) {
                        for cy in cells_of(y, m[1]) {
                            for cx in cells_of(x, m[0]) {
                                let r = &mut self.seen_range[(cx + m[0] * (cy + m[1] * cz)) as usize];
                                r[0] = r[0].min(t);
                                r[1] = r[1].max(t);
                            }
                        }
                    }
                }
            }
        }
        let mut exact = Vec::new();
        let (c0, c1) = (lo.map(|v| *cells_of(v, 1 << 30).start()), std::array::from_fn::<u32, 3, _>(|k| *cells_of(hi[k] - 1, m[k]).end()));
        for cz in c0[2]..=c1[2] {
            for cy in c0[1]..=c1[1] {
                for cx in c0[0]..=c1[0] {
                    let i = (cx + m[0] * (cy + m[1] * cz)) as usize;
                    self.pending[i] -= 1;
                    if self.pending[i] == 0 {
                        exact.push(i as u32);
                    }
                }
            }
        }
        exact
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use vrt_core::precision::f32_to_f16;

    /// A 24x16x8 level 0 in bricks of 8 (3x2x1): every macrocell stays [0, 1] until all the bricks
    /// under its apron were read, then equals the range of its window's voxels (closed form for
    /// the field x + 100 y); each becomes exact once.
    #[test]
    fn macrocells_tighten_when_their_bricks_arrive() {
        let dims = [24u32, 16, 8];
        let field = |x: u32, y: u32, _z: u32| (x + 100 * y) as f32 / 2000.0;
        let brick = |b: [u32; 3]| -> Vec<u8> {
            let mut out = Vec::new();
            for z in 0..9 {
                for y in 0..9 {
                    for x in 0..9 {
                        let v = [(b[0] * 8 + x).min(23), (b[1] * 8 + y).min(15), (b[2] * 8 + z).min(7)];
                        out.extend_from_slice(&f32_to_f16(field(v[0], v[1], v[2])).to_le_bytes());
                    }
                }
            }
            out
        };
        let mut t = Tightener::new(dims, 8, vec![[0.0, 1.0]; 6]);
        assert_eq!(t.mc_dims(), [3, 2, 1]);
        assert!(t.ranges().iter().all(|r| *r == [0.0, 1.0]), "nothing read: the initial bound");
        // Brick 0 alone: cell 0 still needs brick 1 (its apron x = 8) and brick 3 (y = 8).
        assert!(t.add(0, &brick([0, 0, 0]), Texels::Half).is_empty());
        assert_eq!(t.add(1, &brick([1, 0, 0]), Texels::Half), Vec::<u32>::new());
        assert_eq!(t.add(3, &brick([0, 1, 0]), Texels::Half), Vec::<u32>::new());
        let done = t.add(4, &brick([1, 1, 0]), Texels::Half);
        assert_eq!(done, vec![0, 3], "cells (0,0) and (0,1): bricks 0, 1, 3, 4 are all they need");
        assert!(t.add(4, &brick([1, 1, 0]), Texels::Half).is_empty(), "a brick read again changes nothing");
        let q = |x: u32, y: u32| vrt_core::precision::f16_to_f32(f32_to_f16(field(x, y, 0)));
        assert_eq!(t.range(0), [q(0, 0), q(8, 8)], "cell (0,0): voxels 0..=8 on x and y");
        assert_eq!(t.range(3), [q(0, 7), q(8, 15)], "cell (0,1): x 0..=8, y 7..=15");
        assert_eq!(t.range(1), [0.0, 1.0], "cell (1,0) needs brick 2 (x = 16)");
        for (i, b) in [(2u32, [2u32, 0, 0]), (5, [2, 1, 0])] {
            t.add(i, &brick(b), Texels::Half);
        }
        assert_eq!(t.range(1), [q(7, 0), q(16, 8)]);
        assert_eq!(t.range(5), [q(15, 7), q(23, 15)]);
    }
}
