//! Geometry derived from molecule representations that the molecule group cannot draw
//! (cartoons: triangles; Gaussian surfaces: isosurfaces of a density volume), added to the
//! scene as meshes and volumes for the upload.
//!
//! Two ways to use it, one code path:
//! - [`add_derived_geometry`]: once, on a scene that is rendered and thrown away (`vrt render`).
//!   The meshes and volumes become the scene's own.
//! - [`DerivedGeometry`]: a cache for front ends that keep editing the scene (the viewer,
//!   Python). [`DerivedGeometry::attach`] appends the derived meshes and volumes (rebuilt only
//!   for the molecule instances whose molecule, assembly, visibility or cartoon/surface
//!   representations changed) before `Renderer::prepare` / `Renderer::update`, and
//!   [`DerivedGeometry::detach`] takes them out again, so panels, saved scene files and scene
//!   edits never see them. A trajectory calls [`DerivedGeometry::update_for_frame`] when the
//!   atoms of a molecule moved in place.

use std::sync::Arc;
use std::time::Duration;
use web_time::Instant;

use glam::Mat4;

use super::cartoon::{scene::instance_cartoons, CartoonParams};
use super::surface::{CpuDensity, DensityProvider};
use super::{repr, ColorBy, Representation, Style};
use crate::{Isosurface, Mesh, MeshInstance, MoleculeInstance, Scene, TransferFunction, Volume, VolumeDisplay, VolumeInstance};

/// What the derived geometry holds (summed over the molecule instances).
#[derive(Clone, Debug, Default, PartialEq)]
pub struct DerivedStats {
    pub cartoon: super::cartoon::scene::CartoonStats,
    /// Surface volumes added, their voxels and the time to compute them.
    pub surfaces: usize,
    pub surface_voxels: u64,
    pub surface_time: Duration,
    /// Where the surface densities were computed ("CPU", "GPU"; empty: no surface).
    pub surface_on: &'static str,
    /// Why a density provider's grid was computed on the CPU instead (its error), if one was.
    pub surface_fallback: Option<String>,
}

impl DerivedStats {
    pub fn is_empty(&self) -> bool {
        self.cartoon.meshes == 0 && self.surfaces == 0
    }

    fn add(&mut self, o: &DerivedStats) {
        self.cartoon.meshes += o.cartoon.meshes;
        self.cartoon.mesh_instances += o.cartoon.mesh_instances;
        self.cartoon.triangles += o.cartoon.triangles;
        self.cartoon.build_time += o.cartoon.build_time;
        self.surfaces += o.surfaces;
        self.surface_voxels += o.surface_voxels;
        self.surface_time += o.surface_time;
        if self.surface_on.is_empty() {
            self.surface_on = o.surface_on;
        }
        if self.surface_fallback.is_none() {
            self.surface_fallback.clone_from(&o.surface_fallback);
        }
    }

    /// One line for a log: what was built and how long it took.
    pub fn summary(&self) -> String {
        let c = &self.cartoon;
        format!(
            "cartoons {} meshes, {} triangles in {:.1} ms; surfaces {} volumes, {} voxels in {:.1} ms{}{}",
            c.meshes,
            c.triangles,
            c.build_time.as_secs_f64() * 1e3,
            self.surfaces,
            self.surface_voxels,
            self.surface_time.as_secs_f64() * 1e3,
            if self.surfaces > 0 { format!(" on the {}", self.surface_on) } else { String::new() },
            self.surface_fallback.as_ref().map_or(String::new(), |e| format!(" (CPU fallback: {e})"))
        )
    }
}

/// Adds the meshes of every cartoon representation of the scene's visible molecule instances
/// and the volumes of every surface representation (see [`instance_surfaces`]). Call it once
/// per scene, before the upload; the meshes and volumes become the scene's own (a front end that
/// keeps editing the scene uses [`DerivedGeometry`] instead).
pub fn add_derived_geometry(scene: &mut Scene) -> Result<DerivedStats, String> {
    add_derived_geometry_with(scene, None)
}

