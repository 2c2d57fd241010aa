//! Loading files into a `vrt.Scene`: `Scene.load` (a volume, mesh or molecule file of any
//! format vrt reads) and `Scene.add_molecule` (an atomic model with its representations,
//! assembly and trajectory). The Python methods (`scene.rs`) hold the signatures and docs.

use std::path::PathBuf;

use pyo3::prelude::*;
use serde_json::Value;
use vrt_core::io::zarr::ZarrOptions;
use vrt_core::io::{LoadOptions, RawSpec, Units};

use crate::convert;
use crate::errors::*;
use crate::scene::PyScene;

impl PyScene {
    #[allow(clippy::too_many_arguments)]
    pub(crate) fn load_file(
        &mut self,
        py: Python<'_>,
        path: PathBuf,
        transfer: Option<&Bound<'_, PyAny>>,
        raw: Option<&Bound<'_, PyAny>>,
        cube_units: Option<&str>,
        transform: Option<&Bound<'_, PyAny>>,
        material: Option<&Bound<'_, PyAny>>,
        name: Option<String>,
        zarr: ZarrOptions,
    ) -> PyResult<usize> {
        let t = convert::transform(transform)?;
        let given = |o: Option<&Bound<'_, PyAny>>| o.is_some_and(|o| !o.is_none());
        if vrt_core::molecule::is_molecule_path(&path) {
            if given(transfer) || given(raw) || cube_units.is_some() || given(material) {
                return Err(arg_err(format!(
                    "load {}: `transfer`, `raw`, `cube_units` and `material` do not apply to molecules (see add_molecule)",
                    path.display()
                )));
            }
            let mut mol = py.detach(|| guard(|| vrt_core::molecule::load_molecule(&path).map_err(load_err)))?;
            if let Some(n) = name {
                mol.name = n;
            }
            // The molecule first picture (vrt_core::first_picture_molecule), as `vrt render`
            // and the viewer show it: cartoon by chain, ligands ball-and-stick, AO on.
            let (i, _) = vrt_core::first_picture_molecule::add_molecule_first_picture(&mut self.scene, mol, t, None);
            self.changed();
            return Ok(i);
        }
        if vrt_core::io::is_mesh_path(&path) {
            if given(transfer) || given(raw) || cube_units.is_some() {
                return Err(arg_err(format!("load {}: `transfer`, `raw` and `cube_units` apply to volumes, not meshes", path.display())));
            }
            let mat = material.filter(|m| !m.is_none()).map(|m| convert::material(Some(m))).transpose()?;
            let mut mesh = py.detach(|| guard(|| vrt_core::io::load_mesh(&path).map_err(load_err)))?;
            if let Some(n) = name {
                mesh.name = n;
            }
            let i = self.scene.add_mesh(mesh, t);
            self.scene.mesh_instances[i].material_override = mat;
            self.changed();
            return Ok(i);
        }
        if given(material) {
            return Err(arg_err(format!("load {}: `material` applies to meshes, not volumes", path.display())));
        }
        let mut opts = LoadOptions { zarr, ..Default::default() };
        if let Some(r) = raw.filter(|r| !r.is_none()) {
            opts.raw = Some(convert::from_json::<RawSpec>(convert::to_json(r, "raw")?, "raw")?);
        }
        if let Some(u) = cube_units {
            opts.cube_units = Some(convert::from_json::<Units>(Value::from(u), "cube_units")?);
        }
        let mut vol = py.detach(|| guard(|| vrt_core::io::load_volume_with(&path, &opts).map_err(load_err)))?;
        if let Some(n) = name {
            vol.name = n;
        }
        let tf = convert::transfer(transfer, &vol.stats)?;
        let i = self.scene.add_volume(vol, t, tf);
        self.changed();
        Ok(i)
    }

    #[allow(clippy::too_many_arguments)]
    pub(crate) fn add_molecule_file(
        &mut self,
        py: Python<'_>,
        path: PathBuf,
        style: Option<String>,
        color: Option<&Bound<'_, PyAny>>,
        selection: Option<String>,
        opacity: Option<f32>,
        representations: Option<&Bound<'_, PyAny>>,
        model: Option<u32>,
        assembly: Option<String>,
        transform: Option<&Bound<'_, PyAny>>,
        name: Option<String>,
        trajectory: Option<PathBuf>,
        frame: Option<usize>,
    ) -> PyResult<usize> {
        use vrt_core::molecule::scene_entry::{ColorSpec, RepresentationSpec};
        let t = convert::transform(transform)?;
        let given = |o: Option<&Bound<'_, PyAny>>| o.is_some_and(|o| !o.is_none());
        let single = style.is_some() || given(color) || selection.is_some() || opacity.is_some();
        let specs: Vec<RepresentationSpec> = match representations.filter(|r| !r.is_none()) {
            Some(r) => {
                if single {
                    return Err(arg_err("add_molecule: give either `representations` or `style`/`color`/`selection`/`opacity`, not both".to_string()));
                }
                convert::from_json(convert::to_json(r, "representations")?, "representations")?
            }
            None => {
                let color = match color.filter(|c| !c.is_none()) {
                    Some(c) => Some(convert::from_json::<ColorSpec>(convert::to_json(c, "color")?, "color")?),
                    None => None,
                };
                vec![RepresentationSpec { style, color, selection, opacity, ..Default::default() }]
            }
        };
        if specs.is_empty() {
            return Err(arg_err("add_molecule: `representations` is empty".to_string()));
        }
        let reps = specs
            .iter()
            .enumerate()
            .map(|(k, s)| s.to_representation().map_err(|e| arg_err(format!("add_molecule {}: representation {k}: {e}", path.display()))))
            .collect::<PyResult<Vec<_>>>()?;
        let opts = vrt_core::molecule::MoleculeOptions { model, ..Default::default() };
        let mut mol = py.detach(|| guard(|| vrt_core::molecule::load_molecule_with(&path, &opts).map_err(load_err)))?;
        if let Some(a) = &assembly {
            mol.assembly_operators(Some(a)).map_err(|e| arg_err(format!("add_molecule {}: {e}", path.display())))?;
        }
        if let Some(n) = name {
            mol.name = n;
        }
        if let Some(tp) = &trajectory {
            py.detach(|| guard(|| mol.attach_trajectory(tp).map_err(trajectory_err)))?;
        }
        if let Some(f) = frame {
            mol.set_frame(f).map_err(trajectory_err)?;
        }
        let i = self.scene.add_molecule(mol, t, reps);
        self.scene.molecule_instances[i].assembly = assembly;
        self.changed();
        Ok(i)
    }
}
