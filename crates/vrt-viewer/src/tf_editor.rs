//! Transfer-function editor widget: the volume's value histogram (log counts) drawn with the egui
//! painter, the opacity curve through the control points, a colour strip, and draggable control
//! points (x = value, y = opacity). Click on empty space adds a point, right-click or
//! double-click deletes one; the selected point's colour, value, opacity and (path tracer)
//! albedo are edited below.

use egui::{pos2, vec2, Color32, Rect, Sense, Stroke, StrokeKind};
use vrt_core::{ControlPoint, Preset, TransferFunction, VolumeStats};

use crate::loader::Histogram;

/// Pick radius for control points, in points.
const PICK_RADIUS: f32 = 9.0;

/// Pixels of vertical pointer travel before a drag starts changing the opacity (a horizontal
/// drag keeps the opacity exactly).
const OPACITY_DEAD_ZONE: f32 = 4.0;
/// Opacities dragged to within this many pixels of the bottom become exactly 0.
const SNAP_TO_ZERO_PX: f32 = 4.0;
/// The opacity-scale slider's range (logarithmic).
const OPACITY_SCALE_RANGE: (f32, f32) = (0.01, 10.0);

#[derive(Clone, Default)]
struct EditState {
    selected: Option<usize>,
    dragging: Option<usize>,
    /// The dragged point's value and opacity, and the pointer position, when the drag began.
    drag_origin: Option<(f32, f32, egui::Pos2)>,
}

/// The opacity of a point dragged vertically by `dy` pixels (down positive) from opacity `a0` in
/// a plot `height` pixels tall: unchanged within the dead zone, exactly 0 near the bottom.
pub fn dragged_opacity(a0: f32, dy: f32, height: f32) -> f32 {
    if dy.abs() <= OPACITY_DEAD_ZONE || height.is_nan() || height <= 0.0 {
        return a0;
    }
    let above_bottom = a0.clamp(0.0, 1.0) * height - dy;
    if above_bottom <= SNAP_TO_ZERO_PX {
        0.0
    } else {
        (above_bottom / height).clamp(0.0, 1.0)
    }
}

/// A logarithmic slider for the opacity scale: equal pointer travel multiplies the scale by the
/// same factor (three decades over the slider), with the value typed or reset to 1 beside it.
fn opacity_scale_slider(ui: &mut egui::Ui, scale: &mut f32) -> bool {
    let (lo, hi) = OPACITY_SCALE_RANGE;
    let mut e = scale.clamp(lo, hi).log10();
    let mut changed = false;
    crate::panels::fit::row(ui, |ui| {
        ui.label("Opacity scale");
        let r = ui.add(egui::Slider::new(&mut e, lo.log10()..=hi.log10()).show_value(false));
        if r.changed() {
            // Two significant digits, so that slider positions give round numbers.
            let v = 10f32.powf(e);
            let m = 10f32.powf(v.log10().floor() - 1.0);
            *scale = ((v / m).round() * m).clamp(lo, hi);
            changed = true;
        }
        changed |= ui.add(egui::DragValue::new(scale).update_while_editing(false).range(0.0..=hi).speed(0.01).max_decimals(3)).changed();
        if ui.small_button("×1").on_hover_text("Opacity scale 1").clicked() && *scale != 1.0 {
            *scale = 1.0;
            changed = true;
        }
    });
    changed
}

/// Colour of a straight RGB triple as shown by egui (vrt writes these values straight to 8 bits).
pub fn to_color32(rgb: [f32; 3], a: f32) -> Color32 {
    let c = |x: f32| (x.clamp(0.0, 1.0) * 255.0).round() as u8;
    Color32::from_rgba_unmultiplied(c(rgb[0]), c(rgb[1]), c(rgb[2]), c(a))
}

/// Edits `[f32; 3]` colour values as display (sRGB-encoded) bytes, matching how vrt shows them.
pub fn color_edit(ui: &mut egui::Ui, rgb: &mut [f32; 3]) -> bool {
    let mut b = rgb.map(|x| (x.clamp(0.0, 1.0) * 255.0).round() as u8);
    let before = b;
    ui.color_edit_button_srgb(&mut b);
    if b != before {
        *rgb = b.map(|x| x as f32 / 255.0);
        true
    } else {
        false
    }
}

