//! The periodic box of a simulation: three box vectors from the origin (GROMACS convention, as
//! XTC and GRO store them), and its 12 edges as a thin triangle mesh for drawing.

use glam::Vec3;

use crate::{Material, Mesh};

/// A periodic (triclinic) box: the cell spanned by `vectors` from the origin, in Å.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct PeriodicBox {
    pub vectors: [Vec3; 3],
}

impl PeriodicBox {
    /// An orthorhombic box of edge lengths `l` (Å).
    pub fn orthorhombic(l: Vec3) -> PeriodicBox {
        PeriodicBox { vectors: [Vec3::new(l.x, 0.0, 0.0), Vec3::new(0.0, l.y, 0.0), Vec3::new(0.0, 0.0, l.z)] }
    }

    /// A box from edge lengths (Å) and the angles alpha (b, c), beta (a, c), gamma (a, b) in
    /// degrees, with a along x and b in the xy plane (the PDB `CRYST1` / CHARMM convention).
    /// `None` when the angles give no cell (non-finite or a flat cell).
    pub fn from_lengths_angles(a: f64, b: f64, c: f64, alpha: f64, beta: f64, gamma: f64) -> Option<PeriodicBox> {
        let (ca, cb, cg) = (alpha.to_radians().cos(), beta.to_radians().cos(), gamma.to_radians().cos());
        let sg = gamma.to_radians().sin();
        if sg.is_nan() || sg.abs() <= 1e-6 {
            return None;
        }
        let cx = c * cb;
        let cy = c * (ca - cb * cg) / sg;
        let cz2 = c * c - cx * cx - cy * cy;
        if cz2.is_nan() || cz2 < 0.0 || ![a, b, c].iter().all(|v| v.is_finite()) {
            return None;
        }
        let v = [Vec3::new(a as f32, 0.0, 0.0), Vec3::new((b * cg) as f32, (b * sg) as f32, 0.0), Vec3::new(cx as f32, cy as f32, cz2.sqrt() as f32)];
        Some(PeriodicBox { vectors: v })
    }

    /// Whether every vector is finite and the box has a volume.
    pub fn is_valid(&self) -> bool {
        let [a, b, c] = self.vectors;
        self.vectors.iter().all(|v| v.is_finite()) && a.cross(b).dot(c).abs() > 1e-6
    }

    /// Edge lengths |a|, |b|, |c| in Å.
    pub fn lengths(&self) -> Vec3 {
        Vec3::new(self.vectors[0].length(), self.vectors[1].length(), self.vectors[2].length())
    }

    /// The 12 edges of the cell, as (start, end) points.
    pub fn edges(&self) -> [(Vec3, Vec3); 12] {
        let [a, b, c] = self.vectors;
        let corner = |i: u32| a * (i & 1) as f32 + b * ((i >> 1) & 1) as f32 + c * ((i >> 2) & 1) as f32;
        let mut out = [(Vec3::ZERO, Vec3::ZERO); 12];
        let mut k = 0;
        for i in 0..8u32 {
            for bit in [1u32, 2, 4] {
                if i & bit == 0 {
                    out[k] = (corner(i), corner(i | bit));
                    k += 1;
                }
            }
        }
        out
    }

    /// The edges as square tubes of half-width `radius` (Å) in one colour: 12 x 8 triangles, a
    /// "line" that takes shadows and clipping as any mesh does.
    pub fn edge_mesh(&self, radius: f32, color: [f32; 3]) -> Mesh {
        let mut positions = Vec::with_capacity(12 * 8);
        let mut indices = Vec::with_capacity(12 * 8);
        for (p, q) in self.edges() {
            let d = (q - p).normalize_or_zero();
            let (u, v) = d.any_orthonormal_pair();
            // Extend each tube by its radius so the corners close.
            let (p, q) = (p - d * radius, q + d * radius);
            let base = positions.len() as u32;
            for end in [p, q] {
                for (su, sv) in [(1.0, 1.0), (-1.0, 1.0), (-1.0, -1.0), (1.0, -1.0)] {
                    positions.push(end + (u * su + v * sv) * radius);
                }
            }
            for s in 0..4u32 {
                let t = (s + 1) % 4;
                indices.push([base + s, base + t, base + 4 + t]);
                indices.push([base + s, base + 4 + t, base + 4 + s]);
            }
        }
        let material = Material { diffuse: color, ..Default::default() };
        Mesh::from_triangles("periodic box", positions, indices, material)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn lengths_angles_give_the_cell() {
        let b = PeriodicBox::from_lengths_angles(10.0, 20.0, 30.0, 90.0, 90.0, 90.0).unwrap();
        assert!((b.vectors[1] - Vec3::new(0.0, 20.0, 0.0)).length() < 1e-4);
        assert!((b.lengths() - Vec3::new(10.0, 20.0, 30.0)).length() < 1e-4);
        // A truncated octahedron's triclinic cell: every angle 70.53 or 109.47 degrees.
        let t = PeriodicBox::from_lengths_angles(50.0, 50.0, 50.0, 70.5288, 109.4712, 70.5288).unwrap();
        assert!((t.lengths() - Vec3::splat(50.0)).abs().max_element() < 1e-3);
        let cos_ab = t.vectors[0].normalize().dot(t.vectors[1].normalize());
        assert!((cos_ab - 70.5288f32.to_radians().cos()).abs() < 1e-4);
        assert!(PeriodicBox::from_lengths_angles(1.0, 1.0, 1.0, 90.0, 90.0, 0.0).is_none());
        assert_eq!(b.edges().len(), 12);
        assert!(b
            .edges()
            .iter()
            .all(|(p, q)| ((*q - *p).length() - 10.0).abs() < 1e-3 || ((*q - *p).length() - 20.0).abs() < 1e-3 || ((*q - *p).length() - 30.0).abs() < 1e-3));
    }
}
