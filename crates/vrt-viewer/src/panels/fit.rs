//! Side panels that fit their controls (issue 29 item 5): a panel opens at the width of its
//! widest row and grows when a wider row appears (a CT volume's window buttons, a molecule's
//! representation rows), capped by the window's share, until the user drags its edge; from then
//! on the user's width holds. Rows of controls wrap ([`row`]) instead of running past the panel's
//! edge, so at the cap (a narrow window) a row breaks into two and the panel scrolls only
//! vertically: no control is clipped.
//!
//! The *natural* width of a panel's content is the width its rows take unwrapped: each [`row`]
//! measures itself in an invisible sizing pass laid out on one line (only while the panel still
//! fits itself), and widgets that never wrap (sliders, the histogram, a single row of buttons)
//! show up as content that runs past the available width. Paragraphs of text wrap and do not
//! count: they have no natural width.

use egui::{Id, Rect, Ui, UiBuilder};

/// Egui temp-data keys of the panel being shown: whether its rows measure themselves, and the
/// right edge (screen x) of the widest unwrapped row so far.
fn measuring_id() -> Id {
    Id::unique("vrt-panel-fit-measuring")
}
fn right_id() -> Id {
    Id::unique("vrt-panel-fit-right")
}

/// The width a row measures itself in.
const SIZING_WIDTH: f32 = 4000.0;

/// A row of controls, left to right, wrapping onto a new line where the panel is narrower than
/// the row. While the panel fits itself, the row also measures its one-line width. `add` runs a
/// second time in that measuring pass, which is invisible and takes no input (so a button there
/// is never clicked): it must only draw widgets and act on their responses.
pub fn row<R>(ui: &mut Ui, mut add: impl FnMut(&mut Ui) -> R) -> R {
    if ui.data(|d| d.get_temp::<bool>(measuring_id())).unwrap_or(false) {
        let left = ui.cursor().min;
        let rect = Rect::from_min_size(left, egui::vec2(SIZING_WIDTH, 1000.0));
        let mut m = ui.new_child(
            UiBuilder::new().id_salt("vrt-panel-fit-sizing").max_rect(rect).layout(egui::Layout::left_to_right(egui::Align::Center)).sizing_pass().invisible(),
        );
        add(&mut m);
        let right = m.min_rect().right();
        // A row with a widget that fills the width it gets (a text field, a separator) has no
        // natural width: it wraps or shrinks to any panel.
        let right = if right - left.x >= SIZING_WIDTH - 1.0 { f32::NEG_INFINITY } else { right };
        ui.data_mut(|d| {
            let r = d.get_temp_mut_or(right_id(), f32::NEG_INFINITY);
            *r = r.max(right);
        });
    }
    ui.horizontal_wrapped(|ui| add(ui)).inner
}

/// What one frame of a panel's content measured.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Measure {
    /// Width the content had to lay out in (the scroll area's inner width).
    pub available: f32,
    /// Width the content took (past `available` where a widget that cannot wrap overflows,
    /// clipped by the panel).
    pub used: f32,
    /// Width of the widest row unwrapped (0 when rows did not measure themselves).
    pub natural: f32,
}

impl Measure {
    /// Points of content clipped at the panel's right edge.
    pub fn overflow(&self) -> f32 {
        (self.used - self.available).max(0.0)
    }
    /// The content's natural width: its widest unwrapped row or its non-wrapping widgets.
    pub fn natural_width(&self) -> f32 {
        self.natural.max(self.used)
    }
}

/// Runs a panel's content (inside its scroll area) and measures it; `measure_rows`: the rows
/// measure their unwrapped widths (while the panel fits itself).
pub fn measured(ui: &mut Ui, measure_rows: bool, add: impl FnOnce(&mut Ui)) -> Measure {
    let left = ui.max_rect().left();
    let available = ui.available_width();
    ui.data_mut(|d| {
        d.insert_temp(measuring_id(), measure_rows);
        d.insert_temp(right_id(), f32::NEG_INFINITY);
    });
    add(ui);
    let right = ui.data_mut(|d| {
        d.insert_temp(measuring_id(), false);
        d.get_temp::<f32>(right_id()).unwrap_or(f32::NEG_INFINITY)
    });
    Measure { available, used: ui.min_rect().right() - left, natural: if right.is_finite() { right - left } else { 0.0 } }
}

