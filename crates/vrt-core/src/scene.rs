//! The scene model: volumes and meshes with instances, lights, camera and settings.

use glam::{Mat4, Vec3};

use crate::molecule::{Molecule, Representation};
use crate::{Camera, Light, Material, Mesh, RenderSettings, SceneClipPlane, SceneError, TransferFunction, Volume, VolumeDisplay};

/// A placed volume: which volume, its world transform (applied after the volume's own grid
/// placement) and its transfer function.
#[derive(Clone, Debug)]
pub struct VolumeInstance {
    pub volume: usize,
    pub transform: Mat4,
    pub transfer: TransferFunction,
    pub visible: bool,
    /// Isosurfaces and whether the transfer function's volume is drawn (default: DVR only).
    pub display: VolumeDisplay,
}

/// A placed mesh.
#[derive(Clone, Debug)]
pub struct MeshInstance {
    pub mesh: usize,
    pub transform: Mat4,
    /// Replaces every material of the mesh when set.
    pub material_override: Option<Material>,
    pub visible: bool,
}

/// A placed molecule: which molecule, its world transform, its representations and which
/// biological assembly to build (each assembly operator places one more copy, sharing one
/// bottom-level BVH).
#[derive(Clone, Debug, PartialEq)]
pub struct MoleculeInstance {
    pub molecule: usize,
    pub transform: Mat4,
    pub representations: Vec<Representation>,
    /// Assembly id (`Molecule::assemblies`); `None` = the model as stored.
    pub assembly: Option<String>,
    pub visible: bool,
}

#[derive(Clone, Debug, Default)]
pub struct Scene {
    pub volumes: Vec<Volume>,
    pub meshes: Vec<Mesh>,
    pub volume_instances: Vec<VolumeInstance>,
    pub mesh_instances: Vec<MeshInstance>,
    pub molecules: Vec<Molecule>,
    pub molecule_instances: Vec<MoleculeInstance>,
    pub lights: Vec<Light>,
    pub camera: Camera,
    pub settings: RenderSettings,
    /// Scene-wide clipping planes, at most [`crate::MAX_SCENE_CLIP_PLANES`]: every volume
    /// instance is clipped by them (with its own planes and box), surfaces by those with `surfaces`.
    pub clip_planes: Vec<SceneClipPlane>,
    /// Planes of volume instances (`crate::planes`): each set's meshes and mesh instances are in
    /// `meshes` / `mesh_instances`, drawn textured from its volume.
    pub planes: Vec<crate::planes::VolumePlanes>,
    /// The path tracer's environment light (`None`: black; the direct integrator ignores it).
    pub environment: Option<crate::Environment>,
}

impl Scene {
    /// Adds a volume with one instance; returns the instance index.
    pub fn add_volume(&mut self, volume: Volume, transform: Mat4, transfer: TransferFunction) -> usize {
        self.volumes.push(volume);
        self.volume_instances.push(VolumeInstance { volume: self.volumes.len() - 1, transform, transfer, visible: true, display: VolumeDisplay::default() });
        self.volume_instances.len() - 1
    }

    /// Adds a mesh with one instance; returns the instance index.
    pub fn add_mesh(&mut self, mesh: Mesh, transform: Mat4) -> usize {
        self.meshes.push(mesh);
        self.mesh_instances.push(MeshInstance { mesh: self.meshes.len() - 1, transform, material_override: None, visible: true });
        self.mesh_instances.len() - 1
    }

    /// Adds a molecule with one instance of the given representations (the default, ball and
    /// stick coloured by element without waters, when `representations` is empty); returns the
    /// instance index.
    pub fn add_molecule(&mut self, molecule: Molecule, transform: Mat4, representations: Vec<Representation>) -> usize {
        self.molecules.push(molecule);
        let representations = if representations.is_empty() { vec![Representation::default()] } else { representations };
        self.molecule_instances.push(MoleculeInstance { molecule: self.molecules.len() - 1, transform, representations, assembly: None, visible: true });
        self.molecule_instances.len() - 1
    }

