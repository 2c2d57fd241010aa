//! Undo and redo (Ctrl+Z, Ctrl+Shift+Z) of representation, level and camera changes: a bounded
//! history of what the user edits in the panels and the view (each volume instance's display:
//! DVR, isosurfaces and their levels, lighting, clipping, colouring; its transfer function; the
//! camera).
//!
//! The history watches the scene instead of every control reporting its edits: each frame
//! [`History::observe`] compares the current state with the last one recorded, and a change that
//! has held still for [`SETTLE`] (a slider drag, an orbit) becomes one step, so a drag is one
//! undo. Loading a file (a different number of volume instances) starts a new history.

use std::collections::VecDeque;
use std::time::{Duration, Instant};

use vrt_core::{Camera, TransferFunction, VolumeDisplay};

/// Most steps kept.
pub const CAPACITY: usize = 64;
/// Scenes with more volume instances keep no history.
pub const MAX_INSTANCES: usize = 1024;
/// How long a change must hold still before it is a step of its own.
pub const SETTLE: Duration = Duration::from_millis(400);

/// What one step restores.
#[derive(Clone, Debug, PartialEq)]
pub struct State {
    pub displays: Vec<VolumeDisplay>,
    pub transfers: Vec<TransferFunction>,
    pub camera: Camera,
}

impl State {
    pub fn of(scene: &vrt_core::Scene, camera: Camera) -> Self {
        Self {
            displays: scene.volume_instances.iter().map(|v| v.display.clone()).collect(),
            transfers: scene.volume_instances.iter().map(|v| v.transfer.clone()).collect(),
            camera,
        }
    }

    /// Writes the displays and transfer functions back into `scene`; returns the camera.
    pub fn apply(&self, scene: &mut vrt_core::Scene) -> Camera {
        for ((vi, d), t) in scene.volume_instances.iter_mut().zip(&self.displays).zip(&self.transfers) {
            vi.display = d.clone();
            vi.transfer = t.clone();
        }
        self.camera
    }

    fn same_shape(&self, other: &State) -> bool {
        self.displays.len() == other.displays.len()
    }
}

/// The bounded undo and redo stacks.
#[derive(Default)]
pub struct History {
    past: VecDeque<State>,
    future: Vec<State>,
    /// The state as last recorded (the top of the history).
    current: Option<State>,
    /// A change from `current` seen, not yet recorded, and when it was last seen changing.
    pending: Option<(State, Instant)>,
}

impl History {
    /// Records the scene's state: a change held for [`SETTLE`] becomes a step.
    pub fn observe(&mut self, now: State, at: Instant) {
        let Some(cur) = &self.current else {
            self.current = Some(now);
            return;
        };
        if !cur.same_shape(&now) {
            // Another scene: its own history.
            *self = Self { current: Some(now), ..Default::default() };
            return;
        }
        if *cur == now {
            self.pending = None;
            return;
        }
        match &self.pending {
            Some((p, t)) if *p == now => {
                if at.duration_since(*t) >= SETTLE {
                    self.commit(now);
                }
            }
            _ => self.pending = Some((now, at)),
        }
    }

    fn commit(&mut self, now: State) {
        if let Some(prev) = self.current.replace(now) {
            self.past.push_back(prev);
            while self.past.len() > CAPACITY {
                self.past.pop_front();
            }
        }
        self.future.clear();
        self.pending = None;
    }

    /// The state to go back to from `now` (a change not yet settled counts as a step first).
    pub fn undo(&mut self, now: State) -> Option<State> {
        if self.current.as_ref().is_some_and(|c| *c != now && c.same_shape(&now)) {
            self.commit(now);
        }
        let back = self.past.pop_back()?;
        if let Some(cur) = self.current.replace(back.clone()) {
            self.future.push(cur);
        }
        self.pending = None;
        Some(back)
    }

    /// The state undone last, if nothing changed since.
    pub fn redo(&mut self, now: State) -> Option<State> {
        if self.current.as_ref().is_some_and(|c| *c != now) {
            return None;
        }
        let fwd = self.future.pop()?;
        if let Some(cur) = self.current.replace(fwd.clone()) {
            self.past.push_back(cur);
        }
        Some(fwd)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use glam::Vec3;

    fn state(level: f32, eye_x: f32) -> State {
        State {
            displays: vec![VolumeDisplay::isosurfaces(&[level])],
            transfers: vec![TransferFunction::grey(0.0, 1.0, 0.5)],
            camera: Camera::look_at(Vec3::new(eye_x, 0.0, 5.0), Vec3::ZERO, Vec3::Y, 40.0),
        }
    }

    #[test]
    fn a_settled_change_is_one_step_and_a_drag_is_one_step() {
        let t0 = Instant::now();
        let mut h = History::default();
        h.observe(state(1.0, 0.0), t0);
        // A drag through several levels, then still.
        for (i, l) in [1.1, 1.2, 1.3].into_iter().enumerate() {
            h.observe(state(l, 0.0), t0 + Duration::from_millis(50 * i as u64));
        }
        h.observe(state(1.3, 0.0), t0 + Duration::from_millis(600));
        assert!(!h.past.is_empty());
        // The camera moves and is not settled yet: undo records it first, then goes back.
        h.observe(state(1.3, 2.0), t0 + Duration::from_millis(700));
        assert_eq!(h.undo(state(1.3, 2.0)), Some(state(1.3, 0.0)));
        assert_eq!(h.undo(state(1.3, 0.0)), Some(state(1.0, 0.0)));
        assert_eq!(h.undo(state(1.0, 0.0)), None);
        assert_eq!(h.redo(state(1.0, 0.0)), Some(state(1.3, 0.0)));
        assert_eq!(h.redo(state(1.3, 0.0)), Some(state(1.3, 2.0)));
        assert_eq!(h.redo(state(1.3, 2.0)), None);
    }

    #[test]
    fn the_history_is_bounded_and_a_new_scene_resets_it() {
        let t0 = Instant::now();
        let mut h = History::default();
        for i in 0..(CAPACITY + 20) {
            let at = t0 + Duration::from_secs(i as u64);
            h.observe(state(i as f32, 0.0), at);
            h.observe(state(i as f32, 0.0), at + SETTLE);
        }
        assert_eq!(h.past.len(), CAPACITY);
        let two = State { displays: vec![VolumeDisplay::default(); 2], transfers: vec![TransferFunction::grey(0.0, 1.0, 0.5); 2], ..state(0.0, 0.0) };
        h.observe(two, t0 + Duration::from_secs(1000));
        assert!(h.past.is_empty() && h.future.is_empty());
    }
}
