//! The 3x3x3 median, one rayon task per output row.

use rayon::prelude::*;

/// Each voxel's median over its 3x3x3 neighbourhood, edge voxels repeated past the border
/// (NaN voxels sort last, by `f32::total_cmp`).
pub fn median3(src: &[f32], dims: [u32; 3]) -> Vec<f32> {
    let [nx, ny, nz] = dims.map(|d| d as i64);
    let mut out = vec![0f32; src.len()];
    out.par_chunks_mut(nx as usize).enumerate().for_each(|(row, o)| {
        let (y, z) = (row as i64 % ny, row as i64 / ny);
        let mut win = [0f32; 27];
        for (x, o) in o.iter_mut().enumerate() {
            let mut n = 0;
            for dz in -1..=1 {
                let zz = (z + dz).clamp(0, nz - 1);
                for dy in -1..=1 {
                    let yy = (y + dy).clamp(0, ny - 1);
                    let base = nx * (yy + ny * zz);
                    for dx in -1..=1 {
                        let xx = (x as i64 + dx).clamp(0, nx - 1);
                        win[n] = src[(base + xx) as usize];
                        n += 1;
                    }
                }
            }
            let (_, m, _) = win.select_nth_unstable_by(13, f32::total_cmp);
            *o = *m;
        }
    });
    out
}
