//! The viewer's undo and redo (Ctrl+Z, Ctrl+Shift+Z) on top of `crate::undo::History`: what the
//! app observes each frame and how a step is applied back to the scene and the camera.

use std::time::Instant;

use crate::undo::{State, MAX_INSTANCES};

impl super::ViewerApp {
    /// Records this frame's representation, level and camera state (`History::observe`).
    pub(crate) fn observe_history(&mut self) {
        if self.scene.volume_instances.len() > MAX_INSTANCES {
            return; // (copying every instance's display each frame would cost more than it is worth)
        }
        let now = State::of(&self.scene, self.controller.camera);
        self.history.observe(now, Instant::now());
    }

    /// Ctrl+Z: the state before the last change.
    pub(crate) fn undo(&mut self) {
        let now = State::of(&self.scene, self.controller.camera);
        match self.history.undo(now) {
            Some(s) => {
                self.controller.camera = s.apply(&mut self.scene);
                self.toast("undone".to_string());
            }
            None => self.toast("nothing to undo".to_string()),
        }
    }

    /// Ctrl+Shift+Z: the state undone last.
    pub(crate) fn redo(&mut self) {
        let now = State::of(&self.scene, self.controller.camera);
        match self.history.redo(now) {
            Some(s) => {
                self.controller.camera = s.apply(&mut self.scene);
                self.toast("redone".to_string());
            }
            None => self.toast("nothing to redo".to_string()),
        }
    }
}
