//! `[[molecules]]` entries of TOML scene files.
//!
//! ```toml
//! [[molecules]]
//! file = "3pqr.pdb"                # .pdb .ent .cif .mmcif, plain or .gz; paths relative to the scene file
//! # model = 1                      # 1-based model number (default: the first)
//! # assembly = "1"                 # biological assembly id (default: the model as stored)
//! # trajectory = "traj.xtc"        # an MD trajectory (.xtc, .dcd) of this topology (.pdb, .cif, .gro)
//! # frame = 0                      # 0-based frame shown (multi-model files: model 1 is frame 0)
//! # periodic_box = true            # draw the periodic box's edges (GRO/XTC/DCD box)
//! # transform = { translate = [0, 0, 0] }   # default: none, so a map and its model line up
//! # visible = false
//! [[molecules.representations]]    # absent: ball-and-stick, coloured by element, without waters
//! style = "licorice"               # "space-filling" | "ball-and-stick" | "licorice" | "cartoon" | "surface"
//! color = "element"                # "chain" | "residue" | "b-factor" | "secondary-structure" | "rainbow" | [r, g, b]
//! selection = "not water"          # see vrt_core::molecule::Selection
//! # opacity = 1.0
//! # atom_scale = 0.25              # sphere radius / van der Waals radius (space-filling, ball-and-stick)
//! # bond_radius = 0.15             # Å (ball-and-stick, licorice)
//! # specular = [0.25, 0.25, 0.25]
//! # shininess = 48
//! # surface_spacing = 0.5          # surface: grid spacing in Å
//! # surface_radius_scale = 0.7     # surface: Gaussian width / van der Waals radius
//! # surface_level = 0.5            # surface: isosurface level of the summed Gaussians
//! # surface_color_by = { volume = 0, map = "rainbow", range = [-1, 1] }   # surface: colours of a [[volumes]] entry
//! ```
//! Several copies: `instances = [{ transform = {...}, assembly = "1", visible = true,
//! representations = [...] }, ...]` instead of the inline `transform`/`assembly`/`visible` (inline
//! `representations` are then the default of the instances).

use std::path::Path;

use serde::{Deserialize, Serialize};

use super::{ColorBy, MoleculeOptions, Representation, Selection, Style};
use crate::scene_file::transform::TransformSpec;
use crate::Material;

/// A molecule and its instance(s).
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct MoleculeEntry {
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub name: Option<String>,
    pub file: String,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub model: Option<u32>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub assembly: Option<String>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub visible: Option<bool>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub transform: Option<TransformSpec>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub representations: Option<Vec<RepresentationSpec>>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub instances: Option<Vec<MoleculeInstanceEntry>>,
    /// An MD trajectory (.xtc, .dcd) of this topology, relative to the scene file.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub trajectory: Option<String>,
    /// The 0-based frame shown (default 0).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub frame: Option<usize>,
    /// Draw the periodic box's edges (default off).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub periodic_box: Option<bool>,
}

/// One placed copy of a molecule.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct MoleculeInstanceEntry {
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub visible: Option<bool>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub transform: Option<TransformSpec>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub assembly: Option<String>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub representations: Option<Vec<RepresentationSpec>>,
}

/// A colour scheme name or an RGB colour.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(untagged)]
pub enum ColorSpec {
    Rgb([f32; 3]),
    Name(String),
}

/// One representation; missing fields take the style's defaults.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RepresentationSpec {
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub style: Option<String>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub color: Option<ColorSpec>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub selection: Option<String>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub opacity: Option<f32>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub atom_scale: Option<f32>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub bond_radius: Option<f32>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub specular: Option<[f32; 3]>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub shininess: Option<f32>,
    /// Surface style: grid spacing (Å), Gaussian width (x van der Waals radius), level.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub surface_spacing: Option<f32>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub surface_radius_scale: Option<f32>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub surface_level: Option<f32>,
    /// Surface style: colour by a `[[volumes]]` entry (`{ volume = 0, map = "rainbow", range = [lo, hi] }`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub surface_color_by: Option<crate::ColorByVolume>,
}

