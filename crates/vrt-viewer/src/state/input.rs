//! Input: camera control from the view's pointer response, and the synthetic events of the test
//! script (fed to egui through `raw_input_hook`).

use std::path::{Path, PathBuf};
use std::sync::Arc;

use egui::Sense;

use super::ViewerApp;
use crate::script::{Button, Step};

impl ViewerApp {
    /// Takes the rest of `ui` as the view: sizes the render target to it, applies camera input,
    /// syncs the GPU scene and renders if needed. Returns the view's rectangle and response.
    pub fn view_input(&mut self, ui: &mut egui::Ui) -> (egui::Rect, egui::Response) {
        let rect = ui.available_rect_before_wrap();
        let ppp = ui.ctx().pixels_per_point();
        let full_h = (rect.height() * ppp).max(1.0);
        // The render target can be smaller than the panel (render scale); egui scales it up.
        let scale = self.render_scale.clamp(0.1, 1.0);
        let w = ((rect.width() * ppp * scale).round() as u32).max(1);
        let h = ((rect.height() * ppp * scale).round() as u32).max(1);
        self.viewport_px = [w, h];
        let resp = ui.allocate_rect(rect, Sense::click_and_drag());

        // Camera input.
        self.pointer_dragging_view = resp.dragged();
        if resp.dragged_by(egui::PointerButton::Primary) {
            let d = resp.drag_delta() * ppp;
            self.controller.orbit(d.x, d.y);
        }
        if resp.dragged_by(egui::PointerButton::Secondary) || resp.dragged_by(egui::PointerButton::Middle) {
            let d = resp.drag_delta() * ppp;
            self.controller.pan(d.x, d.y, full_h);
        }
        // The pointer over the view's rectangle: neither `resp.hovered()` nor
        // `ui.rect_contains_pointer` (both also ask that no layer lies above the pointer), since
        // a transient layer there (a tooltip or a toast, which on a slow frame can come before
        // the wheel event) swallowed the wheel: the Xvfb wheel check failed now and then.
        if ui.input(|i| i.pointer.hover_pos()).is_some_and(|p| rect.contains(p)) {
            // Raw wheel events (not egui's smoothed scroll): one zoom step, and one render, per
            // wheel notch.
            let delta: f32 = ui.input(|i| {
                i.events
                    .iter()
                    .map(|e| match e {
                        egui::Event::MouseWheel { unit, delta, .. } => {
                            delta.y
                                * match unit {
                                    egui::MouseWheelUnit::Point => 1.0,
                                    egui::MouseWheelUnit::Line => 50.0,
                                    egui::MouseWheelUnit::Page => 500.0,
                                }
                        }
                        _ => 0.0,
                    })
                    .sum()
            });
            if delta != 0.0 {
                self.controller.zoom(delta);
            }
        }
        if resp.double_clicked() {
            self.fit_view();
        } else if resp.clicked() {
            // Ctrl+click (or "pick focus", then a click) in path mode: click-to-focus.
            if let Some(p) = resp.interact_pointer_pos() {
                let at = [(p.x - rect.left()) / rect.width().max(1.0), (p.y - rect.top()) / rect.height().max(1.0)];
                let ctrl = ui.input(|i| i.modifiers.ctrl || i.modifiers.command);
                self.focus_click(at, ctrl);
            }
        }

        self.ensure_target(w, h);
        let pointer_down = ui.input(|i| i.pointer.any_down());
        self.sync_gpu_scene(pointer_down);
        self.render_if_needed();
        (rect, resp)
    }

    /// Feeds the script's queued events and dropped files into egui's raw input.
    pub fn feed_raw_input(&mut self, raw_input: &mut egui::RawInput) {
        if self.scripted() {
            // Scripted runs see only the script's pointer: under Xvfb, other windows mapped over
            // this one make the X server report the real pointer leaving and moving between the
            // script's events (tests running in parallel share one display).
            raw_input.events.retain(|e| {
                !matches!(e, egui::Event::PointerMoved(_) | egui::Event::PointerGone | egui::Event::PointerButton { .. } | egui::Event::MouseWheel { .. })
            });
        }
        let Some(h) = self.script.as_mut() else { return };
        if let Some((batch, sleep_ms)) = h.input_queue.pop_front() {
            raw_input.events.extend(batch);
            if sleep_ms > 0 {
                h.long_frame_ms = Some(sleep_ms);
            }
        }
        for p in h.pending_drops.drain(..) {
            raw_input.dropped_files.push(Arc::new(ScriptDroppedFile(p)));
        }
    }
}