/// [`add_derived_geometry`] with surface densities computed by `density` (a GPU pass:
/// `vrt_gpu::GpuDensity`; `None`: the CPU).
pub fn add_derived_geometry_with(scene: &mut Scene, density: Option<Arc<dyn DensityProvider>>) -> Result<DerivedStats, String> {
    let mut d = DerivedGeometry { density, ..Default::default() };
    d.attach(scene)?;
    // Dropped while attached: the scene keeps the geometry.
    Ok(d.stats())
}

/// What a molecule instance's derived geometry is built from (its transform is applied at
/// attach time, so moving a molecule rebuilds nothing). The molecule is compared by the
/// identity of its atom array (address and length), as the renderer's scene snapshot does.
#[derive(Clone, Debug, PartialEq)]
struct InstanceKey {
    atoms: (usize, usize),
    assembly: Option<String>,
    visible: bool,
    reps: Vec<Representation>,
}

impl InstanceKey {
    fn of(scene: &Scene, mi: &MoleculeInstance) -> Self {
        let atoms = scene.molecules.get(mi.molecule).map_or((0, 0), |m| (m.atoms.as_ptr() as usize, m.atoms.len()));
        let reps = mi.representations.iter().filter(|r| matches!(r.style, Style::Cartoon | Style::Surface)).cloned().collect();
        InstanceKey { atoms, assembly: mi.assembly.clone(), visible: mi.visible, reps }
    }
}

/// One surface volume and how to show it, with the assembly operators of its copies.
pub struct SurfacePart {
    pub volume: Volume,
    pub transfer: TransferFunction,
    pub display: VolumeDisplay,
    pub ops: Vec<Mat4>,
}

/// The derived geometry of one molecule instance, in the molecule's frame. While attached,
/// the meshes and volumes themselves are in the scene (`None` here); the operators, transfer
/// functions and displays stay here.
#[derive(Default)]
struct InstanceParts {
    key: Option<InstanceKey>,
    stale: bool,
    meshes: Vec<(Option<Mesh>, Vec<Mat4>)>,
    surfaces: Vec<(Option<Volume>, TransferFunction, VolumeDisplay, Vec<Mat4>)>,
    stats: DerivedStats,
}

/// Where the attached geometry starts in the scene's lists.
#[derive(Clone, Copy, Debug)]
struct Attached {
    meshes: usize,
    mesh_instances: usize,
    volumes: usize,
    volume_instances: usize,
}

/// Cached cartoons and surfaces of a scene's molecule instances (see the module documentation).
#[derive(Default)]
pub struct DerivedGeometry {
    /// Per molecule instance, by index.
    instances: Vec<InstanceParts>,
    attached: Option<Attached>,
    /// Cartoon shape settings used for every build.
    pub cartoon: CartoonParams,
    /// Who computes surface densities (`None`: the CPU). Front ends with a GPU set
    /// `vrt_gpu::GpuDensity`; where it fails (a grid past the device's limits) the CPU computes
    /// that grid and [`DerivedStats::surface_fallback`] says why.
    pub density: Option<Arc<dyn DensityProvider>>,
}