impl RepresentationSpec {
    pub fn to_representation(&self) -> Result<Representation, String> {
        let style = match &self.style {
            Some(s) => Style::parse(s)
                .ok_or_else(|| format!("unknown style {} (known: space-filling, ball-and-stick, licorice, cartoon, surface)", super::quote_short(s)))?,
            None => Style::BallAndStick,
        };
        let mut r = Representation::new(style);
        // Every number by its key, before the defaults hide which one was wrong.
        let unit = |key: &str, v: f32| -> Result<(), String> {
            if v.is_finite() && (0.0..=1.0).contains(&v) {
                Ok(())
            } else {
                Err(format!("{key} = {v}: must be a number in [0, 1]"))
            }
        };
        let rgb = |key: &str, c: &[f32; 3]| -> Result<(), String> {
            if c.iter().all(|v| v.is_finite() && (0.0..=1.0).contains(v)) {
                Ok(())
            } else {
                Err(format!("{key} = [{}, {}, {}]: each component must be a number in [0, 1]", c[0], c[1], c[2]))
            }
        };
        let non_negative = |key: &str, v: f32| -> Result<(), String> {
            if v.is_finite() && v >= 0.0 {
                Ok(())
            } else {
                Err(format!("{key} = {v}: must be a finite number >= 0"))
            }
        };
        if let Some(o) = self.opacity {
            unit("opacity", o)?;
        }
        if let Some(s) = &self.specular {
            rgb("specular", s)?;
        }
        if let Some(s) = self.shininess {
            non_negative("shininess", s)?;
        }
        if let Some(a) = self.atom_scale {
            non_negative("atom_scale", a)?;
        }
        if let Some(b) = self.bond_radius {
            non_negative("bond_radius", b)?;
        }
        match &self.color {
            Some(ColorSpec::Rgb(c)) => {
                rgb("color", c)?;
                r.color = ColorBy::Uniform(*c)
            }
            Some(ColorSpec::Name(n)) => {
                r.color = ColorBy::parse(n).ok_or_else(|| {
                    format!(
                        "unknown colour scheme {} (known: element, chain, residue, b-factor, secondary-structure, rainbow, or [r, g, b])",
                        super::quote_short(n)
                    )
                })?;
                if let ColorBy::Uniform(c) = &r.color {
                    rgb("color", c)?;
                }
            }
            None => {}
        }
        if let Some(sel) = &self.selection {
            r.selection = Selection::parse(sel).map_err(|e| e.to_string())?;
        }
        let m: &mut Material = &mut r.material;
        if let Some(o) = self.opacity {
            m.opacity = o;
        }
        if let Some(s) = self.specular {
            m.specular = s;
        }
        if let Some(s) = self.shininess {
            m.shininess = s;
        }
        if let Some(a) = self.atom_scale {
            r.atom_scale = a;
        }
        if let Some(b) = self.bond_radius {
            r.bond_radius = b;
        }
        if let Some(v) = self.surface_spacing {
            r.surface.spacing = v;
        }
        if let Some(v) = self.surface_radius_scale {
            r.surface.radius_scale = v;
        }
        if let Some(v) = self.surface_level {
            r.surface.level = v;
        }
        if let Some(c) = self.surface_color_by {
            r.surface.color_by = Some(c);
        }
        r.validate().map_err(|e| e.to_string())?;
        Ok(r)
    }

    pub fn from_representation(r: &Representation) -> Self {
        RepresentationSpec {
            style: Some(r.style.name().to_string()),
            color: Some(match &r.color {
                ColorBy::Uniform(c) => ColorSpec::Rgb(*c),
                other => ColorSpec::Name(other.name()),
            }),
            selection: Some(r.selection.as_str().to_string()),
            opacity: Some(r.material.opacity),
            atom_scale: Some(r.atom_scale),
            bond_radius: Some(r.bond_radius),
            specular: Some(r.material.specular),
            shininess: Some(r.material.shininess),
            surface_spacing: (r.style == Style::Surface).then_some(r.surface.spacing),
            surface_radius_scale: (r.style == Style::Surface).then_some(r.surface.radius_scale),
            surface_level: (r.style == Style::Surface).then_some(r.surface.level),
            surface_color_by: r.surface.color_by,
        }
    }
}

