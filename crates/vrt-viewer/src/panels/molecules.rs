//! Molecule representation choices the objects panel offers: the style list (cartoon and
//! surface included), the colour schemes, and the Gaussian surface's settings (grid spacing,
//! radius scale, level, colour by a volume of the scene). A change re-derives the cartoon or
//! surface at the next upload (`vrt_core::molecule::derived::DerivedGeometry` compares the
//! representations).

use vrt_core::colormap::ColorMap;
use vrt_core::molecule::{ColorBy, Representation, Style};
use vrt_core::ColorByVolume;

/// Every style, in the order the chooser lists them.
pub const STYLES: [Style; 5] = [Style::Cartoon, Style::SpaceFilling, Style::BallAndStick, Style::Licorice, Style::Surface];

/// Colour schemes besides uniform, with their labels.
pub fn color_schemes() -> [(&'static str, ColorBy); 6] {
    [
        ("element", ColorBy::Element),
        ("chain", ColorBy::Chain),
        ("residue", ColorBy::ResidueType),
        ("b-factor", ColorBy::BFactor),
        ("secondary structure", ColorBy::SecondaryStructure),
        ("rainbow (N to C)", ColorBy::Rainbow),
    ]
}

/// The surface style's settings of representation `k` of molecule `mol`; `volumes` names the
/// scene's volumes (for colouring the surface by one). Returns true on change.
pub fn surface_ui(ui: &mut egui::Ui, mol: usize, k: usize, r: &mut Representation, volumes: &[String]) -> bool {
    if r.style != Style::Surface {
        return false;
    }
    let mut changed = false;
    let p = &mut r.surface;
    super::fit::row(ui, |ui| {
        ui.label("grid Å");
        changed |= ui
            .add(egui::DragValue::new(&mut p.spacing).update_while_editing(false).speed(0.01).range(0.2..=4.0))
            .on_hover_text("Grid spacing of the Gaussian density: finer is rounder and slower (0.5 Å: 2.7% radius error, 1 Å: 15%)")
            .changed();
        ui.label("width ×");
        changed |= ui
            .add(egui::DragValue::new(&mut p.radius_scale).update_while_editing(false).speed(0.01).range(0.2..=3.0))
            .on_hover_text("Gaussian width as a multiple of each atom's van der Waals radius")
            .changed();
        ui.label("level");
        changed |= ui
            .add(egui::DragValue::new(&mut p.level).update_while_editing(false).speed(0.01).range(0.01..=0.99))
            .on_hover_text("The density the surface is drawn at (lower: fatter)")
            .changed();
    });
    super::fit::row(ui, |ui| {
        ui.label("colour by volume");
        let current = p.color_by.map_or("none".to_string(), |c| volumes.get(c.volume).cloned().unwrap_or_else(|| format!("volume {}", c.volume)));
        egui::ComboBox::from_id_salt(("surface-color-by", mol, k)).selected_text(current).show_ui(ui, |ui| {
            if ui.selectable_label(p.color_by.is_none(), "none").clicked() && p.color_by.is_some() {
                p.color_by = None;
                changed = true;
            }
            for (v, name) in volumes.iter().enumerate() {
                if ui.selectable_label(p.color_by.is_some_and(|c| c.volume == v), name).clicked() {
                    p.color_by = Some(ColorByVolume { volume: v, map: ColorMap::BlueWhiteRed, range: None });
                    changed = true;
                }
            }
        });
        if let Some(c) = &mut p.color_by {
            egui::ComboBox::from_id_salt(("surface-color-map", mol, k)).selected_text(c.map.name()).show_ui(ui, |ui| {
                for m in ColorMap::ALL {
                    changed |= ui.selectable_value(&mut c.map, m, m.name()).changed();
                }
            });
        }
    });
    if let Some(c) = &mut p.color_by {
        super::fit::row(ui, |ui| {
            let mut on = c.range.is_some();
            if ui.checkbox(&mut on, "range").on_hover_text("Off: the colouring volume's whole value range").changed() {
                c.range = on.then_some([-5.0, 5.0]);
                changed = true;
            }
            if let Some(rg) = &mut c.range {
                changed |= ui.add(egui::DragValue::new(&mut rg[0]).update_while_editing(false).speed(0.05)).changed();
                changed |= ui.add(egui::DragValue::new(&mut rg[1]).update_while_editing(false).speed(0.05)).changed();
                if rg[1] <= rg[0] {
                    rg[1] = rg[0] + 1e-3;
                }
            }
        });
    }
    changed
}