impl DerivedGeometry {
    /// Appends the derived meshes and volumes of every visible molecule instance to `scene`
    /// (detaching first if attached), rebuilding those whose inputs changed. Returns whether
    /// anything was rebuilt. A failed build (an unknown assembly, a surface grid too large) is
    /// returned once, naming the molecule; that instance then shows no derived geometry until
    /// its inputs change.
    pub fn attach(&mut self, scene: &mut Scene) -> Result<bool, String> {
        self.detach(scene);
        let n = scene.molecule_instances.len();
        self.instances.resize_with(n, InstanceParts::default);
        self.instances.truncate(n);
        let mut rebuilt = false;
        let mut first_err = None;
        for (i, parts) in self.instances.iter_mut().enumerate() {
            let mi = &scene.molecule_instances[i];
            let key = InstanceKey::of(scene, mi);
            if !parts.stale && parts.key.as_ref() == Some(&key) {
                continue;
            }
            rebuilt = true;
            *parts = InstanceParts { key: Some(key), ..Default::default() };
            if !mi.visible {
                continue;
            }
            let density: &dyn DensityProvider = self.density.as_deref().unwrap_or(&CpuDensity);
            if let Err(e) = build_instance(scene, mi, &self.cartoon, density, parts) {
                let name = scene.molecules.get(mi.molecule).map_or(String::new(), |m| m.name.clone());
                first_err.get_or_insert(format!("molecule {name}: {e}"));
                parts.meshes.clear();
                parts.surfaces.clear();
                parts.stats = DerivedStats::default();
            }
        }
        let at = Attached {
            meshes: scene.meshes.len(),
            mesh_instances: scene.mesh_instances.len(),
            volumes: scene.volumes.len(),
            volume_instances: scene.volume_instances.len(),
        };
        for (i, parts) in self.instances.iter_mut().enumerate() {
            let t = scene.molecule_instances[i].transform;
            for (mesh, ops) in &mut parts.meshes {
                let Some(mesh) = mesh.take() else { continue };
                let k = scene.meshes.len();
                scene.meshes.push(mesh);
                for op in ops.iter() {
                    scene.mesh_instances.push(MeshInstance { mesh: k, transform: t * *op, material_override: None, visible: true });
                }
            }
            for (volume, transfer, display, ops) in &mut parts.surfaces {
                let Some(volume) = volume.take() else { continue };
                let k = scene.volumes.len();
                scene.volumes.push(volume);
                for op in ops.iter() {
                    scene.volume_instances.push(VolumeInstance {
                        volume: k,
                        transform: t * *op,
                        transfer: transfer.clone(),
                        visible: true,
                        display: display.clone(),
                    });
                }
            }
        }
        self.attached = Some(at);
        match first_err {
            Some(e) => Err(e),
            None => Ok(rebuilt),
        }
    }

    /// Takes the attached meshes and volumes out of `scene` again (nothing when not attached).
    /// The scene's own lists must not have changed in between.
    pub fn detach(&mut self, scene: &mut Scene) {
        let Some(at) = self.attached.take() else { return };
        let mut meshes = scene.meshes.split_off(at.meshes.min(scene.meshes.len())).into_iter();
        scene.mesh_instances.truncate(at.mesh_instances);
        let mut volumes = scene.volumes.split_off(at.volumes.min(scene.volumes.len())).into_iter();
        scene.volume_instances.truncate(at.volume_instances);
        for parts in &mut self.instances {
            for (mesh, _) in &mut parts.meshes {
                *mesh = meshes.next();
            }
            for (volume, ..) in &mut parts.surfaces {
                *volume = volumes.next();
            }
        }
    }

    /// Whether the derived geometry is in a scene now.
    pub fn is_attached(&self) -> bool {
        self.attached.is_some()
    }

    /// The atoms of molecule `molecule` (an index into `Scene::molecules`) changed in place (a
    /// trajectory frame): its instances' cartoons and surfaces are rebuilt at the next attach.
    pub fn update_for_frame(&mut self, scene: &Scene, molecule: usize) {
        for (i, parts) in self.instances.iter_mut().enumerate() {
            if scene.molecule_instances.get(i).is_some_and(|mi| mi.molecule == molecule) {
                parts.stale = true;
            }
        }
    }

    /// Everything is rebuilt at the next attach.
    pub fn invalidate(&mut self) {
        self.instances.iter_mut().for_each(|p| p.stale = true);
    }

    /// What the cache holds now.
    pub fn stats(&self) -> DerivedStats {
        let mut s = DerivedStats::default();
        self.instances.iter().for_each(|p| s.add(&p.stats));
        s
    }
}

