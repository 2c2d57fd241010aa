//! Geometry derived from molecule representations that the molecule group cannot draw
//! (cartoons: triangles; Gaussian surfaces: isosurfaces of a density volume), added to the
//! scene as meshes and volumes before it is uploaded. One call for every front end: `vrt
//! render` makes it after the scene is complete.

use std::time::{Duration, Instant};

use super::cartoon::{scene::add_cartoon_meshes, CartoonParams};
use super::{repr, ColorBy, Style};
use crate::{Isosurface, Scene, TransferFunction, VolumeDisplay, VolumeInstance};

/// What [`add_derived_geometry`] added.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct DerivedStats {
    pub cartoon: super::cartoon::scene::CartoonStats,
    /// Surface volumes added, their voxels and the time to compute them.
    pub surfaces: usize,
    pub surface_voxels: u64,
    pub surface_time: Duration,
}

impl DerivedStats {
    pub fn is_empty(&self) -> bool {
        self.cartoon.meshes == 0 && self.surfaces == 0
    }
}

/// Adds the meshes of every cartoon representation of the scene's visible molecule instances
/// (see [`super::cartoon::scene`]) and the volumes of every surface representation (see
/// [`add_surface_volumes`]). Call it once per scene, before the upload.
pub fn add_derived_geometry(scene: &mut Scene) -> Result<DerivedStats, String> {
    let cartoon = add_cartoon_meshes(scene, &CartoonParams::default())?;
    let mut stats = DerivedStats { cartoon, ..Default::default() };
    add_surface_volumes(scene, &mut stats)?;
    Ok(stats)
}

/// For every surface representation of a visible molecule instance: the Gaussian density of its
/// atoms ([`super::surface::gaussian_density`]) as a volume shown by its isosurface at the
/// representation's level (no DVR), in the representation's colour and material, one volume
/// instance per assembly copy. Coloured by chain, each chain is its own surface in its palette
/// colour; a uniform colour is used as given; other schemes give one light grey surface. With
/// `surface.color_by`, the surface takes the colours of that volume of the scene instead.
pub fn add_surface_volumes(scene: &mut Scene, stats: &mut DerivedStats) -> Result<(), String> {
    let t0 = Instant::now();
    let mut added = Vec::new();
    for mi in scene.molecule_instances.iter().filter(|mi| mi.visible) {
        let m = &scene.molecules[mi.molecule];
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
                    let Some(v) = super::surface::gaussian_density(m, &rep.selection, keep, &rep.surface)? else { continue };
                    stats.surface_voxels += v.voxel_count();
                    let iso = Isosurface {
                        color: *color,
                        opacity: rep.material.opacity,
                        specular: rep.material.specular,
                        shininess: rep.material.shininess,
                        ..Isosurface::new(rep.surface.level)
                    };
                    let display = VolumeDisplay { isosurfaces: vec![iso], color_by: rep.surface.color_by, ..VolumeDisplay::isosurfaces(&[]) };
                    let tf = TransferFunction::grey(v.stats.min, v.stats.max.max(v.stats.min + 1e-6), 0.5);
                    let transforms: Vec<_> = ops.iter().map(|op| mi.transform * *op).collect();
                    added.push((v, tf, display, transforms));
                }
            }
        }
    }
    for (v, tf, display, transforms) in added {
        scene.volumes.push(v);
        let k = scene.volumes.len() - 1;
        for t in transforms {
            scene.volume_instances.push(VolumeInstance { volume: k, transform: t, transfer: tf.clone(), visible: true, display: display.clone() });
        }
        stats.surfaces += 1;
    }
    stats.surface_time = t0.elapsed();
    Ok(())
}
