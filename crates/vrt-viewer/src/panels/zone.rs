//! Zone (issues 26 and 29, `vrt_core::zone`): show a volume only within a distance of selected
//! atoms of a loaded molecule. Applying masks the volume's voxels (computed here, on the UI
//! thread: per atom only the voxels of its ball); the unmasked volume is kept so "clear" brings
//! it back.

use vrt_core::zone::Zone;

use crate::state::ViewerApp;

/// The zone row's text fields, per volume (egui memory).
#[derive(Clone)]
struct Fields {
    distance: f32,
    selection: String,
    molecule: usize,
}

impl Default for Fields {
    fn default() -> Self {
        Self { distance: 3.0, selection: "all".into(), molecule: 0 }
    }
}

/// What the row asks for.
pub enum ZoneRequest {
    Apply(Zone),
    Clear,
}

/// The zone row of volume `volume` (with `zoned`: its current zone, if any). Returns a request
/// when a button is pressed.
pub fn zone_ui(ui: &mut egui::Ui, volume: usize, zoned: Option<&Zone>, molecules: &[String]) -> Option<ZoneRequest> {
    if molecules.is_empty() {
        return None;
    }
    let id = ui.make_persistent_id(("zone", volume));
    let mut f: Fields = ui.data_mut(|d| d.get_temp::<Fields>(id)).unwrap_or_default();
    let mut out = None;
    super::fit::row(ui, |ui| {
        ui.label("zone").on_hover_text("Show this volume only within a distance of the selected atoms (ChimeraX's volume zone)");
        ui.add(egui::DragValue::new(&mut f.distance).update_while_editing(false).speed(0.05).range(0.1..=1000.0).suffix(" Å"));
        ui.add(egui::TextEdit::singleline(&mut f.selection).desired_width(90.0)).on_hover_text("Atoms, e.g. all, chain A, ligand, resid 10-20");
        if molecules.len() > 1 {
            f.molecule = f.molecule.min(molecules.len() - 1);
            egui::ComboBox::from_id_salt(("zone-mol", volume)).selected_text(molecules[f.molecule].clone()).show_ui(ui, |ui| {
                for (j, m) in molecules.iter().enumerate() {
                    ui.selectable_value(&mut f.molecule, j, m);
                }
            });
        }
        if ui.button("apply").clicked() {
            out = Some(ZoneRequest::Apply(Zone { molecule: f.molecule, selection: f.selection.trim().to_string(), distance: f.distance }));
        }
        if ui.add_enabled(zoned.is_some(), egui::Button::new("clear")).on_hover_text("Show the whole volume again").clicked() {
            out = Some(ZoneRequest::Clear);
        }
    });
    if let Some(z) = zoned {
        ui.weak(format!("zoned: within {} Å of {:?}", z.distance, z.selection));
    }
    ui.data_mut(|d| d.insert_temp(id, f));
    out
}

impl ViewerApp {
    /// Applies or clears the zone of volume `volume`.
    pub(crate) fn zone_request(&mut self, volume: usize, req: ZoneRequest) {
        // An original kept for a volume that is no longer there (another scene) is dropped.
        let scene = &self.scene;
        self.zone_originals.retain(|(v, o)| scene.volumes.get(*v).is_some_and(|c| c.dims == o.dims && c.name == o.name && c.zone.is_some()));
        match req {
            ZoneRequest::Apply(z) => {
                // Always from the unmasked voxels.
                if let Some(k) = self.zone_originals.iter().position(|(v, _)| *v == volume) {
                    self.scene.volumes[volume] = self.zone_originals[k].1.clone();
                } else if let Some(v) = self.scene.volumes.get(volume) {
                    self.zone_originals.push((volume, v.clone()));
                }
                let t0 = std::time::Instant::now();
                match vrt_core::zone::apply(&mut self.scene, volume, &z) {
                    Ok(()) => self.toast(format!("zone {} Å around {:?}: {:.0} ms", z.distance, z.selection, t0.elapsed().as_secs_f64() * 1e3)),
                    Err(e) => self.error(format!("{e}")),
                }
            }
            ZoneRequest::Clear => {
                if let Some(k) = self.zone_originals.iter().position(|(v, _)| *v == volume) {
                    let (_, v) = self.zone_originals.remove(k);
                    self.scene.volumes[volume] = v;
                }
            }
        }
    }
}
