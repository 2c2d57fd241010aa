//! What an edited scene changes in a plan, as typed [`Change`]s ([`ScenePlan::diff`]), and the
//! plan's own update for each ([`ScenePlan::apply`]); the GPU resources then apply the same
//! change to their buffers (`crate::scene_gpu`).

use vrt_core::{Scene, SceneError};

use super::clip::{instance_half_spaces, INSTANCE_CLIP_CAPACITY};
use super::luts::{light_gpu, material_gpu};
use super::slots::texel_of;
use super::{clip, iso, SceneFeatures, ScenePlan};
use crate::error::GpuError;

/// Why a scene must be prepared again instead of updated in place.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum PrepareReason {
    /// Its structure changed (volumes, meshes, molecules, instances, transforms, visibility, the
    /// number of isosurfaces of an instance, which volume colours it), or an edit needs room the
    /// plan has not (AO, pre-integration or self-shadowing turned on, more lights).
    Structure,
    /// An instance that shares its LUT and classification with others changed what they depend
    /// on (its transfer function, DVR switch or levels).
    SharedLut,
    /// A sparse bricked volume's instances now show bricks that are not resident.
    Residency,
}

/// One change of a scene against its plan, in the order an update applies them.
#[derive(Clone, Debug, PartialEq, Eq)]
pub enum Change {
    /// The scene must be prepared again (then it is the only change).
    Prepare(PrepareReason),
    /// Instance `k`'s transfer function or DVR switch: its LUT, record and classification.
    Transfer(usize),
    /// Instance `k`'s lighting, self-shadowing or colouring by a second volume: its record.
    Display(usize),
    /// Instance `k`'s colour map (colour by a second volume): its colour-map LUT.
    ColorMap(usize),
    /// Isosurface levels or materials (the same number per instance): the levels and materials;
    /// `reclassify`: the instances whose levels moved (their cells depend on them).
    Isosurfaces { reclassify: Vec<usize> },
    /// Clipping planes or boxes (scene or instance): the half-spaces; `records`: the uploaded
    /// instances whose number of half-spaces changed (their records hold it).
    Clips { records: Vec<usize> },
    /// The lights (at most as many as the plan has room for).
    Lights,
    /// These molecules show another frame of their trajectory (same atoms, new positions): the
    /// molecule acceleration structure and primitives (`scene_gpu/molecule_frame.rs`).
    MoleculeFrames(Vec<usize>),
}

impl ScenePlan {
    /// Why `scene` cannot be updated in place, if it cannot.
    pub fn prepare_reason(&self, scene: &Scene) -> Option<PrepareReason> {
        if self.needs_prepare(scene) {
            return Some(PrepareReason::Structure);
        }
        let pairs = || scene.volume_instances.iter().zip(&self.states);
        let shared_edit = pairs().any(|(vi, st)| {
            st.shared
                && (st.transfer != vi.transfer
                    || st.display.dvr != vi.display.dvr
                    || st.display.isosurfaces.iter().zip(&vi.display.isosurfaces).any(|(a, b)| a.level != b.level))
        });
        if shared_edit {
            return Some(PrepareReason::SharedLut);
        }
        let bricked_edit =
            pairs().any(|(vi, st)| self.atlas.grids.get(vi.volume).is_some_and(|g| g.is_some()) && (st.transfer != vi.transfer || st.display != vi.display));
        (bricked_edit && !self.atlas.residency_covers(scene)).then_some(PrepareReason::Residency)
    }