/// Value range shown on the x axis: the data range united with the function's domain.
pub fn display_range(tf: &TransferFunction, hist: Option<&Histogram>) -> (f32, f32) {
    let (mut lo, mut hi) = tf.domain();
    if let Some(h) = hist {
        lo = lo.min(h.lo);
        hi = hi.max(h.hi);
    }
    if hi.is_nan() || hi <= lo {
        hi = lo + 1.0;
    }
    (lo, hi)
}

/// Shows the editor; returns true when `tf` changed.
pub fn tf_editor(ui: &mut egui::Ui, id_salt: usize, tf: &mut TransferFunction, hist: Option<&Histogram>, stats: &VolumeStats) -> bool {
    let id = ui.make_persistent_id(("tf-editor", id_salt));
    let mut st: EditState = ui.data_mut(|d| d.get_temp::<EditState>(id)).unwrap_or_default();
    let mut changed = false;

    crate::panels::fit::row(ui, |ui| {
        ui.label("Preset:");
        for (name, p) in [("Grey", Preset::Grey), ("Density", Preset::Density), ("Diverging", Preset::Diverging)] {
            if ui.button(name).on_hover_text("Replaces every point and resets the opacity scale to 1").clicked() {
                // A preset owns every parameter: points, level, width and opacity scale.
                *tf = TransferFunction::preset(p, stats);
                st.selected = None;
                st.dragging = None;
                changed = true;
            }
        }
    });
    changed |= opacity_scale_slider(ui, &mut tf.opacity_scale);

    // --- canvas ---
    let width = ui.available_width().max(120.0);
    let (rect, resp) = ui.allocate_exact_size(vec2(width, 130.0), Sense::click_and_drag());
    let strip_h = 10.0;
    let plot = Rect::from_min_max(rect.min + vec2(4.0, 4.0), pos2(rect.max.x - 4.0, rect.max.y - strip_h - 6.0));
    let strip = Rect::from_min_max(pos2(plot.min.x, rect.max.y - strip_h - 2.0), pos2(plot.max.x, rect.max.y - 2.0));
    let (vlo, vhi) = display_range(tf, hist);
    let to_x = |v: f32| plot.min.x + (v - vlo) / (vhi - vlo) * plot.width();
    let from_x = |x: f32| vlo + ((x - plot.min.x) / plot.width()).clamp(0.0, 1.0) * (vhi - vlo);
    let to_y = |a: f32| plot.max.y - a.clamp(0.0, 1.0) * plot.height();
    let from_y = |y: f32| ((plot.max.y - y) / plot.height()).clamp(0.0, 1.0);

    let painter = ui.painter_at(rect);
    painter.rect_filled(rect, 3.0, Color32::from_gray(24));
    // Histogram (log counts).
    if let Some(h) = hist {
        let max = h.bins.iter().copied().max().unwrap_or(0).max(1) as f32;
        let lmax = (1.0 + max).ln();
        let n = h.bins.len().max(1) as f32;
        for (i, &c) in h.bins.iter().enumerate() {
            if c == 0 {
                continue;
            }
            let v0 = h.lo + (h.hi - h.lo) * i as f32 / n;
            let v1 = h.lo + (h.hi - h.lo) * (i + 1) as f32 / n;
            let hgt = (1.0 + c as f32).ln() / lmax * plot.height();
            let r = Rect::from_min_max(pos2(to_x(v0), plot.max.y - hgt), pos2(to_x(v1).max(to_x(v0) + 1.0), plot.max.y));
            painter.rect_filled(r, 0.0, Color32::from_gray(70));
        }
    }
    // Colour strip and the opacity curve sampled from the function.
    let samples = 160;
    // The curve shows the control-point opacities (before the opacity scale).
    let raw = TransferFunction { points: tf.points.clone(), opacity_scale: 1.0 };
    let mut curve = Vec::with_capacity(samples + 1);
    for i in 0..samples {
        let v0 = vlo + (vhi - vlo) * i as f32 / samples as f32;
        let v1 = vlo + (vhi - vlo) * (i + 1) as f32 / samples as f32;
        let c = tf.eval(0.5 * (v0 + v1));
        painter.rect_filled(Rect::from_min_max(pos2(to_x(v0), strip.min.y), pos2(to_x(v1) + 0.5, strip.max.y)), 0.0, to_color32([c[0], c[1], c[2]], 1.0));
    }
    for i in 0..=samples {
        let v = vlo + (vhi - vlo) * i as f32 / samples as f32;
        let c = raw.eval(v);
        curve.push(pos2(to_x(v), to_y(c[3])));
    }
    painter.line(curve, Stroke::new(1.5, Color32::from_rgb(230, 230, 230)));
    painter.rect_stroke(plot, 0.0, Stroke::new(1.0, Color32::from_gray(60)), StrokeKind::Inside);
    // The x axis: the shown range's ends in data units.
    let short = |v: f32| match v.abs() {
        a if a >= 100.0 => format!("{v:.0}"),
        a if a >= 1.0 => format!("{v:.2}"),
        _ => format!("{v:.4}"),
    };
    crate::panels::fit::row(ui, |ui| {
        ui.small(short(vlo)).on_hover_text("Data value at the left edge");
        ui.with_layout(egui::Layout::right_to_left(egui::Align::Center), |ui| {
            ui.small(short(vhi)).on_hover_text("Data value at the right edge");
        });
    });

    // --- interaction ---
    let point_pos = |p: &ControlPoint| pos2(to_x(p.value), to_y(p.rgba[3]));
    let nearest = |pos: egui::Pos2, tf: &TransferFunction| -> Option<usize> {
        tf.points
            .iter()
            .enumerate()
            .map(|(i, p)| (i, point_pos(p).distance(pos)))
            .filter(|(_, d)| *d <= PICK_RADIUS)
            .min_by(|a, b| a.1.total_cmp(&b.1))
            .map(|(i, _)| i)
    };
    if resp.drag_started_by(egui::PointerButton::Primary) {
        let origin = ui.input(|i| i.pointer.press_origin()).or(resp.interact_pointer_pos());
        st.dragging = origin.and_then(|p| nearest(p, tf));
        st.drag_origin = st.dragging.zip(origin).map(|(i, o)| (tf.points[i].value, tf.points[i].rgba[3], o));
        if st.dragging.is_some() {
            st.selected = st.dragging;
        }
    }
    if let (Some(i), Some(pos), Some((v0, a0, o))) = (st.dragging, resp.interact_pointer_pos(), st.drag_origin) {
        if resp.dragged_by(egui::PointerButton::Primary) && i < tf.points.len() {
            // The point follows the pointer's travel from where the drag began (it does not jump
            // to the pointer), in value and in opacity. Small vertical travel leaves the opacity
            // exactly as it was, and opacities near the bottom become exactly 0: a horizontal
            // drag of a transparent point never leaves it at 0.009, which would fill the whole
            // box with haze.
            let lo = if i > 0 { tf.points[i - 1].value } else { f32::NEG_INFINITY };
            let hi = if i + 1 < tf.points.len() { tf.points[i + 1].value } else { f32::INFINITY };
            let d = pos - o;
            let v = (v0 + d.x / plot.width() * (vhi - vlo)).clamp(lo, hi);
            let a = dragged_opacity(a0, d.y, plot.height());
            let p = &mut tf.points[i];
            if p.value != v || p.rgba[3] != a {
                p.value = v;
                p.rgba[3] = a;
                changed = true;
            }
        }
    }
    if resp.drag_stopped() {
        st.dragging = None;
        st.drag_origin = None;
    }
    if resp.clicked() {
        if let Some(pos) = resp.interact_pointer_pos() {
            match nearest(pos, tf) {
                Some(i) => st.selected = Some(i),
                None if plot.contains(pos) => {
                    // Add a point with the colour the function has there.
                    let v = from_x(pos.x);
                    let c = tf.eval(v);
                    let a = from_y(pos.y);
                    let idx = tf.points.partition_point(|p| p.value <= v);
                    // Its albedo where the function's is its points' own there (none where it
                    // leans on the volume's).
                    let [own, w] = tf.albedo_mix(v);
                    tf.points.insert(idx, ControlPoint { value: v, rgba: [c[0], c[1], c[2], a], albedo: (w == 0.0).then_some(own) });
                    st.selected = Some(idx);
                    changed = true;
                }
                None => {}
            }
        }
    }
    if resp.secondary_clicked() || resp.double_clicked() {
        if let Some(i) = resp.interact_pointer_pos().and_then(|p| nearest(p, tf)) {
            if tf.points.len() > 2 {
                tf.points.remove(i);
                st.selected = None;
                changed = true;
            }
        }
    }
    // Points on top.
    for (i, p) in tf.points.iter().enumerate() {
        let sel = st.selected == Some(i);
        painter.circle(
            point_pos(p),
            if sel { 6.0 } else { 4.5 },
            to_color32([p.rgba[0], p.rgba[1], p.rgba[2]], 1.0),
            Stroke::new(if sel { 2.0 } else { 1.0 }, if sel { Color32::YELLOW } else { Color32::WHITE }),
        );
    }
    let hover_text = resp.hover_pos().map(|p| format!("value {:.4}, opacity {:.3}", from_x(p.x), from_y(p.y)));
    resp.on_hover_text(hover_text.unwrap_or_default() + "\nclick: add point / select  drag: move  right-click: delete");

    ui.label(format!("range {vlo:.4} .. {vhi:.4}   ({} points)", tf.points.len()));

    // --- selected point ---
    if let Some(i) = st.selected.filter(|&i| i < tf.points.len()) {
        crate::panels::fit::row(ui, |ui| {
            ui.label(format!("point {i}:"));
            let lo = if i > 0 { tf.points[i - 1].value } else { f32::MIN };
            let hi = if i + 1 < tf.points.len() { tf.points[i + 1].value } else { f32::MAX };
            let p = &mut tf.points[i];
            let speed = ((vhi - vlo) / 300.0).max(1e-6);
            changed |= ui.add(egui::DragValue::new(&mut p.value).update_while_editing(false).speed(speed).range(lo..=hi).prefix("value ")).changed();
            changed |= ui.add(egui::DragValue::new(&mut p.rgba[3]).update_while_editing(false).speed(0.005).range(0.0..=1.0).prefix("opacity ")).changed();
            let mut rgb = [p.rgba[0], p.rgba[1], p.rgba[2]];
            if color_edit(ui, &mut rgb) {
                p.rgba[..3].copy_from_slice(&rgb);
                changed = true;
            }
            // The path tracer's albedo at this point (off: the volume's there).
            let mut own = p.albedo.is_some();
            if ui.checkbox(&mut own, "albedo").on_hover_text("Path tracer: this point's single-scattering albedo (off: the volume's)").changed() {
                p.albedo = own.then_some(p.albedo.unwrap_or(1.0));
                changed = true;
            }
            if let Some(a) = p.albedo.as_mut() {
                changed |= ui.add(egui::DragValue::new(a).update_while_editing(false).speed(0.005).range(0.0..=1.0)).changed();
            }
            if ui.add_enabled(tf.points.len() > 2, egui::Button::new("Delete")).clicked() {
                tf.points.remove(i);
                st.selected = None;
                changed = true;
            }
        });
    } else {
        ui.weak("Click a control point to edit its colour.");
    }

    if changed {
        // Keep the invariant the renderer relies on (sorted points).
        tf.points.sort_by(|a, b| a.value.total_cmp(&b.value));
    }
    ui.data_mut(|d| d.insert_temp(id, st));
    changed
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn dragged_opacity_keeps_or_snaps() {
        // A horizontal drag with a little jitter keeps the opacity exactly (0 stays 0).
        for dy in [-3.9, -1.0, 0.0, 2.5, 4.0] {
            assert_eq!(dragged_opacity(0.0, dy, 100.0), 0.0);
            assert_eq!(dragged_opacity(0.3, dy, 100.0), 0.3);
        }
        // Dragged to within a few pixels of the bottom: exactly 0, not 0.009.
        assert_eq!(dragged_opacity(0.3, 27.5, 100.0), 0.0);
        assert_eq!(dragged_opacity(0.3, 29.1, 100.0), 0.0);
        // Elsewhere it follows the pointer's travel.
        assert!((dragged_opacity(0.3, -20.0, 100.0) - 0.5).abs() < 1e-6);
        assert!((dragged_opacity(0.3, 10.0, 100.0) - 0.2).abs() < 1e-6);
        assert_eq!(dragged_opacity(0.9, -50.0, 100.0), 1.0);
    }
}
