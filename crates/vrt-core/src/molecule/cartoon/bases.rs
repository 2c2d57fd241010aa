//! Base slabs of nucleic-acid cartoons: for every drawn nucleotide, a flat box in the plane of
//! its base ring, from the sugar's C1' out to the far edge of the ring (as NGL, ChimeraX and
//! VMD's NewCartoon draw them), so base pairing and stacking read at a glance.
//!
//! The slab's plane is the ring's (through the ring atoms' centroid, its normal the average
//! of their pairwise cross products); its long axis u runs from C1' (projected into that plane)
//! through the centroid; it reaches from C1' to the farthest ring atom along u plus
//! [`SLAB_MARGIN`], is as wide as the ring across u plus the margin on each side, and
//! [`SLAB_HALF_THICKNESS`] thick on each side of the plane.

use glam::Vec3;

use super::super::backbone::{Polymer, Residue};
use super::super::Molecule;

/// Half thickness of a slab (Å).
pub const SLAB_HALF_THICKNESS: f32 = 0.3;
/// How far a slab reaches past the outermost ring atoms (Å).
pub const SLAB_MARGIN: f32 = 0.4;

/// Ring atoms of purines and pyrimidines (their union: a residue uses the ones it has).
const RING: [&str; 9] = ["N1", "C2", "N3", "C4", "C5", "C6", "N7", "C8", "N9"];

/// One slab: its corner at C1', long axis (length included), width axis (full width) and
/// normal (unit), with the residue it belongs to.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Slab {
    /// Centre of the slab's face-mid rectangle at the C1' end.
    pub start: Vec3,
    pub along: Vec3,
    pub across: Vec3,
    pub normal: Vec3,
    pub residue: u32,
}

impl Slab {
    /// Length from C1' to the far end (Å).
    pub fn length(&self) -> f32 {
        self.along.length()
    }
    pub fn width(&self) -> f32 {
        self.across.length()
    }
}

/// The slab of residue `k` of `res`, when it is a nucleotide with C1' and at least three ring
/// atoms (a base with missing atoms gets none).
pub fn slab(m: &Molecule, res: &[Residue], k: usize) -> Option<Slab> {
    let r = &res[k];
    if r.kind != Polymer::Nucleic {
        return None;
    }
    let atoms = &m.atoms[r.first as usize..r.end as usize];
    let c1 = atoms.iter().find(|a| a.name == "C1'" || a.name == "C1*")?.position;
    let ring: Vec<Vec3> = atoms.iter().filter(|a| RING.contains(&a.name.as_str()) && a.position.is_finite()).map(|a| a.position).collect();
    if ring.len() < 3 || !c1.is_finite() {
        return None;
    }
    let centroid = ring.iter().copied().sum::<Vec3>() / ring.len() as f32;
    // The ring's plane: the pairwise cross products of the atoms' offsets from the centroid,
    // each turned to agree with the largest, summed (an average normal of the ring).
    let d: Vec<Vec3> = ring.iter().map(|p| *p - centroid).collect();
    let crosses: Vec<Vec3> = (0..d.len()).flat_map(|i| (i + 1..d.len()).map(move |j| (i, j))).map(|(i, j)| d[i].cross(d[j])).collect();
    let big = crosses.iter().copied().max_by(|a, b| a.length_squared().total_cmp(&b.length_squared()))?;
    let n = crosses.iter().map(|c| if c.dot(big) < 0.0 { -*c } else { *c }).sum::<Vec3>().try_normalize()?;
    // C1' projected into the plane; the long axis from there through the centroid.
    let c1 = c1 - (c1 - centroid).dot(n) * n;
    let u = (centroid - c1).try_normalize()?;
    let v = n.cross(u);
    let len = ring.iter().map(|p| (*p - c1).dot(u)).fold(0.0f32, f32::max) + SLAB_MARGIN;
    let (lo, hi) = ring.iter().fold((0.0f32, 0.0f32), |(lo, hi), p| {
        let y = (*p - c1).dot(v);
        (lo.min(y), hi.max(y))
    });
    let (lo, hi) = (lo - SLAB_MARGIN, hi + SLAB_MARGIN);
    Some(Slab { start: c1 + v * (0.5 * (lo + hi)), along: u * len, across: v * (hi - lo), normal: n, residue: k as u32 })
}

/// Appends the box of `s` (24 vertices with flat normals, 12 triangles facing outwards) to the
/// given vertex and index lists, recording the residue of each triangle.
pub fn push_box(s: &Slab, positions: &mut Vec<Vec3>, normals: &mut Vec<Vec3>, indices: &mut Vec<[u32; 3]>, residue: &mut Vec<u32>) {
    let t = s.normal * SLAB_HALF_THICKNESS;
    let half_w = s.across * 0.5;
    let centre = s.start + s.along * 0.5;
    // Each face: its outward normal and its two in-face half axes (ordered so a x b = normal).
    let ul = s.along.normalize();
    let vl = s.across.normalize();
    let faces = [
        (s.normal, t, s.along * 0.5, half_w),
        (-s.normal, -t, half_w, s.along * 0.5),
        (ul, s.along * 0.5, half_w, t),
        (-ul, -s.along * 0.5, t, half_w),
        (vl, half_w, t, s.along * 0.5),
        (-vl, -half_w, s.along * 0.5, t),
    ];
    for (nrm, off, a, b) in faces {
        let base = positions.len() as u32;
        let c = centre + off;
        for (sa, sb) in [(-1.0, -1.0), (1.0, -1.0), (1.0, 1.0), (-1.0, 1.0)] {
            positions.push(c + a * sa + b * sb);
            normals.push(nrm);
        }
        // Wound so the geometric normal agrees with `nrm`.
        let (p0, p1, p2) = (positions[base as usize], positions[base as usize + 1], positions[base as usize + 2]);
        if (p1 - p0).cross(p2 - p0).dot(nrm) >= 0.0 {
            indices.push([base, base + 1, base + 2]);
            indices.push([base, base + 2, base + 3]);
        } else {
            indices.push([base, base + 2, base + 1]);
            indices.push([base, base + 3, base + 2]);
        }
        residue.push(s.residue);
        residue.push(s.residue);
    }
}