fn reps(list: Option<&Vec<RepresentationSpec>>) -> Result<Vec<Representation>, String> {
    match list {
        None => Ok(vec![Representation::default()]),
        Some(l) => l.iter().enumerate().map(|(k, r)| r.to_representation().map_err(|e| format!("representation {k}: {e}"))).collect(),
    }
}

/// What one entry adds to a scene: the molecule and its instances.
pub struct LoadedEntry {
    pub molecule: super::Molecule,
    /// (transform, representations, assembly, visible)
    pub instances: Vec<(glam::Mat4, Vec<Representation>, Option<String>, bool)>,
}

impl MoleculeEntry {
    /// The molecule file's path (relative to `base_dir` unless absolute).
    pub fn path(&self, base_dir: &Path) -> std::path::PathBuf {
        if Path::new(&self.file).is_absolute() {
            Path::new(&self.file).to_path_buf()
        } else {
            base_dir.join(&self.file)
        }
    }

    /// Reads the file (relative to `base_dir`) and resolves the instances. Errors are plain
    /// messages; the scene-file loader adds the file and entry.
    pub fn load(&self, base_dir: &Path, spec_matrix: impl Fn(Option<&TransformSpec>) -> Result<glam::Mat4, String>) -> Result<LoadedEntry, String> {
        let molecule = self.read(base_dir)?;
        let instances = self.instances(&molecule, spec_matrix)?;
        Ok(LoadedEntry { molecule, instances })
    }

    /// Reads the molecule file (with the entry's model and name).
    pub fn read(&self, base_dir: &Path) -> Result<super::Molecule, String> {
        let path = self.path(base_dir);
        let opts = MoleculeOptions { model: self.model, ..Default::default() };
        let mut molecule = super::load_molecule_with(&path, &opts).map_err(|e| e.to_string())?;
        if molecule.source.is_none() {
            molecule.source = Some(path.clone());
        }
        if let Some(n) = &self.name {
            molecule.name = n.clone();
        }
        if let Some(t) = &self.trajectory {
            let tp = if Path::new(t).is_absolute() { Path::new(t).to_path_buf() } else { base_dir.join(t) };
            molecule.attach_trajectory(&tp).map_err(|e| e.to_string())?;
        }
        if let Some(f) = self.frame {
            molecule.set_frame(f).map_err(|e| e.to_string())?;
        }
        Ok(molecule)
    }

    /// The entry's instances of `molecule` (read from this entry, or from an earlier entry of
    /// the same file, model and name): (transform, representations, assembly, visible).
    #[allow(clippy::type_complexity)]
    pub fn instances(
        &self,
        molecule: &super::Molecule,
        spec_matrix: impl Fn(Option<&TransformSpec>) -> Result<glam::Mat4, String>,
    ) -> Result<Vec<(glam::Mat4, Vec<Representation>, Option<String>, bool)>, String> {
        let mut instances = Vec::new();
        match &self.instances {
            Some(list) => {
                if self.transform.is_some() || self.visible.is_some() || self.assembly.is_some() {
                    return Err("with `instances`, put `transform`, `assembly` and `visible` in each instance".into());
                }
                for (k, inst) in list.iter().enumerate() {
                    let t = spec_matrix(inst.transform.as_ref()).map_err(|m| format!("instance {k}: {m}"))?;
                    let r = reps(inst.representations.as_ref().or(self.representations.as_ref())).map_err(|m| format!("instance {k}: {m}"))?;
                    instances.push((t, r, inst.assembly.clone(), inst.visible.unwrap_or(true)));
                }
            }
            None => {
                let t = spec_matrix(self.transform.as_ref())?;
                instances.push((t, reps(self.representations.as_ref())?, self.assembly.clone(), self.visible.unwrap_or(true)));
            }
        }
        for (_, _, a, _) in &instances {
            molecule.assembly_operators(a.as_deref())?;
        }
        Ok(instances)
    }
}
