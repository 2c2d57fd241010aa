//! The path tracer's environment light in the viewer: the scene's `[environment]` (a constant
//! radiance or an HDR map, `vrt_core::Environment`) is set on the renderer as `vrt render`
//! does (`Renderer::set_environment`), whenever it differs from what the renderer has: a scene
//! file loaded or reloaded, the map file rewritten, a new renderer after a device loss, the
//! first path-traced frame. The map is read on the UI thread (once per change).
//! Without one the background colour lights the scene as a uniform environment.

use vrt_core::Environment;

use super::ViewerApp;

/// What the renderer was last given.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct EnvironmentState {
    /// The environment set, and on which renderer (its address and the restart count), with
    /// the map file's modification time (a rewritten file loads again): `None` until the first
    /// path-traced frame.
    applied: Option<(Option<Environment>, usize, u64, Option<std::time::SystemTime>)>,
    /// The panel's line: which environment lights the path tracer.
    pub note: String,
}

/// The panel's description of `env`.
pub fn describe(env: Option<&Environment>) -> String {
    match env {
        None => "environment: none (the background lights the scene)".into(),
        Some(Environment::Constant { color: [r, g, b], intensity }) => format!("environment: constant ({r}, {g}, {b}) x {intensity}"),
        Some(Environment::Map { path, intensity, rotation_deg }) => {
            let name = path.file_name().map(|n| n.to_string_lossy().into_owned()).unwrap_or_else(|| path.display().to_string());
            format!("environment: {name} x {intensity}, rotated {rotation_deg}°")
        }
    }
}

impl ViewerApp {
    /// Gives the renderer the scene's environment when it changed (path integrator only, and
    /// only while no frame is out: the render thread reads it). A map that fails to load is
    /// reported once and the path tracer lights with no environment.
    pub(crate) fn sync_environment(&mut self) {
        if self.scene.settings.integrator != vrt_core::Integrator::Path || self.frame_out() {
            return;
        }
        let Some(gpu) = self.gpu.as_ref() else { return };
        let modified = match &self.scene.environment {
            Some(Environment::Map { path, .. }) => std::fs::metadata(path).and_then(|m| m.modified()).ok(),
            _ => None,
        };
        let key = (self.scene.environment.clone(), std::sync::Arc::as_ptr(&gpu.renderer) as usize, self.device_restarts, modified);
        if self.environment.applied.as_ref() == Some(&key) {
            return;
        }
        let r = gpu.renderer.set_environment(self.scene.environment.as_ref());
        self.environment.applied = Some(key);
        self.force_render = true;
        match r {
            Ok(()) => self.environment.note = describe(self.scene.environment.as_ref()),
            Err(e) => {
                let _ = gpu.renderer.set_environment(None);
                self.environment.note = format!("environment failed: {e}; lighting with none");
                self.error(format!("the scene's [environment]: {e}"));
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_panel_line_names_the_environment() {
        assert_eq!(describe(None), "environment: none (the background lights the scene)");
        assert_eq!(describe(Some(&Environment::Constant { color: [0.5, 1.0, 2.0], intensity: 3.0 })), "environment: constant (0.5, 1, 2) x 3");
        let map = Environment::Map { path: "/data/sky.hdr".into(), intensity: 1.5, rotation_deg: 90.0 };
        assert_eq!(describe(Some(&map)), "environment: sky.hdr x 1.5, rotated 90°");
    }
}