/// One side panel's width: opened at the default, grown to fit its content's natural width
/// (capped by the window's share) until the user resizes it.
#[derive(Clone, Debug, Default)]
pub struct PanelFit {
    /// The user dragged the panel's edge: its width is theirs now.
    pub user_sized: bool,
    /// The panel's outer width last frame, and the cap then.
    last_outer: Option<(f32, f32)>,
    /// A width to impose on the next frame (`Panel::exact_size`, for one frame).
    pub pending: Option<f32>,
    /// The last frame's measure and the panel's outer width.
    pub last: Measure,
    pub outer: f32,
    /// The cap last frame (the window's share).
    pub cap: f32,
}

impl PanelFit {
    /// Whether the panel still fits itself (its rows measure themselves).
    pub fn fitting(&self) -> bool {
        !self.user_sized
    }

    /// After the panel was shown at outer width `outer` under the cap `max_outer`, with its
    /// content measured as `m`; `imposed`: this frame's width was set by [`Self::pending`].
    /// Returns true when the panel should be shown wider next frame.
    pub fn observe(&mut self, outer: f32, max_outer: f32, m: Measure, imposed: bool) -> bool {
        if let Some((w, cap)) = self.last_outer {
            // The width changed although neither this code nor the cap changed it: a drag.
            if !imposed && (outer - w).abs() > 0.5 && (cap - max_outer).abs() < 0.5 && !self.user_sized {
                self.user_sized = true;
            }
        }
        self.last_outer = Some((outer, max_outer));
        self.last = m;
        self.outer = outer;
        self.cap = max_outer;
        if self.user_sized {
            return false;
        }
        let want = (outer + m.natural_width() - m.available).ceil().min(max_outer);
        if want > outer + 0.5 {
            self.pending = Some(want);
            return true;
        }
        false
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn grows_to_fit_until_the_user_resizes() {
        let mut f = PanelFit::default();
        // Content 40 points wider than the space it had: the panel grows by 40.
        assert!(f.observe(340.0, 512.0, Measure { available: 320.0, used: 320.0, natural: 360.0 }, false));
        assert_eq!(f.pending, Some(380.0));
        f.pending = None;
        // Shown at 380: it fits, nothing more to do.
        assert!(!f.observe(380.0, 512.0, Measure { available: 360.0, used: 360.0, natural: 360.0 }, true));
        // The cap limits the growth.
        assert!(f.observe(380.0, 400.0, Measure { available: 360.0, used: 500.0, natural: 360.0 }, false));
        assert_eq!(f.pending, Some(400.0));
        f.pending = None;
        assert!(!f.observe(400.0, 400.0, Measure { available: 380.0, used: 380.0, natural: 500.0 }, true));
        // A width change nobody imposed, under the same cap: the user dragged; no more fitting.
        assert!(!f.observe(300.0, 400.0, Measure { available: 280.0, used: 280.0, natural: 500.0 }, false));
        assert!(f.user_sized && f.pending.is_none());
    }

    #[test]
    fn a_window_resize_is_not_a_drag() {
        let mut f = PanelFit::default();
        assert!(!f.observe(340.0, 512.0, Measure { available: 320.0, used: 320.0, natural: 300.0 }, false));
        // The window shrank: the cap and the width changed together.
        assert!(!f.observe(256.0, 256.0, Measure { available: 236.0, used: 236.0, natural: 300.0 }, false));
        assert!(!f.user_sized);
        let m = Measure { available: 100.0, used: 130.0, natural: 120.0 };
        assert_eq!((m.overflow(), m.natural_width()), (30.0, 130.0));
    }
}