    /// The changes that bring this plan in line with `scene` (empty: nothing changed), after
    /// validating what changed (transfer functions, displays, clipping planes, lights).
    pub fn diff(&self, scene: &Scene) -> Result<Vec<Change>, GpuError> {
        if let Some(r) = self.prepare_reason(scene) {
            return Ok(vec![Change::Prepare(r)]);
        }
        let mut out = Vec::new();
        let (mut isos, mut clips) = (false, false);
        for (k, (vi, st)) in scene.volume_instances.iter().zip(&self.states).enumerate() {
            let tf = st.transfer != vi.transfer;
            let dvr = st.display.dvr != vi.display.dvr;
            let lit = st.display.lit != vi.display.lit || st.display.shadows != vi.display.shadows;
            let iso = st.display.isosurfaces != vi.display.isosurfaces;
            let clip = st.display.clip_planes != vi.display.clip_planes || st.display.clip_box != vi.display.clip_box;
            // Same colouring volume or none (else the snapshot differs): its map or range.
            let color = st.display.color_by != vi.display.color_by;
            // The path tracer's medium (albedo, g): the record only.
            let medium = st.display.albedo != vi.display.albedo || st.display.anisotropy != vi.display.anisotropy;
            if !(tf || dvr || lit || iso || clip || color || medium) {
                continue;
            }
            if tf {
                vi.transfer
                    .validate()
                    .map_err(|source| GpuError::Scene(SceneError::Transfer { instance: k, volume: format!("volume {}", vi.volume), source }))?;
            }
            vi.display.validate().map_err(|e| GpuError::Scene(SceneError::Invalid(format!("volume instance {k}: {e}"))))?;
            if tf || dvr {
                out.push(Change::Transfer(k));
            } else if lit || color || medium {
                out.push(Change::Display(k));
            }
            if color && st.color.is_some() {
                out.push(Change::ColorMap(k));
            }
            isos |= iso;
            clips |= clip;
        }
        if isos {
            out.push(Change::Isosurfaces { reclassify: self.moved_levels(scene) });
        }
        if self.scene_clip_planes != scene.clip_planes {
            vrt_core::SceneClipPlane::validate_all(&scene.clip_planes).map_err(|e| GpuError::Scene(SceneError::Invalid(e)))?;
            clips = true;
        }
        if clips {
            let records = (0..self.states.len())
                .filter(|&k| {
                    let n = instance_half_spaces(scene, k).len().min(INSTANCE_CLIP_CAPACITY) as u32;
                    self.states[k].slot.is_some() && n != self.states[k].clip_count
                })
                .collect();
            out.push(Change::Clips { records });
        }
        for (index, l) in scene.lights.iter().enumerate() {
            l.validate().map_err(|source| GpuError::Scene(SceneError::Light { index, source }))?;
        }
        if self.lights.len() != scene.lights.len() || self.lights.iter().zip(&scene.lights).any(|(g, l)| *g != light_gpu(l)) {
            out.push(Change::Lights);
        }
        let moved: Vec<usize> = (0..scene.molecules.len()).filter(|&k| self.molecule_frames.get(k) != Some(&scene.molecules[k].frame)).collect();
        if !moved.is_empty() {
            out.push(Change::MoleculeFrames(moved));
        }
        Ok(out)
    }

    /// The uploaded instances whose isosurface levels (in texel units) differ in `scene`.
    fn moved_levels(&self, scene: &Scene) -> Vec<usize> {
        (0..self.states.len())
            .filter(|&k| {
                let st = &self.states[k];
                let Some(slot) = st.slot else { return false };
                let held = &self.isos[st.iso_first as usize..(st.iso_first + st.iso_count) as usize];
                st.iso_count > 0 && !held.iter().zip(&scene.volume_instances[k].display.isosurfaces).all(|(a, b)| a.texel == texel_of(&slot, b.level))
            })
            .collect()
    }

    /// Brings the plan's CPU state in line with `scene` for `change` (the GPU resources then
    /// write what it derived).
    pub fn apply(&mut self, scene: &Scene, change: &Change) {
        let sync = |plan: &mut Self, k: usize| {
            let vi = &scene.volume_instances[k];
            plan.states[k].transfer = vi.transfer.clone();
            plan.states[k].display = vi.display.clone();
        };
        match change {
            Change::Prepare(_) => {}
            &Change::Transfer(k) | &Change::Display(k) | &Change::ColorMap(k) => {
                sync(self, k);
                if self.states[k].slot.is_some() {
                    self.infos[k] = self.gpu_info(k);
                }
            }
            Change::Isosurfaces { .. } => {
                for k in 0..self.states.len() {
                    if self.states[k].display.isosurfaces != scene.volume_instances[k].display.isosurfaces {
                        sync(self, k);
                    }
                }
                // Same number of levels per instance (else the scene is prepared again).
                let mut materials = self.surfaces.materials.clone();
                self.isos = iso::levels(&mut self.states, &mut materials, material_gpu);
                if materials.is_empty() {
                    materials.push(material_gpu(&Default::default()));
                }
                self.materials = materials;
            }
            Change::Clips { records } => {
                for (k, vi) in scene.volume_instances.iter().enumerate() {
                    let st = &self.states[k];
                    if st.display.clip_planes != vi.display.clip_planes || st.display.clip_box != vi.display.clip_box {
                        sync(self, k);
                    }
                }
                self.scene_clip_planes = scene.clip_planes.clone();
                self.clips = clip::half_spaces(scene, &mut self.states);
                for &k in records {
                    self.infos[k] = self.gpu_info(k);
                }
            }
            Change::Lights => self.lights = scene.lights.iter().map(light_gpu).collect(),
            Change::MoleculeFrames(_) => self.molecule_frames = scene.molecules.iter().map(|m| m.frame).collect(),
        }
        self.features = SceneFeatures::of(&self.states);
    }
}
