//! Trajectory playback of a molecule with more than one frame (multi-model files, MD
//! trajectories): a frame slider, play/pause, loop and frames per second. A new frame moves the
//! molecule's atoms (`Molecule::set_frame`); `Renderer::update` then rebuilds its BVH in place
//! (`Change::MoleculeFrames`). The playback state lives in egui's memory, one per molecule.

use std::time::Duration;

use vrt_core::Molecule;

/// Playback state of one molecule.
#[derive(Clone, Copy, Debug)]
struct Playback {
    playing: bool,
    looping: bool,
    fps: f32,
    /// `egui` time of the last frame step (s).
    last_step: f64,
}

impl Default for Playback {
    fn default() -> Self {
        Self { playing: false, looping: true, fps: 10.0, last_step: 0.0 }
    }
}

/// The frame after `frame` of `count` (wrapping when looping); `None`: the end, stop.
fn next_frame(frame: usize, count: usize, looping: bool) -> Option<usize> {
    if frame + 1 < count {
        Some(frame + 1)
    } else if looping {
        Some(0)
    } else {
        None
    }
}

/// The playback controls of molecule `k` (nothing for a molecule of one frame). Returns the
/// error of a frame that cannot be read (the playback then stops).
pub fn trajectory_ui(ui: &mut egui::Ui, k: usize, m: &mut Molecule) -> Result<(), String> {
    let count = m.frame_count();
    if count < 2 {
        return Ok(());
    }
    let id = egui::Id::unique(("vrt-trajectory", k));
    let mut pb: Playback = ui.ctx().data_mut(|d| d.get_temp(id)).unwrap_or_default();
    let mut want = m.frame;
    super::fit::row(ui, |ui| {
        ui.label("frame");
        let play = if pb.playing { "pause" } else { "play" };
        if ui.small_button(play).on_hover_text("Play the trajectory at the frames per second set here").clicked() {
            pb.playing = !pb.playing;
            pb.last_step = ui.input(|i| i.time);
        }
        ui.add(egui::Slider::new(&mut want, 0..=count - 1).text(format!("of {count}")));
    });
    super::fit::row(ui, |ui| {
        ui.checkbox(&mut pb.looping, "loop");
        ui.add(egui::DragValue::new(&mut pb.fps).range(0.5..=120.0).speed(0.5).suffix(" fps"));
        if let Some(b) = &m.periodic_box {
            ui.label(format!("box {:.1} x {:.1} x {:.1} Å", b.lengths().x, b.lengths().y, b.lengths().z));
        }
    });
    if pb.playing {
        let now = ui.input(|i| i.time);
        let period = 1.0 / pb.fps.max(0.5) as f64;
        if now - pb.last_step >= period {
            pb.last_step = now;
            match next_frame(want, count, pb.looping) {
                Some(f) => want = f,
                None => pb.playing = false,
            }
        }
        ui.ctx().request_repaint_after(Duration::from_secs_f64(period));
    }
    let result = if want != m.frame {
        m.set_frame(want).map_err(|e| {
            pb.playing = false;
            e.to_string()
        })
    } else {
        Ok(())
    };
    ui.ctx().data_mut(|d| d.insert_temp(id, pb));
    result
}

#[cfg(test)]
mod tests {
    use super::next_frame;

    #[test]
    fn playback_wraps_when_looping_and_stops_otherwise() {
        assert_eq!(next_frame(0, 3, false), Some(1));
        assert_eq!(next_frame(2, 3, true), Some(0));
        assert_eq!(next_frame(2, 3, false), None);
    }
}
