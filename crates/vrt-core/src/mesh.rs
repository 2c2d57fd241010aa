//! Triangle meshes with Phong materials.

use glam::{Vec2, Vec3};
use serde::{Deserialize, Serialize};

/// A surface material: Phong for the direct integrator (`diffuse`, `specular`, `shininess`,
/// `opacity` < 1 makes the surface translucent) and the path tracer's physically based fields
/// (`shaders/lib/pt_bsdf.wgsl`), whose defaults follow the Phong ones (see [`Material::pbr`]),
/// so files without them keep their look.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct Material {
    pub diffuse: [f32; 3],
    #[serde(default = "default_specular")]
    pub specular: [f32; 3],
    #[serde(default = "default_shininess")]
    pub shininess: f32,
    #[serde(default = "default_opacity")]
    pub opacity: f32,
    /// GGX roughness in [0, 1] (alpha = roughness^2); `None`: from `shininess`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub roughness: Option<f32>,
    /// In [0, 1]: 0 a dielectric, 1 a conductor whose reflectance at normal incidence is `diffuse`.
    #[serde(default, skip_serializing_if = "is_zero")]
    pub metalness: f32,
    /// Index of refraction of the dielectric, in [1, 4] (1: no specular coat).
    #[serde(default = "default_ior", skip_serializing_if = "is_default_ior")]
    pub ior: f32,
    /// Share of light transmitted, in [0, 1]; `None`: `1 - opacity`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub transmission: Option<f32>,
    /// true (default): a thin surface, the transmitted share passes straight through (as
    /// `opacity` does); false: a refracting interface (glass), `ior` bending the rays.
    #[serde(default = "default_thin", skip_serializing_if = "is_true")]
    pub thin: bool,
}

/// The physically based parameters of a [`Material`], resolved ([`Material::pbr`]).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PbrParams {
    pub base_color: [f32; 3],
    pub roughness: f32,
    pub metalness: f32,
    pub transmission: f32,
    pub ior: f32,
    pub thin: bool,
}

pub(crate) fn default_ior() -> f32 {
    1.5
}
fn default_thin() -> bool {
    true
}
pub(crate) fn is_zero(x: &f32) -> bool {
    *x == 0.0
}
pub(crate) fn is_default_ior(x: &f32) -> bool {
    *x == default_ior()
}
fn is_true(b: &bool) -> bool {
    *b
}

/// GGX roughness of a Blinn-Phong exponent: alpha = sqrt(2 / (n + 2)) (Walter et al. 2007's
/// Beckmann-Phong correspondence), roughness = sqrt(alpha). 32 gives 0.49, 1 gives 0.90.
pub fn roughness_of_shininess(shininess: f32) -> f32 {
    (2.0 / (shininess.max(0.0) + 2.0)).sqrt().sqrt()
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
        Self {
            diffuse: [0.8, 0.8, 0.8],
            specular: default_specular(),
            shininess: 32.0,
            opacity: 1.0,
            roughness: None,
            metalness: 0.0,
            ior: default_ior(),
            transmission: None,
            thin: true,
        }
    }
}

impl Material {
    /// A Phong material with the default physically based fields.
    pub fn phong(diffuse: [f32; 3], specular: [f32; 3], shininess: f32, opacity: f32) -> Self {
        Self { diffuse, specular, shininess, opacity, ..Default::default() }
    }

    /// The path tracer's parameters: unset roughness from `shininess`
    /// ([`roughness_of_shininess`]), unset transmission `1 - opacity`.
    pub fn pbr(&self) -> PbrParams {
        PbrParams {
            base_color: self.diffuse,
            roughness: self.roughness.unwrap_or_else(|| roughness_of_shininess(self.shininess)),
            metalness: self.metalness,
            transmission: self.transmission.unwrap_or(1.0 - self.opacity),
            ior: self.ior,
            thin: self.thin,
        }
    }

    pub fn validate(&self) -> Result<(), MaterialError> {
        let all = self.diffuse.iter().chain(self.specular.iter()).chain([&self.shininess, &self.opacity, &self.metalness, &self.ior]);
        let opt = [self.roughness, self.transmission];
        if all.clone().any(|x| !x.is_finite()) || opt.iter().flatten().any(|x| !x.is_finite()) {
            return Err(MaterialError::NotFinite(*self));
        }
        if !(0.0..=1.0).contains(&self.opacity) {
            return Err(MaterialError::Opacity(self.opacity));
        }
        if self.shininess < 0.0 {
            return Err(MaterialError::Shininess(self.shininess));
        }
        let unit =
            |key: &'static str, v: f32| if (0.0..=1.0).contains(&v) { Ok(()) } else { Err(MaterialError::OutOfRange { key, value: v, range: "[0, 1]" }) };
        if let Some(r) = self.roughness {
            unit("roughness", r)?;
        }
        unit("metalness", self.metalness)?;
        if let Some(t) = self.transmission {
            unit("transmission", t)?;
        }
        if !(1.0..=4.0).contains(&self.ior) {
            return Err(MaterialError::OutOfRange { key: "ior", value: self.ior, range: "[1, 4]" });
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
    #[error("material {key} {value} outside {range}")]
    OutOfRange { key: &'static str, value: f32, range: &'static str },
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
