//! Separable Gaussian smoothing and block means, row by row (one rayon task per output row of
//! voxels along x, so every inner loop runs over contiguous memory).

use rayon::prelude::*;

/// The Gaussian's sampled weights at offsets `-r..=r`, `r = ceil(4 sigma)`, normalised to sum 1.
pub fn gaussian_kernel(sigma: f32) -> Vec<f32> {
    let r = (4.0 * sigma).ceil().max(1.0) as i64;
    let s = sigma as f64;
    let w: Vec<f64> = (-r..=r).map(|i| (-(i * i) as f64 / (2.0 * s * s)).exp()).collect();
    let sum: f64 = w.iter().sum();
    w.iter().map(|x| (x / sum) as f32).collect()
}

/// Gaussian smoothing with per-axis sigma (voxels); edge voxels repeat past the border.
pub fn gaussian(src: &[f32], dims: [u32; 3], sigma: [f32; 3]) -> Vec<f32> {
    let mut cur = src.to_vec();
    let mut next = vec![0f32; src.len()];
    for (axis, &s) in sigma.iter().enumerate() {
        if dims[axis] > 1 {
            convolve_axis(&cur, &mut next, dims, axis, &gaussian_kernel(s));
            std::mem::swap(&mut cur, &mut next);
        }
    }
    cur
}

/// `dst = src` convolved along `axis` with `kernel` (odd length, centred), clamping indices.
fn convolve_axis(src: &[f32], dst: &mut [f32], dims: [u32; 3], axis: usize, kernel: &[f32]) {
    let [nx, ny, nz] = dims.map(|d| d as usize);
    let r = (kernel.len() / 2) as i64;
    dst.par_chunks_mut(nx).enumerate().for_each(|(row, out)| {
        let (y, z) = (row % ny, row / ny);
        out.fill(0.0);
        match axis {
            0 => {
                let line = &src[row * nx..row * nx + nx];
                for (x, o) in out.iter_mut().enumerate() {
                    let mut acc = 0f32;
                    for (k, w) in kernel.iter().enumerate() {
                        let xi = (x as i64 + k as i64 - r).clamp(0, nx as i64 - 1) as usize;
                        acc += w * line[xi];
                    }
                    *o = acc;
                }
            }
            _ => {
                for (k, w) in kernel.iter().enumerate() {
                    let (yy, zz) = if axis == 1 {
                        ((y as i64 + k as i64 - r).clamp(0, ny as i64 - 1) as usize, z)
                    } else {
                        (y, (z as i64 + k as i64 - r).clamp(0, nz as i64 - 1) as usize)
                    };
                    let start = nx * (yy + ny * zz);
                    for (o, s) in out.iter_mut().zip(&src[start..start + nx]) {
                        *o += w * s;
                    }
                }
            }
        }
    });
}

/// The mean of each `f`^3 block (sums in f64); the caller checks that every axis holds a block.
pub fn bin(src: &[f32], dims: [u32; 3], f: u32) -> Vec<f32> {
    let [nx, ny, _] = dims.map(|d| d as usize);
    let f = f as usize;
    let [ox, oy, oz] = dims.map(|d| d as usize / f);
    let mut out = vec![0f32; ox * oy * oz];
    let n = (f * f * f) as f64;
    out.par_chunks_mut(ox).enumerate().for_each(|(row, o)| {
        let (y, z) = (row % oy, row / oy);
        let mut acc = vec![0f64; ox];
        for dz in 0..f {
            for dy in 0..f {
                let start = nx * ((y * f + dy) + ny * (z * f + dz));
                for (x, a) in acc.iter_mut().enumerate() {
                    *a += src[start + x * f..start + x * f + f].iter().map(|&v| v as f64).sum::<f64>();
                }
            }
        }
        for (o, a) in o.iter_mut().zip(acc) {
            *o = (a / n) as f32;
        }
    });
    out
}