/// A left click at `p` as one batch per frame; with `hold_ms`, the frame that sees the press
/// takes that much longer (as a slow render would), and the release comes in the next frame.
pub fn click_batches(p: egui::Pos2, hold_ms: u64) -> Vec<(Vec<egui::Event>, u64)> {
    let (b, m) = (egui::PointerButton::Primary, egui::Modifiers::NONE);
    let press = egui::Event::PointerButton { pos: p, button: b, pressed: true, modifiers: m };
    let release = egui::Event::PointerButton { pos: p, button: b, pressed: false, modifiers: m };
    if hold_ms == 0 {
        vec![(vec![egui::Event::PointerMoved(p)], 0), (vec![press, release], 0), (vec![], 0)]
    } else {
        vec![(vec![egui::Event::PointerMoved(p)], 0), (vec![press], hold_ms), (vec![release], 0), (vec![], 0)]
    }
}

/// A key press and release (`ctrl+`, `shift+`, `alt+` prefixes for modifiers), one batch
/// each, then an empty frame.
pub fn key_batches(name: &str) -> Result<Vec<Vec<egui::Event>>, String> {
    let mut modifiers = egui::Modifiers::NONE;
    let mut rest = name;
    loop {
        let lower = rest.to_ascii_lowercase();
        if let Some(r) = lower.strip_prefix("ctrl+") {
            modifiers.ctrl = true;
            modifiers.command = true;
            rest = &rest[rest.len() - r.len()..];
        } else if let Some(r) = lower.strip_prefix("shift+") {
            modifiers.shift = true;
            rest = &rest[rest.len() - r.len()..];
        } else if let Some(r) = lower.strip_prefix("alt+") {
            modifiers.alt = true;
            rest = &rest[rest.len() - r.len()..];
        } else {
            break;
        }
    }
    let key = egui::Key::from_name(rest).or_else(|| egui::Key::from_name(&rest.to_ascii_uppercase())).ok_or_else(|| format!("key: unknown key {rest:?}"))?;
    let ev = |pressed| egui::Event::Key { key, physical_key: None, pressed, repeat: false, modifiers };
    Ok(vec![vec![ev(true)], vec![ev(false)], vec![]])
}

/// A file "dropped" by the test script.
#[derive(Debug)]
pub struct ScriptDroppedFile(PathBuf);

impl egui::DroppedFile for ScriptDroppedFile {
    fn path(&self) -> &Path {
        &self.0
    }
    fn bytes(&self) -> Result<Vec<u8>, String> {
        std::fs::read(&self.0).map_err(|e| e.to_string())
    }
}

/// The egui events of a synthetic input step, one batch per frame: egui needs the press, the
/// moves and the release in separate frames to see a drag.
pub fn input_batches(step: &Step) -> Vec<Vec<egui::Event>> {
    let btn = |b: &Button| match b {
        Button::Left => egui::PointerButton::Primary,
        Button::Right => egui::PointerButton::Secondary,
        Button::Middle => egui::PointerButton::Middle,
    };
    let m = egui::Modifiers::NONE;
    match step {
        Step::MouseDrag { from, to, button } => {
            let (p0, p1) = (egui::pos2(from.0, from.1), egui::pos2(to.0, to.1));
            let b = btn(button);
            let mut v = vec![vec![egui::Event::PointerMoved(p0)], vec![egui::Event::PointerButton { pos: p0, button: b, pressed: true, modifiers: m }]];
            let n = 2;
            for i in 1..=n {
                v.push(vec![egui::Event::PointerMoved(p0 + (p1 - p0) * (i as f32 / n as f32))]);
            }
            v.push(vec![egui::Event::PointerButton { pos: p1, button: b, pressed: false, modifiers: m }]);
            v
        }
        Step::Click { at, button } => {
            let p = egui::pos2(at.0, at.1);
            let b = btn(button);
            // Press and release in one frame: egui only counts a click shorter than 0.8 s, and a
            // frame on a software rasteriser can take longer than that.
            vec![
                vec![egui::Event::PointerMoved(p)],
                vec![
                    egui::Event::PointerButton { pos: p, button: b, pressed: true, modifiers: m },
                    egui::Event::PointerButton { pos: p, button: b, pressed: false, modifiers: m },
                ],
                vec![],
            ]
        }
        // The wheel batch repeats the pointer position: under Xvfb another window mapped over
        // this one makes the X server report the real pointer as gone in between.
        Step::Scroll { at, dy } => vec![
            vec![egui::Event::PointerMoved(egui::pos2(at.0, at.1))],
            vec![
                egui::Event::PointerMoved(egui::pos2(at.0, at.1)),
                egui::Event::MouseWheel {
                    unit: egui::MouseWheelUnit::Point,
                    delta: egui::vec2(0.0, *dy),
                    phase: egui::TouchPhase::Move,
                    source: egui::MouseWheelSource::Wheel,
                    modifiers: m,
                },
            ],
            vec![],
        ],
        _ => Vec::new(),
    }
}
