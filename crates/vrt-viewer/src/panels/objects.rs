//! Scene objects: every volume, mesh and molecule instance with a visibility toggle, translation
//! and uniform scale, and removal; molecules also get their representations (style, colouring,
//! selection, opacity, radii) and the choice of biological assembly; then the scene-wide
//! clipping planes (`panels::clipping`).

use egui::Color32;
use glam::{Mat4, Vec3};

use crate::scene_util::{match_reference, scale_about, size_mismatch, uniform_scale, ObjectRef};
use crate::state::ViewerApp;
use vrt_core::{Filter, SigmaUnit};

/// Translation and uniform-scale editors for one transform; `local_centre` is the object's
/// centre before the transform. Returns true on change.
fn transform_ui(ui: &mut egui::Ui, t: &mut Mat4, local_centre: Vec3, speed: f32) -> bool {
    let mut changed = false;
    super::fit::row(ui, |ui| {
        ui.label("move");
        for (axis, name) in [(0usize, "x "), (1, "y "), (2, "z ")] {
            let mut v = t.w_axis[axis];
            if ui.add(egui::DragValue::new(&mut v).update_while_editing(false).speed(speed).prefix(name).max_decimals(3)).changed() && v.is_finite() {
                t.w_axis[axis] = v;
                changed = true;
            }
        }
    });
    super::fit::row(ui, |ui| {
        ui.label("scale");
        let s0 = uniform_scale(t);
        let mut s = s0;
        if ui.add(egui::DragValue::new(&mut s).update_while_editing(false).speed((s0 * 0.005).max(1e-5)).range(1e-4..=1e6).max_decimals(4)).changed()
            && s > 0.0
            && s0 > 0.0
        {
            let c = t.transform_point3(local_centre);
            *t = scale_about(t, c, s / s0);
            changed = true;
        }
        if ui.small_button("×½").clicked() {
            *t = scale_about(t, t.transform_point3(local_centre), 0.5);
            changed = true;
        }
        if ui.small_button("×2").clicked() {
            *t = scale_about(t, t.transform_point3(local_centre), 2.0);
            changed = true;
        }
    });
    changed
}

/// The "filtered copy" row of a volume instance: the filter and its parameter, and the button
/// that makes the copy (kept in egui memory per instance). Returns the filter when clicked.
fn filter_ui(ui: &mut egui::Ui, instance: usize) -> Option<Filter> {
    let id = egui::Id::unique(("vrt-filter-choice", instance));
    let (mut kind, mut sigma, mut world): (usize, f32, bool) = ui.data_mut(|d| d.get_temp(id)).unwrap_or((0, 1.0, false));
    let names = ["Gaussian", "median 3x3x3", "bin 2", "bin 4", "invert", "normalise"];
    let mut make = false;
    super::fit::row(ui, |ui| {
        egui::ComboBox::from_id_salt(("filter-kind", instance)).selected_text(names[kind]).show_ui(ui, |ui| {
            for (k, n) in names.iter().enumerate() {
                ui.selectable_value(&mut kind, k, *n);
            }
        });
        if kind == 0 {
            ui.add(egui::DragValue::new(&mut sigma).update_while_editing(false).speed(0.05).range(0.05..=64.0).prefix("σ "));
            ui.checkbox(&mut world, "world units").on_hover_text("Sigma in world units (e.g. Å) instead of voxels");
        }
        make = ui.button("filtered copy").on_hover_text("Make a new volume filtered from this one (in the background); this one is hidden").clicked();
    });
    ui.data_mut(|d| d.insert_temp(id, (kind, sigma, world)));
    make.then_some(match kind {
        0 => Filter::Gaussian { sigma, unit: if world { SigmaUnit::World } else { SigmaUnit::Voxels } },
        1 => Filter::Median3,
        2 => Filter::Bin(2),
        3 => Filter::Bin(4),
        4 => Filter::Invert,
        _ => Filter::Normalise,
    })
}

