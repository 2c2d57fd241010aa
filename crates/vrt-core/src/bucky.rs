//! A synthetic C60 "bucky ball" density computed from the truncated-icosahedron geometry.

use glam::{Mat3, Vec3};

use crate::{Volume, VoxelData};

/// The golden ratio.
const PHI: f32 = 1.618_034;

/// The 60 vertices of a truncated icosahedron with edge length 2: the even permutations of
/// (0, ±1, ±3φ), (±1, ±(2+φ), ±2φ) and (±φ, ±2, ±(2φ+1)).
pub fn c60_atoms() -> Vec<Vec3> {
    let base = [[0.0, 1.0, 3.0 * PHI], [1.0, 2.0 + PHI, 2.0 * PHI], [PHI, 2.0, 2.0 * PHI + 1.0]];
    let mut out = Vec::with_capacity(60);
    for b in base {
        // Even (cyclic) permutations of the coordinates.
        for r in 0..3 {
            let p = [b[r % 3], b[(r + 1) % 3], b[(r + 2) % 3]];
            for s in 0..8 {
                let sign = |k: usize| if s >> k & 1 == 1 { -1.0 } else { 1.0 };
                let q = Vec3::new(p[0] * sign(0), p[1] * sign(1), p[2] * sign(2));
                if !out.iter().any(|o: &Vec3| o.distance_squared(q) < 1e-6) {
                    out.push(q);
                }
            }
        }
    }
    out
}

/// The 90 bonds (pairs of atoms at the edge length 2).
pub fn c60_bonds(atoms: &[Vec3]) -> Vec<(usize, usize)> {
    let mut b = Vec::new();
    for i in 0..atoms.len() {
        for j in i + 1..atoms.len() {
            if (atoms[i].distance(atoms[j]) - 2.0).abs() < 1e-3 {
                b.push((i, j));
            }
        }
    }
    b
}

/// An `n^3` u8 density of C60: Gaussian atoms plus weaker Gaussian bonds, filling the unit
/// world cube `[-0.5, 0.5]^3` centred at the origin (the thesis's volume box).
pub fn bucky_ball(n: u32) -> Volume {
    let atoms = c60_atoms();
    let bonds = c60_bonds(&atoms);
    let half = 6.0f32; // grid half-width in molecule units (circumradius is 4.956)
    let sa = 0.55f32; // atom sigma
    let sb = 0.35f32; // bond sigma
    let n_us = n as usize;
    let mut data = vec![0u8; n_us * n_us * n_us];
    let step = 2.0 * half / n as f32;
    for z in 0..n_us {
        for y in 0..n_us {
            for x in 0..n_us {
                let p = Vec3::new(x as f32 + 0.5, y as f32 + 0.5, z as f32 + 0.5) * step - Vec3::splat(half);
                let mut d = 0.0f32;
                for a in &atoms {
                    d += (-(p.distance_squared(*a)) / (2.0 * sa * sa)).exp();
                }
                for &(i, j) in &bonds {
                    let (a, b) = (atoms[i], atoms[j]);
                    let ab = b - a;
                    let t = ((p - a).dot(ab) / ab.length_squared()).clamp(0.0, 1.0);
                    let q = a + ab * t;
                    d += 0.6 * (-(p.distance_squared(q)) / (2.0 * sb * sb)).exp();
                }
                data[x + n_us * (y + n_us * z)] = (d.min(1.0) * 255.0).round() as u8;
            }
        }
    }
    let voxel = 1.0 / n as f32;
    let origin = Vec3::splat(-0.5 + 0.5 * voxel);
    Volume::new(format!("bucky{n}"), [n, n, n], VoxelData::U8(data), origin, Mat3::from_diagonal(Vec3::splat(voxel)), "synthetic C60 density (u8)")
        .with_file_format(crate::VolumeFileFormat::Synthetic)
}