fn build_instance(
    scene: &Scene,
    mi: &MoleculeInstance,
    cartoon: &CartoonParams,
    density: &dyn DensityProvider,
    parts: &mut InstanceParts,
) -> Result<(), String> {
    let t0 = Instant::now();
    let meshes = instance_cartoons(scene, mi, cartoon)?;
    let s = &mut parts.stats.cartoon;
    s.meshes = meshes.len();
    s.mesh_instances = meshes.iter().map(|(_, ops)| ops.len()).sum();
    s.triangles = meshes.iter().map(|(m, ops)| m.indices.len() * ops.len()).sum();
    s.build_time = t0.elapsed();
    parts.meshes = meshes.into_iter().map(|(m, ops)| (Some(m), ops)).collect();
    let t1 = Instant::now();
    let mut fallback = None;
    let surfaces = instance_surfaces_with(scene, mi, density, &mut fallback)?;
    parts.stats.surface_on = if fallback.is_some() { "CPU" } else { density.name() };
    parts.stats.surface_fallback = fallback;
    parts.stats.surfaces = surfaces.len();
    parts.stats.surface_voxels = surfaces.iter().map(|s| s.volume.voxel_count()).sum();
    parts.stats.surface_time = t1.elapsed();
    parts.surfaces = surfaces.into_iter().map(|s| (Some(s.volume), s.transfer, s.display, s.ops)).collect();
    Ok(())
}

/// For every surface representation of a molecule instance: the Gaussian density of its atoms
/// ([`super::surface::gaussian_density`]) as a volume shown by its isosurface at the
/// representation's level (no DVR), in the representation's colour and material, with the
/// assembly operators of its copies. Coloured by chain, each chain is its own surface in its
/// palette colour; a uniform colour is used as given; other schemes give one light grey
/// surface. With `surface.color_by`, the surface takes the colours of that volume of the scene
/// instead.
pub fn instance_surfaces(scene: &Scene, mi: &MoleculeInstance) -> Result<Vec<SurfacePart>, String> {
    instance_surfaces_with(scene, mi, &CpuDensity, &mut None)
}

/// [`instance_surfaces`] with the densities computed by `density`; a grid it fails on is
/// computed on the CPU, and the first such error is kept in `fallback`.
pub fn instance_surfaces_with(
    scene: &Scene,
    mi: &MoleculeInstance,
    density: &dyn DensityProvider,
    fallback: &mut Option<String>,
) -> Result<Vec<SurfacePart>, String> {
    let mut out = Vec::new();
    let Some(m) = scene.molecules.get(mi.molecule) else { return Ok(out) };
    for rep in mi.representations.iter().filter(|r| r.style == Style::Surface) {
        let parts = m.assembly_parts(mi.assembly.as_deref())?;
        // (chain filter, colour) of each surface.
        let groups: Vec<(Option<String>, [f32; 3])> = match &rep.color {
            ColorBy::Chain => {
                let colors = repr::atom_colors(m, &ColorBy::Chain);
                m.chains().into_iter().map(|c| (Some(c.to_string()), colors[m.atoms.iter().position(|a| a.chain == c).unwrap_or(0)])).collect()
            }
            ColorBy::Uniform(c) => vec![(None, *c)],
            _ => vec![(None, [0.85, 0.85, 0.88])],
        };
        for (chains, ops) in &parts {
            for (chain, color) in &groups {
                let keep = |a: &super::Atom| chain.as_ref().is_none_or(|c| *c == a.chain) && (chains.is_empty() || chains.contains(&a.chain));
                let Some(grid) = super::surface::density_grid(m, &rep.selection, keep, &rep.surface)? else { continue };
                let filled = density.fill(&grid).and_then(|d| match d.len() as u64 == grid.voxels() {
                    true => Ok(d),
                    false => Err(format!("the {} density gave {} values for {} voxels", density.name(), d.len(), grid.voxels())),
                });
                let data = filled.unwrap_or_else(|e| {
                    fallback.get_or_insert(e);
                    grid.fill_cpu()
                });
                let v = grid.into_volume(data);
                let iso = Isosurface {
                    color: *color,
                    opacity: rep.material.opacity,
                    specular: rep.material.specular,
                    shininess: rep.material.shininess,
                    ..Isosurface::new(rep.surface.level)
                };
                let display = VolumeDisplay { isosurfaces: vec![iso], color_by: rep.surface.color_by, ..VolumeDisplay::isosurfaces(&[]) };
                let transfer = TransferFunction::grey(v.stats.min, v.stats.max.max(v.stats.min + 1e-6), 0.5);
                out.push(SurfacePart { volume: v, transfer, display, ops: ops.clone() });
            }
        }
    }
    Ok(out)
}