    /// Checks every reference, transform and setting; the renderer calls this before upload.
    /// Volumes and meshes are checked before the camera: a camera made non-finite by
    /// `fit_camera` on a far-away volume is reported as that volume's placement.
    pub fn validate(&self) -> Result<(), SceneError> {
        let inv = |m: String| SceneError::Invalid(m);
        self.settings.validate()?;
        SceneClipPlane::validate_all(&self.clip_planes).map_err(inv)?;
        for (index, l) in self.lights.iter().enumerate() {
            l.validate().map_err(|source| SceneError::Light { index, source })?;
        }
        let check_tf = |t: &Mat4, what: String| -> Result<(), SceneError> {
            if !t.is_finite() {
                return Err(inv(format!("{what}: transform is not finite")));
            }
            if t.determinant().abs() < 1e-20 {
                return Err(inv(format!("{what}: transform is singular")));
            }
            Ok(())
        };
        for (i, vi) in self.volume_instances.iter().enumerate() {
            let v = self.volumes.get(vi.volume).ok_or_else(|| inv(format!("volume instance {i} names volume {} of {}", vi.volume, self.volumes.len())))?;
            check_tf(&vi.transform, format!("volume instance {i} ({})", v.name))?;
            vi.transfer.validate().map_err(|source| SceneError::Transfer { instance: i, volume: v.name.clone(), source })?;
            vi.display.validate().map_err(|e| inv(format!("volume instance {i} ({}): {e}", v.name)))?;
            if let Some(c) = &vi.display.color_by {
                if c.volume >= self.volumes.len() {
                    return Err(inv(format!(
                        "volume instance {i} ({}): color_by names volume {} but the scene has {} volumes",
                        v.name,
                        c.volume,
                        self.volumes.len()
                    )));
                }
            }
            if v.axes.determinant().abs() < 1e-30 || !v.axes.is_finite() || !v.origin.is_finite() {
                return Err(inv(format!("volume {}: grid axes are singular or not finite", v.name)));
            }
            if v.dims.contains(&0) {
                return Err(inv(format!("volume {}: dims {:?} contain 0", v.name, v.dims)));
            }
            if let Err(msg) = crate::placement::check_instance(v, &vi.transform) {
                return Err(SceneError::Placement { instance: i, volume: v.name.clone(), source_file: v.source.clone(), msg });
            }
        }
        for (i, mi) in self.mesh_instances.iter().enumerate() {
            let m = self.meshes.get(mi.mesh).ok_or_else(|| inv(format!("mesh instance {i} names mesh {} of {}", mi.mesh, self.meshes.len())))?;
            check_tf(&mi.transform, format!("mesh instance {i} ({})", m.name))?;
            m.validate().map_err(|source| SceneError::Mesh { mesh: m.name.clone(), source })?;
            if let Some(mat) = &mi.material_override {
                mat.validate().map_err(|source| SceneError::Material { instance: i, source })?;
            }
        }
        for (i, mi) in self.molecule_instances.iter().enumerate() {
            let m = self
                .molecules
                .get(mi.molecule)
                .ok_or_else(|| inv(format!("molecule instance {i} names molecule {} of {}", mi.molecule, self.molecules.len())))?;
            check_tf(&mi.transform, format!("molecule instance {i} ({})", m.name))?;
            for r in &mi.representations {
                r.validate().map_err(|e| inv(format!("molecule instance {i} ({}): {e}", m.name)))?;
            }
            m.assembly_operators(mi.assembly.as_deref()).map_err(inv)?;
        }
        if let Some(env) = &self.environment {
            env.validate().map_err(|e| inv(e.to_string()))?;
        }
        self.camera.validate()?;
        Ok(())
    }

    /// World bounds of everything visible; `None` for an empty scene.
    pub fn bounds(&self) -> Option<(Vec3, Vec3)> {
        let mut lo = Vec3::splat(f32::INFINITY);
        let mut hi = Vec3::splat(f32::NEG_INFINITY);
        let mut any = false;
        let mut add = |t: &Mat4, pts: &mut dyn Iterator<Item = Vec3>| {
            for p in pts {
                let w = t.transform_point3(p);
                lo = lo.min(w);
                hi = hi.max(w);
                any = true;
            }
        };
        for vi in self.volume_instances.iter().filter(|v| v.visible) {
            if let Some(v) = self.volumes.get(vi.volume) {
                add(&vi.transform, &mut v.world_corners().into_iter());
            }
        }
        for mi in self.mesh_instances.iter().filter(|m| m.visible) {
            if let Some((a, b)) = self.meshes.get(mi.mesh).and_then(|m| m.bounds()) {
                let corners =
                    (0..8).map(|i| Vec3::new(if i & 1 == 0 { a.x } else { b.x }, if i & 2 == 0 { a.y } else { b.y }, if i & 4 == 0 { a.z } else { b.z }));
                add(&mi.transform, &mut corners.into_iter());
            }
        }
        for mi in self.molecule_instances.iter().filter(|m| m.visible) {
            let Some(m) = self.molecules.get(mi.molecule) else { continue };
            let Some((a, b)) = crate::molecule::geometry_bounds(m, &mi.representations) else { continue };
            let ops = m.assembly_operators(mi.assembly.as_deref()).unwrap_or_else(|_| vec![Mat4::IDENTITY]);
            for op in ops {
                let corners =
                    (0..8).map(|i| Vec3::new(if i & 1 == 0 { a.x } else { b.x }, if i & 2 == 0 { a.y } else { b.y }, if i & 4 == 0 { a.z } else { b.z }));
                add(&(mi.transform * op), &mut corners.into_iter());
            }
        }
        any.then_some((lo, hi))
    }

    /// Places the camera to look at the whole scene from its current direction, framed in both
    /// the vertical and the horizontal field of view of a `settings.width x settings.height` image.
    pub fn fit_camera(&mut self) {
        if let Some((lo, hi)) = self.bounds() {
            self.fit_camera_to(lo, hi);
        }
    }

    /// Places the camera to look at the world box [lo, hi] from its current direction, framed
    /// in both fields of view of a `settings.width x settings.height` image.
    pub fn fit_camera_to(&mut self, lo: Vec3, hi: Vec3) {
        {
            let aspect = self.settings.width.max(1) as f32 / self.settings.height.max(1) as f32;
            self.camera.fit_bounds(lo, hi, aspect);
        }
    }
}