pub fn objects_panel(app: &mut ViewerApp, ui: &mut egui::Ui) {
    ui.heading("Scene");
    let size = app.scene.bounds().map(|(lo, hi)| (hi - lo).length()).unwrap_or(1.0).max(1e-3);
    let speed = size / 300.0;
    let mut remove_volume = None;
    let mut remove_mesh = None;
    let mut frame = None;
    let mut scale_mesh = None;
    let mut filter = None;
    if app.scene.volume_instances.is_empty() && app.scene.mesh_instances.is_empty() && app.scene.molecule_instances.is_empty() {
        ui.weak("(empty)");
    }
    // Objects of very different sizes: the small one is invisible in a view that fits the big.
    let mismatch = size_mismatch(&app.scene);
    if let Some(m) = mismatch {
        egui::Frame::group(ui.style()).fill(Color32::from_rgb(70, 50, 20)).show(ui, |ui| {
            ui.colored_label(
                Color32::from_rgb(255, 200, 90),
                format!(
                    "Warning: {} is {:.0}x larger than {}: units differ (metres and Å?). Use 'frame' to look at one object.",
                    m.largest, m.ratio, m.smallest
                ),
            );
            if let ObjectRef::Mesh(i) = m.smallest {
                if let Some(r) = match_reference(&app.scene, i) {
                    if ui
                        .button(format!("Scale {} to match {r}", m.smallest))
                        .on_hover_text("Uniform scale about its centre, then centred on the other object")
                        .clicked()
                    {
                        scale_mesh = Some((i, r));
                    }
                }
            } else if let ObjectRef::Mesh(i) = m.largest {
                if let Some(r) = match_reference(&app.scene, i) {
                    if ui
                        .button(format!("Scale {} to match {r}", m.largest))
                        .on_hover_text("Uniform scale about its centre, then centred on the other object")
                        .clicked()
                    {
                        scale_mesh = Some((i, r));
                    }
                }
            }
        });
    }
    if app.size_warning_logged != mismatch.map(|m| (m.largest, m.smallest)) {
        app.size_warning_logged = mismatch.map(|m| (m.largest, m.smallest));
        if let Some(m) = mismatch {
            app.info(format!("size warning: {} is {:.0}x larger than {}", m.largest, m.ratio, m.smallest));
        }
    }
    for i in 0..app.scene.volume_instances.len() {
        let scene = &mut app.scene;
        let vi = &mut scene.volume_instances[i];
        let Some(v) = scene.volumes.get(vi.volume) else { continue };
        let c = v.world_corners().iter().fold(Vec3::ZERO, |a, &p| a + p) / 8.0;
        let title = format!("{} ({}x{}x{} {})", v.name, v.dims[0], v.dims[1], v.dims[2], v.data.voxel_type().name());
        egui::CollapsingHeader::new(format!("volume {i}")).id_salt(("vol", i)).default_open(true).show(ui, |ui| {
            super::fit::row(ui, |ui| {
                ui.checkbox(&mut vi.visible, "").on_hover_text("visible");
                // Buttons first: a long name must not push them out of a narrow panel.
                if ui.small_button("frame").on_hover_text("Point the camera at this object and fit it to the view").clicked() {
                    frame = Some(ObjectRef::Volume(i));
                }
                if ui.small_button("remove").clicked() {
                    remove_volume = Some(i);
                }
                ui.label(&title).on_hover_text(format!(
                    "{}\nvalues {:.4} .. {:.4}, mean {:.4}, rms {:.4}\n{}",
                    v.format,
                    v.stats.min,
                    v.stats.max,
                    v.stats.mean,
                    v.stats.rms,
                    v.source.as_ref().map(|p| p.display().to_string()).unwrap_or_else(|| "built in".into())
                ));
            });
            transform_ui(ui, &mut vi.transform, c, speed);
            if let Some(f) = filter_ui(ui, i) {
                filter = Some((i, f));
            }
        });
    }
    if let Some((i, f)) = filter {
        app.filtered_copy(i, vec![f]);
    }
    for i in 0..app.scene.mesh_instances.len() {
        let scene = &mut app.scene;
        let mi = &mut scene.mesh_instances[i];
        let Some(m) = scene.meshes.get(mi.mesh) else { continue };
        let c = m.bounds().map(|(lo, hi)| (lo + hi) * 0.5).unwrap_or(Vec3::ZERO);
        let title = format!("{} ({} triangles)", m.name, m.triangle_count());
        egui::CollapsingHeader::new(format!("mesh {i}")).id_salt(("mesh", i)).default_open(true).show(ui, |ui| {
            super::fit::row(ui, |ui| {
                ui.checkbox(&mut mi.visible, "").on_hover_text("visible");
                // Buttons first: a long name must not push them out of a narrow panel.
                if ui.small_button("frame").on_hover_text("Point the camera at this object and fit it to the view").clicked() {
                    frame = Some(ObjectRef::Mesh(i));
                }
                if ui.small_button("remove").clicked() {
                    remove_mesh = Some(i);
                }
                ui.label(&title).on_hover_text(m.source.as_ref().map(|p| p.display().to_string()).unwrap_or_else(|| "built in".into()));
            });
            transform_ui(ui, &mut mi.transform, c, speed);
            let mut opacity = mi.material_override.map(|m| m.opacity).unwrap_or_else(|| m.materials.first().map(|m| m.opacity).unwrap_or(1.0));
            super::fit::row(ui, |ui| {
                ui.label("opacity");
                if ui.add(egui::Slider::new(&mut opacity, 0.0..=1.0)).changed() {
                    let mut mat = mi.material_override.unwrap_or_else(|| m.materials.first().copied().unwrap_or_default());
                    mat.opacity = opacity;
                    mi.material_override = Some(mat);
                }
                if mi.material_override.is_some() && ui.small_button("reset").on_hover_text("use the mesh's own materials").clicked() {
                    mi.material_override = None;
                }
            });
        });
    }
    let mut remove_molecule = None;
    let mut changed_molecule = false;
    let volume_names: Vec<String> = app.scene.volumes.iter().map(|v| v.name.clone()).collect();
    for i in 0..app.scene.molecule_instances.len() {
        let scene = &mut app.scene;
        let mi = &mut scene.molecule_instances[i];
        let Some(m) = scene.molecules.get(mi.molecule) else { continue };
        let c = m.bounds().map(|(lo, hi)| (lo + hi) * 0.5).unwrap_or(Vec3::ZERO);
        let copies = m.assembly_operators(mi.assembly.as_deref()).map(|o| o.len()).unwrap_or(1);
        let title =
            format!("{} ({} atoms, {} bonds{})", m.name, m.atoms.len(), m.bonds.len(), if copies > 1 { format!(", {copies} copies") } else { String::new() });
        egui::CollapsingHeader::new(format!("molecule {i}")).id_salt(("mol", i)).default_open(true).show(ui, |ui| {
            super::fit::row(ui, |ui| {
                changed_molecule |= ui.checkbox(&mut mi.visible, "").on_hover_text("visible").changed();
                if ui.small_button("frame").on_hover_text("Point the camera at this object and fit it to the view").clicked() {
                    frame = Some(ObjectRef::Molecule(i));
                }
                if ui.small_button("remove").clicked() {
                    remove_molecule = Some(i);
                }
                ui.label(&title).on_hover_text(m.source.as_ref().map(|p| p.display().to_string()).unwrap_or_else(|| "made in memory".into()));
            });
            changed_molecule |= transform_ui(ui, &mut mi.transform, c, speed);
            if !m.assemblies.is_empty() {
                super::fit::row(ui, |ui| {
                    ui.label("assembly");
                    let current = mi.assembly.clone().unwrap_or_else(|| "as stored".into());
                    egui::ComboBox::from_id_salt(("assembly", i)).selected_text(current).show_ui(ui, |ui| {
                        changed_molecule |= ui.selectable_value(&mut mi.assembly, None, "as stored").changed();
                        for a in &m.assemblies {
                            changed_molecule |=
                                ui.selectable_value(&mut mi.assembly, Some(a.id.clone()), format!("{} ({} copies)", a.id, a.operators.len())).changed();
                        }
                    });
                });
            }
            changed_molecule |= representations_ui(ui, i, &mut mi.representations, &volume_names);
        });
    }
    // (A change shows in the scene signature, which triggers the new upload.)
    let _ = changed_molecule;
    // Trajectory playback of each molecule with frames (panels/trajectory.rs).
    // A new frame also rebuilds that molecule's cartoons and surfaces at the next upload.
    for k in 0..app.scene.molecules.len() {
        let before = app.scene.molecules[k].frame;
        if let Err(e) = crate::panels::trajectory::trajectory_ui(ui, k, &mut app.scene.molecules[k]) {
            app.error(e);
        }
        if app.scene.molecules[k].frame != before {
            app.derived.update_for_frame(&app.scene, k);
        }
    }
    // Scene-wide clipping planes (rewritten in place by `Renderer::update`).
    ui.add_space(4.0);
    crate::panels::clipping::scene_clip_ui(ui, &mut app.scene);
    if let Some(i) = remove_molecule {
        app.remove_molecule_instance(i);
    }
    if let Some(o) = frame {
        app.frame_object(o);
    }
    if let Some((i, r)) = scale_mesh {
        app.scale_mesh_to_match(i, r);
    }
    if let Some(i) = remove_volume {
        app.remove_volume_instance(i);
    }
    if let Some(i) = remove_mesh {
        app.remove_mesh_instance(i);
    }
}

