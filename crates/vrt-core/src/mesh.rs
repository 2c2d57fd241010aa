//! Triangle meshes with Phong materials.

use glam::{Vec2, Vec3};
use serde::{Deserialize, Serialize};

/// A Phong material. `opacity` < 1 makes the surface translucent.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct Material {
    pub diffuse: [f32; 3],
    #[serde(default = "default_specular")]
    pub specular: [f32; 3],
    #[serde(default = "default_shininess")]
    pub shininess: f32,
    #[serde(default = "default_opacity")]
    pub opacity: f32,
}

fn default_specular() -> [f32; 3] {
    [0.3, 0.3, 0.3]
}
fn default_shininess() -> f32 {
    32.0
}
fn default_opacity() -> f32 {
    1.0
}

impl Default for Material {
    fn default() -> Self {
        Self { diffuse: [0.8, 0.8, 0.8], specular: default_specular(), shininess: 32.0, opacity: 1.0 }
    }
}

impl Material {
    pub fn validate(&self) -> Result<(), MaterialError> {
        let all = self.diffuse.iter().chain(self.specular.iter()).chain([&self.shininess, &self.opacity]);
        if all.clone().any(|x| !x.is_finite()) {
            return Err(MaterialError::NotFinite(*self));
        }
        if !(0.0..=1.0).contains(&self.opacity) {
            return Err(MaterialError::Opacity(self.opacity));
        }
        if self.shininess < 0.0 {
            return Err(MaterialError::Shininess(self.shininess));
        }
        Ok(())
    }
}

/// What [`Material::validate`] found wrong.
#[derive(Clone, Copy, Debug, PartialEq, thiserror::Error)]
pub enum MaterialError {
    #[error("material {0:?} has a non-finite value")]
    NotFinite(Material),
    #[error("material opacity {0} outside [0, 1]")]
    Opacity(f32),
    #[error("material shininess {0} must be >= 0")]
    Shininess(f32),
}

/// What [`Mesh::validate`] found wrong.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum MeshError {
    #[error("triangle {triangle:?} indexes past the {vertices} vertices")]
    IndexOutOfRange { triangle: [u32; 3], vertices: u32 },
    #[error("vertex {0} has a NaN or infinite position")]
    NonFiniteVertex(usize),
    #[error("{what}: {got} for {expected} {of}")]
    LengthMismatch { what: &'static str, got: usize, expected: usize, of: &'static str },
    #[error("material id {id} past the {count} materials")]
    MaterialId { id: u32, count: usize },
    #[error(transparent)]
    Material(#[from] MaterialError),
}

/// An indexed triangle mesh. `normals` and `uvs` are per vertex (same length as `positions`,
/// or `uvs` empty). `material_ids` holds one entry per triangle indexing `materials`.
#[derive(Clone, Debug, Default)]
pub struct Mesh {
    pub name: String,
    pub positions: Vec<Vec3>,
    pub normals: Vec<Vec3>,
    pub uvs: Vec<Vec2>,
    pub indices: Vec<[u32; 3]>,
    pub material_ids: Vec<u32>,
    pub materials: Vec<Material>,
    /// File it was read from, if any (scene files save this path).
    pub source: Option<std::path::PathBuf>,
}

impl Mesh {
    /// A mesh with one material, computing area-weighted vertex normals.
    pub fn from_triangles(name: impl Into<String>, positions: Vec<Vec3>, indices: Vec<[u32; 3]>, material: Material) -> Self {
        let n = indices.len();
        let mut m =
            Self { name: name.into(), positions, normals: vec![], uvs: vec![], indices, material_ids: vec![0; n], materials: vec![material], source: None };
        m.compute_normals();
        m
    }

    pub fn triangle_count(&self) -> usize {
        self.indices.len()
    }

    /// Area-weighted vertex normals from the faces (replaces any existing normals).
    pub fn compute_normals(&mut self) {
        let mut acc = vec![Vec3::ZERO; self.positions.len()];
        for t in &self.indices {
            let [a, b, c] = t.map(|i| self.positions[i as usize]);
            let n = (b - a).cross(c - a); // length = 2 * area
            for &i in t {
                acc[i as usize] += n;
            }
        }
        self.normals = acc.into_iter().map(|n| n.try_normalize().unwrap_or(Vec3::Z)).collect();
    }

    /// Bounds of the positions (min, max); `None` for an empty mesh.
    pub fn bounds(&self) -> Option<(Vec3, Vec3)> {
        if self.positions.is_empty() {
            return None;
        }
        let mut lo = Vec3::splat(f32::INFINITY);
        let mut hi = Vec3::splat(f32::NEG_INFINITY);
        for &p in &self.positions {
            lo = lo.min(p);
            hi = hi.max(p);
        }
        Some((lo, hi))
    }

    /// Checks indices, lengths and finiteness.
    pub fn validate(&self) -> Result<(), MeshError> {
        let nv = self.positions.len() as u32;
        if let Some(t) = self.indices.iter().find(|t| t.iter().any(|&i| i >= nv)) {
            return Err(MeshError::IndexOutOfRange { triangle: *t, vertices: nv });
        }
        if let Some(v) = self.positions.iter().position(|p| !p.is_finite()) {
            return Err(MeshError::NonFiniteVertex(v));
        }
        let mismatch = |what, got, expected, of| MeshError::LengthMismatch { what, got, expected, of };
        if self.normals.len() != self.positions.len() {
            return Err(mismatch("normals", self.normals.len(), self.positions.len(), "vertices"));
        }
        if !self.uvs.is_empty() && self.uvs.len() != self.positions.len() {
            return Err(mismatch("uvs", self.uvs.len(), self.positions.len(), "vertices"));
        }
        if self.material_ids.len() != self.indices.len() {
            return Err(mismatch("material ids", self.material_ids.len(), self.indices.len(), "triangles"));
        }
        if let Some(&m) = self.material_ids.iter().find(|&&m| m as usize >= self.materials.len()) {
            return Err(MeshError::MaterialId { id: m, count: self.materials.len() });
        }
        for m in &self.materials {
            m.validate()?;
        }
        Ok(())
    }
}
