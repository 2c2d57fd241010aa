//! Deterministic synthetic data for benchmarks: a protein-like density of Gaussian "atoms" on a
//! chain, and a parametric torus mesh of any triangle count.

use glam::{Mat3, Vec3};

use crate::{Material, Mesh, Volume, VoxelData};

/// Tiny deterministic PRNG (SplitMix64) so the data are the same on every machine.
struct SplitMix(u64);

impl SplitMix {
    fn next(&mut self) -> f32 {
        self.0 = self.0.wrapping_add(0x9e37_79b9_7f4a_7c15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
        ((z ^ (z >> 31)) >> 40) as f32 / (1u64 << 24) as f32
    }
    fn unit(&mut self) -> Vec3 {
        loop {
            let v = Vec3::new(self.next(), self.next(), self.next()) * 2.0 - 1.0;
            let l = v.length_squared();
            if l > 1e-4 && l <= 1.0 {
                return v / l.sqrt();
            }
        }
    }
}

/// The atoms' centres (voxel units) and sigma of [`gaussian_atoms`].
fn atom_chain(n: u32, atoms: u32, seed: u64) -> (Vec<Vec3>, f32) {
    let mut rng = SplitMix(seed);
    let nf = n as f32;
    let sigma = 2.5 * nf / 512.0;
    let bond = 2.4 * sigma;
    let centre = Vec3::splat(nf * 0.5);
    let radius = 0.4 * nf;
    let mut pos = centre;
    let mut dir = rng.unit();
    let mut centres = Vec::with_capacity(atoms as usize);
    for _ in 0..atoms {
        // Persistent random walk, pulled back inside the ball.
        dir = (dir * 0.6 + rng.unit() * 0.8).normalize();
        let mut next = pos + dir * bond;
        if next.distance(centre) > radius {
            dir = (centre - pos).normalize();
            next = pos + dir * bond;
        }
        pos = next;
        centres.push(pos);
    }
    (centres, sigma)
}

/// An `n^3` f32 density: `atoms` Gaussians (sigma 2.5 voxels at n = 512, scaled with n) on a
/// self-avoiding-ish random-walk chain with 1.5-sigma bond steps, confined to a ball of radius
/// 0.4 n, like a folded protein in a cryo-EM box. Unit world cube `[-0.5, 0.5]^3`.
pub fn gaussian_atoms(n: u32, atoms: u32, seed: u64) -> Volume {
    let (centres, sigma) = atom_chain(n, atoms, seed);
    let nu = n as usize;
    let mut data = vec![0f32; nu * nu * nu];
    let cut = (3.0 * sigma).ceil() as i32;
    let inv2s2 = 1.0 / (2.0 * sigma * sigma);
    for c in &centres {
        let ci = c.floor().as_ivec3();
        for dz in -cut..=cut {
            let z = ci.z + dz;
            if z < 0 || z >= n as i32 {
                continue;
            }
            for dy in -cut..=cut {
                let y = ci.y + dy;
                if y < 0 || y >= n as i32 {
                    continue;
                }
                for dx in -cut..=cut {
                    let x = ci.x + dx;
                    if x < 0 || x >= n as i32 {
                        continue;
                    }
                    let p = Vec3::new(x as f32 + 0.5, y as f32 + 0.5, z as f32 + 0.5);
                    let w = (-(p.distance_squared(*c)) * inv2s2).exp();
                    data[x as usize + nu * (y as usize + nu * z as usize)] += w;
                }
            }
        }
    }
    let voxel = 1.0 / n as f32;
    Volume::new(
        format!("atoms{n}"),
        [n, n, n],
        VoxelData::F32(data),
        Vec3::splat(-0.5 + 0.5 * voxel),
        Mat3::from_diagonal(Vec3::splat(voxel)),
        format!("synthetic density: {atoms} Gaussian atoms on a chain (seed {seed})"),
    )
    .with_file_format(crate::VolumeFileFormat::Synthetic)
}

/// [`gaussian_atoms`] as u8 (`min(255, round(200 * density))`: an atom's peak is 200), built
/// in parallel plane by plane without an f32 copy of the grid: for the 1024³-4096³ benchmark
/// maps (a 2048³ one is 8 GiB). The atoms' sigma scales with n as there, so every n shows the
/// same structure at its resolution (sparser in bricks as n grows: `vrt bench` reports the
/// share of resident bricks).
pub fn gaussian_atoms_u8(n: u32, atoms: u32, seed: u64) -> Volume {
    use rayon::prelude::*;
    let (mut centres, sigma) = atom_chain(n, atoms, seed);
    centres.sort_by(|a, b| a.z.total_cmp(&b.z));
    let nu = n as usize;
    let cut = (3.0 * sigma).ceil();
    let inv2s2 = 1.0 / (2.0 * sigma * sigma);
    let mut data = vec![0u8; nu * nu * nu];
    data.par_chunks_mut(nu * nu).enumerate().for_each_init(
        || vec![0f32; nu * nu],
        |acc, (z, out)| {
            let pz = z as f32 + 0.5;
            let first = centres.partition_point(|c| c.z < pz - cut - 1.0);
            let mut any = false;
            for c in centres[first..].iter().take_while(|c| c.z <= pz + cut + 1.0) {
                let dz2 = (pz - c.z) * (pz - c.z);
                let (x0, x1) = (((c.x - cut).floor().max(0.0)) as usize, ((c.x + cut).ceil() as usize).min(nu - 1));
                let (y0, y1) = (((c.y - cut).floor().max(0.0)) as usize, ((c.y + cut).ceil() as usize).min(nu - 1));
                for y in y0..=y1 {
                    let dy = y as f32 + 0.5 - c.y;
                    for x in x0..=x1 {
                        let dx = x as f32 + 0.5 - c.x;
                        acc[x + nu * y] += (-(dx * dx + dy * dy + dz2) * inv2s2).exp();
                    }
                }
                any = true;
            }
            if any {
                for (o, a) in out.iter_mut().zip(acc.iter_mut()) {
                    *o = (200.0 * *a).round().min(255.0) as u8;
                    *a = 0.0;
                }
            }
        },
    );
    let voxel = 1.0 / n as f32;
    Volume::new(
        format!("atoms{n}_u8"),
        [n, n, n],
        VoxelData::U8(data),
        Vec3::splat(-0.5 + 0.5 * voxel),
        Mat3::from_diagonal(Vec3::splat(voxel)),
        format!("synthetic density (u8, peak 200): {atoms} Gaussian atoms on a chain (seed {seed})"),
    )
    .with_file_format(crate::VolumeFileFormat::Synthetic)
}

/// A torus (major radius `r_major`, minor `r_minor`, in the xz plane) of `2 * seg_u * seg_v`
/// triangles.
pub fn torus(r_major: f32, r_minor: f32, seg_u: u32, seg_v: u32, material: Material) -> Mesh {
    let mut p = Vec::with_capacity((seg_u * seg_v) as usize);
    for i in 0..seg_u {
        let a = i as f32 / seg_u as f32 * std::f32::consts::TAU;
        for j in 0..seg_v {
            let b = j as f32 / seg_v as f32 * std::f32::consts::TAU;
            let r = r_major + r_minor * b.cos();
            p.push(Vec3::new(r * a.cos(), r_minor * b.sin(), r * a.sin()));
        }
    }
    let mut idx = Vec::with_capacity((2 * seg_u * seg_v) as usize);
    for i in 0..seg_u {
        for j in 0..seg_v {
            let a = i * seg_v + j;
            let b = ((i + 1) % seg_u) * seg_v + j;
            let c = ((i + 1) % seg_u) * seg_v + (j + 1) % seg_v;
            let d = i * seg_v + (j + 1) % seg_v;
            idx.push([a, b, c]);
            idx.push([a, c, d]);
        }
    }
    Mesh::from_triangles("torus", p, idx, material)
}

/// A protein-like synthetic molecule of `atoms` heavy atoms: chains of 1,000 atoms each
/// (`A`, `B`, ...) walking in 1.5 Å steps inside a ball of protein density (one atom per
/// 12 Å^3), each atom bonded to the previous one of its chain; elements C/N/O/S in protein
/// proportions (62/17/20/1 %). For benchmarks (`vrt bench`'s molecule rows).
pub fn protein_like_molecule(atoms: u32, seed: u64) -> crate::Molecule {
    use crate::molecule::{Atom, Element};
    let mut rng = SplitMix(seed);
    let radius = (atoms as f32 * 12.0 * 3.0 / (4.0 * std::f32::consts::PI)).cbrt();
    let mut out = Vec::with_capacity(atoms as usize);
    let mut bonds = Vec::with_capacity(atoms as usize);
    let mut p = Vec3::ZERO;
    let mut dir = rng.unit();
    for i in 0..atoms {
        let chain_pos = i % 1000;
        if chain_pos == 0 {
            p = rng.unit() * radius * 0.8 * rng.next().cbrt();
        } else {
            // A persistent random walk, turned back inside the ball.
            dir = (dir * 0.6 + rng.unit() * 0.8).normalize_or(Vec3::X);
            let next = p + dir * 1.5;
            if next.length() > radius {
                dir = (-p.normalize_or(Vec3::X) + rng.unit() * 0.3).normalize_or(Vec3::X);
            }
            p += dir * 1.5;
            bonds.push([i - 1, i]);
        }
        let r = rng.next();
        let element = if r < 0.62 {
            Element::C
        } else if r < 0.79 {
            Element::N
        } else if r < 0.99 {
            Element::O
        } else {
            Element::S
        };
        let mut a = Atom::new(p, element);
        a.chain = chain_name(i / 1000);
        a.residue_seq = (chain_pos / 8) as i32 + 1;
        a.residue_name = "ALA".into();
        out.push(a);
    }
    crate::Molecule::from_atoms("protein_like", out, bonds)
}

/// `A`..`Z`, then `AA`, `AB`, ...
fn chain_name(i: u32) -> String {
    let letters = |k: u32| char::from(b'A' + (k % 26) as u8);
    if i < 26 {
        letters(i).to_string()
    } else {
        format!("{}{}", letters(i / 26 - 1), letters(i))
    }
}

/// `copies` copies of `one` side by side, copy k shifted by `k * shift` with its chain ids
/// suffixed by k (secondary-structure ranges follow): a large real structure made from a small
/// one, for benches and build-time tests (e.g. 5 x 4UPY = 60k atoms).
pub fn tiled_molecule(one: &crate::Molecule, copies: u32, shift: glam::Vec3) -> crate::Molecule {
    let (mut atoms, mut ranges) = (Vec::new(), Vec::new());
    for k in 0..copies {
        let d = shift * k as f32;
        atoms.extend(one.atoms.iter().cloned().map(|mut a| {
            a.position += d;
            a.chain = format!("{}{k}", a.chain);
            a
        }));
        ranges.extend(one.secondary.iter().cloned().map(|mut r| {
            r.chain = format!("{}{k}", r.chain);
            r
        }));
    }
    let mut m = crate::Molecule::from_atoms(&format!("{copies}x{}", one.name), atoms, Vec::new());
    m.secondary = ranges;
    m
}