/// Style, colouring, selection and opacity of each representation of molecule instance `mol`,
/// with add and remove. Returns true on change. A selection is applied when it parses (the
/// error is shown beside the field otherwise).
fn representations_ui(ui: &mut egui::Ui, mol: usize, reps: &mut Vec<vrt_core::Representation>, volumes: &[String]) -> bool {
    use vrt_core::molecule::{ColorBy, Selection, Style};
    let mut changed = false;
    let mut remove = None;
    let n = reps.len();
    for (k, r) in reps.iter_mut().enumerate() {
        ui.separator();
        super::fit::row(ui, |ui| {
            let before = r.style;
            egui::ComboBox::from_id_salt(("style", mol, k)).selected_text(r.style.name()).show_ui(ui, |ui| {
                for st in super::molecules::STYLES {
                    ui.selectable_value(&mut r.style, st, st.name());
                }
            });
            if r.style != before {
                // A new style starts from its own radii.
                r.atom_scale = r.style.default_atom_scale();
                r.bond_radius = r.style.default_bond_radius();
                changed = true;
            }
            let name = match &r.color {
                ColorBy::Uniform(_) => "uniform".to_string(),
                other => other.name(),
            };
            egui::ComboBox::from_id_salt(("color", mol, k)).selected_text(name).show_ui(ui, |ui| {
                for (label, c) in super::molecules::color_schemes() {
                    changed |= ui.selectable_value(&mut r.color, c, label).changed();
                }
                if ui.selectable_label(matches!(r.color, ColorBy::Uniform(_)), "uniform").clicked() && !matches!(r.color, ColorBy::Uniform(_)) {
                    r.color = ColorBy::Uniform([0.8, 0.8, 0.8]);
                    changed = true;
                }
            });
            if let ColorBy::Uniform(c) = &mut r.color {
                changed |= ui.color_edit_button_rgb(c).changed();
            }
            if n > 1 && ui.small_button("remove").clicked() {
                remove = Some(k);
            }
        });
        super::fit::row(ui, |ui| {
            ui.label("atoms");
            let id = egui::Id::unique(("vrt-molecule-selection", mol, k));
            let mut text: String = ui.data_mut(|d| d.get_temp::<String>(id)).unwrap_or_else(|| r.selection.as_str().to_string());
            let resp = ui.add(egui::TextEdit::singleline(&mut text).desired_width(140.0).hint_text("e.g. protein, not water, chain A"));
            if resp.changed() {
                ui.data_mut(|d| d.insert_temp(id, text.clone()));
            }
            if resp.lost_focus() || ui.input(|i| i.key_pressed(egui::Key::Enter)) && resp.has_focus() {
                match Selection::parse(&text) {
                    Ok(sel) if sel != r.selection => {
                        r.selection = sel;
                        changed = true;
                    }
                    Ok(_) => {}
                    Err(e) => {
                        ui.data_mut(|d| d.insert_temp(id.with("err"), e.reason.clone()));
                    }
                }
            }
            if let Some(err) = ui.data(|d| d.get_temp::<String>(id.with("err"))) {
                if Selection::parse(&text).is_err() {
                    ui.colored_label(Color32::from_rgb(255, 120, 90), err).on_hover_text(text.clone());
                }
            }
        });
        super::fit::row(ui, |ui| {
            ui.label("opacity");
            changed |= ui.add(egui::Slider::new(&mut r.material.opacity, 0.0..=1.0)).changed();
        });
        changed |= super::molecules::surface_ui(ui, mol, k, r, volumes);
        super::fit::row(ui, |ui| {
            if matches!(r.style, Style::Cartoon | Style::Surface) {
                return;
            }
            if r.style != Style::Licorice {
                ui.label("atoms ×");
                changed |= ui
                    .add(egui::DragValue::new(&mut r.atom_scale).update_while_editing(false).speed(0.01).range(if r.style == Style::SpaceFilling {
                        0.05..=3.0
                    } else {
                        0.0..=3.0
                    }))
                    .changed();
            }
            if r.style != Style::SpaceFilling {
                ui.label("bonds Å");
                changed |= ui.add(egui::DragValue::new(&mut r.bond_radius).update_while_editing(false).speed(0.005).range(0.02..=2.0)).changed();
            }
        });
    }
    if let Some(k) = remove {
        reps.remove(k);
        changed = true;
    }
    if ui.small_button("add representation").on_hover_text("e.g. licorice for the ligand over a translucent space-filling protein").clicked() {
        let mut r = vrt_core::Representation::new(Style::Licorice);
        r.selection = Selection::parse("ligand").expect("valid");
        reps.push(r);
        changed = true;
    }
    changed
}
