//! The 2D slice view (issue 29): axial, coronal and sagittal slices of one volume, sampled on the
//! CPU (`vrt_core::slice`) and shown in a window, through the volume's transfer-function colours
//! or a grey window (level / width), with a slider per plane and thick slabs (max or mean).
//! Medical data (NRRD in LPS, RAS or LAS space) is shown in the radiological layout with
//! anterior up; the edges carry their anatomical labels.

use egui::{Color32, Sense};
use vrt_core::slice::{self, Shading, SlabMode, SliceSpec, View};

use crate::slice_state::{plane, planes_of, Key, SliceShading};
use crate::state::ViewerApp;

/// Draws the slice window when it is open.
pub fn slice_window(app: &mut ViewerApp, ctx: &egui::Context) {
    if !app.slice_view.open {
        return;
    }
    let mut open = true;
    let n = app.scene.volume_instances.len();
    egui::Window::new("Slices").open(&mut open).default_width(360.0).show(ctx, |ui| {
        if n == 0 {
            ui.weak("No volume loaded.");
            return;
        }
        let sv = &mut app.slice_view;
        sv.instance = sv.instance.min(n - 1);
        let scene = &app.scene;
        let vi = &scene.volume_instances[sv.instance];
        let Some(vol) = scene.volumes.get(vi.volume) else { return };
        ui.horizontal_wrapped(|ui| {
            egui::ComboBox::from_id_salt("slice-volume").selected_text(format!("{} ({})", vol.name, sv.instance)).show_ui(ui, |ui| {
                for (i, v) in scene.volume_instances.iter().enumerate() {
                    let name = scene.volumes.get(v.volume).map(|v| v.name.as_str()).unwrap_or("?");
                    ui.selectable_value(&mut sv.instance, i, format!("{name} ({i})"));
                }
            });
            for v in View::ALL {
                ui.selectable_value(&mut sv.view, v, v.name());
            }
        });
        // A slider per plane; a new volume starts in the middle.
        for v in View::ALL {
            let count = slice::slice_count(vol, v);
            let k = &mut sv.index[plane(v)];
            if *k >= count {
                *k = count / 2;
            }
            ui.horizontal(|ui| {
                ui.label(format!("{:>8}", v.name()));
                if ui.add(egui::Slider::new(k, 0..=count.saturating_sub(1)).integer()).changed() {
                    sv.view = v;
                }
            });
        }
        ui.horizontal_wrapped(|ui| {
            ui.label("slab");
            ui.add(egui::DragValue::new(&mut sv.thickness).update_while_editing(false).range(1..=256).suffix(" slices"));
            ui.selectable_value(&mut sv.mode, SlabMode::Max, "max");
            ui.selectable_value(&mut sv.mode, SlabMode::Mean, "mean");
        });
        ui.horizontal_wrapped(|ui| {
            let mut grey = matches!(sv.shading, SliceShading::Grey { .. });
            if ui.radio_value(&mut grey, false, "colour map").clicked() {
                sv.shading = SliceShading::Colours;
            }
            if ui.radio_value(&mut grey, true, "grey window").clicked() && !matches!(sv.shading, SliceShading::Grey { .. }) {
                let (lo, hi) = (vol.stats.min, vol.stats.max);
                sv.shading = SliceShading::Grey { level: 0.5 * (lo + hi), width: (hi - lo).max(1e-6) };
            }
            if let SliceShading::Grey { level, width } = &mut sv.shading {
                let speed = ((vol.stats.max - vol.stats.min) / 500.0).max(1e-6);
                ui.add(egui::DragValue::new(level).update_while_editing(false).speed(speed).prefix("level "));
                ui.add(egui::DragValue::new(width).update_while_editing(false).speed(speed).range(1e-6..=f32::MAX).prefix("width "));
            }
        });
        ui.checkbox(&mut sv.in_3d, "show planes in 3D").on_hover_text(
            "Draw the three planes at these slices in the 3D view too, depth-correct with the other objects \
             (untick DVR in the volume's representation to see only the planes)",
        );
        let key = Key {
            instance: sv.instance,
            generation: app.generation,
            spec: [sv.index[plane(sv.view)], sv.thickness, 0],
            view: sv.view,
            mode: sv.mode,
            shading: sv.shading,
            transfer: vi.transfer.clone(),
        };
        if sv.key.as_ref() != Some(&key) {
            let spec = SliceSpec { view: sv.view, index: sv.index[plane(sv.view)], thickness: sv.thickness.max(1), mode: sv.mode };
            match slice::extract(vol, &spec) {
                Ok(s) => {
                    let shading = match sv.shading {
                        SliceShading::Colours => Shading::Transfer(&vi.transfer),
                        SliceShading::Grey { level, width } => Shading::Window { level, width },
                    };
                    let img = egui::ColorImage::from_rgba_unmultiplied([s.width as usize, s.height as usize], &s.rgba8(&shading));
                    match &mut sv.texture {
                        Some(t) => t.set(img, egui::TextureOptions::NEAREST),
                        None => sv.texture = Some(ui.ctx().load_texture("vrt-slice", img, egui::TextureOptions::NEAREST)),
                    }
                    sv.aspect = (s.width as f32 * s.pixel_size[0]) / (s.height as f32 * s.pixel_size[1]).max(1e-12);
                    sv.labels = s.frame.labels;
                    sv.error = None;
                }
                Err(e) => sv.error = Some(e.to_string()),
            }
            sv.key = Some(key);
        }
        if let Some(e) = &sv.error {
            ui.colored_label(Color32::LIGHT_RED, e);
        }
        if let Some(t) = &sv.texture {
            let w = ui.available_width().max(64.0);
            let h = (w / sv.aspect.max(1e-3)).min(ui.ctx().content_rect().height() * 0.6);
            let w = h * sv.aspect;
            let (rect, _) = ui.allocate_exact_size(egui::vec2(w, h), Sense::hover());
            let painter = ui.painter_at(rect);
            painter.image(t.id(), rect, egui::Rect::from_min_max(egui::pos2(0.0, 0.0), egui::pos2(1.0, 1.0)), Color32::WHITE);
            let [l, r, top, bottom] = sv.labels;
            let font = egui::FontId::proportional(13.0);
            let c = Color32::from_rgb(255, 220, 90);
            painter.text(rect.left_center() + egui::vec2(3.0, 0.0), egui::Align2::LEFT_CENTER, l, font.clone(), c);
            painter.text(rect.right_center() - egui::vec2(3.0, 0.0), egui::Align2::RIGHT_CENTER, r, font.clone(), c);
            painter.text(rect.center_top() + egui::vec2(0.0, 2.0), egui::Align2::CENTER_TOP, top, font.clone(), c);
            painter.text(rect.center_bottom() - egui::vec2(0.0, 2.0), egui::Align2::CENTER_BOTTOM, bottom, font, c);
        }
    });
    if !open {
        app.slice_view.open = false;
    }
    sync_planes(app);
}

/// Keeps the scene's planes of the slice view's volume in step with the view (added, moved or
/// removed when "show planes in 3D" changes; the renderer prepares the scene again).
fn sync_planes(app: &mut ViewerApp) {
    let k = app.slice_view.instance;
    let Some(vi) = app.scene.volume_instances.get(k) else { return };
    let Some(vol) = app.scene.volumes.get(vi.volume) else { return };
    let have = app.scene.planes.iter().find(|p| p.volume_instance == k).map(|p| &p.planes);
    if app.slice_view.in_3d {
        let want = planes_of(&app.slice_view, vol);
        if have != Some(&want) {
            if let Err(e) = vrt_core::planes::add(&mut app.scene, k, want) {
                app.slice_view.error = Some(e.to_string());
            }
        }
    } else if have.is_some() {
        vrt_core::planes::remove(&mut app.scene, k);
    }
}
