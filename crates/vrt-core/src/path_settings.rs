//! The integrator choice and the path tracer's settings (`settings.integrator`, `settings.path`).
//!
//! The direct integrator is the thesis's local model (emission-absorption DVR, Blinn-Phong,
//! shadow rays, AO). The path integrator treats volumes as participating media and surfaces as
//! diffuse reflectors and estimates the light transport by Monte Carlo, a few samples per pixel
//! per frame, accumulated progressively (`shaders/path_trace.wgsl`).

use serde::{Deserialize, Serialize};

/// Which light-transport model renders a frame.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Integrator {
    /// Emission-absorption DVR and local surface shading: one deterministic frame. The default.
    #[default]
    Direct,
    /// Progressive path tracing with volumes as scattering media.
    Path,
}

impl Integrator {
    /// The scene-file / CLI name.
    pub fn name(self) -> &'static str {
        match self {
            Integrator::Direct => "direct",
            Integrator::Path => "path",
        }
    }

    /// From its name (`direct`, `path`).
    pub fn parse(s: &str) -> Option<Self> {
        match s {
            "direct" => Some(Integrator::Direct),
            "path" => Some(Integrator::Path),
            _ => None,
        }
    }
}

/// Largest samples per pixel of a still (`PathSettings::spp`).
pub const MAX_SPP: u32 = 1 << 20;
/// Largest path length in bounces (`PathSettings::max_bounces`).
pub const MAX_BOUNCES: u32 = 256;
/// Largest samples per pixel one dispatch takes (`PathSettings::samples_per_frame`): it keeps a
/// dispatch short (GPU watchdogs, interactivity). On llvmpipe a dispatch may lose samples well
/// below it: Mesa's gallivm ends every loop of a shader invocation once 65535 loop iterations
/// have run in it (all loops together, per 8-lane SIMD group; LP_MAX_TGSI_LOOP_ITERATIONS), so
/// many samples of long paths in one dispatch come out cut short and dark, with no error (a
/// 256-sample dispatch lost about an eighth; the environment-lit white furnace with next-event
/// estimation rendered 0.87 at 64 samples per dispatch, 1.000 at 8). Use few samples per
/// frame there (shaders/path_trace.wgsl, render_pixel). Real GPUs have no such limit.
pub const MAX_SAMPLES_PER_FRAME: u32 = 64;

/// The path tracer's settings (`[settings.path]` in a scene file).
///
/// Media: every volume instance is a participating medium whose extinction is the transfer
/// function's, the one the direct march uses: sigma_t = -ln(1 - opacity) / reference length (the
/// opacity of a transfer-function point is the opacity of one reference length, the shortest
/// voxel edge, so the direct march's alpha at step dt is 1 - exp(-sigma_t dt)). Scattering
/// coefficient sigma_s = albedo * sigma_t, scattered light tinted by the transfer function's
/// colour (so the single-scattering albedo is `albedo * rgb`), Henyey-Greenstein phase function
/// of asymmetry `g`.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default)]
pub struct PathSettings {
    /// Samples per pixel of a still (`vrt render`); the viewer keeps accumulating.
    pub spp: u32,
    /// Samples per pixel each frame (dispatch) adds.
    pub samples_per_frame: u32,
    /// Largest number of scattering events (surface bounces and medium collisions) of a path.
    pub max_bounces: u32,
    /// Bounce from which Russian roulette may end a path (survival by its throughput).
    pub rr_start: u32,
    /// Seed of the counter-based random numbers: the same scene, spp and seed give the same
    /// image bit for bit on one adapter.
    pub seed: u32,
    /// Denoise the accumulated estimate (stills: `--denoise`; the viewer while converging).
    pub denoise: bool,
    /// Single-scattering albedo of every volume medium, in [0, 1] (times the TF colour).
    pub albedo: f32,
    /// Henyey-Greenstein asymmetry of every volume medium, in (-1, 1) (0: isotropic).
    pub g: f32,
    /// Thin-lens radius in world units (depth of field); 0 = pinhole. Perspective cameras only.
    pub aperture: f32,
    /// Distance of the plane in focus along the view direction; 0 = the camera's eye-to-target
    /// distance.
    pub focus_distance: f32,
    /// Jitter each sample's position inside its pixel (a box pixel filter); off samples pixel
    /// centres only (no anti-aliasing, as the direct integrator does).
    pub jitter: bool,
}

impl Default for PathSettings {
    fn default() -> Self {
        Self {
            spp: 64,
            samples_per_frame: 1,
            max_bounces: 8,
            rr_start: 3,
            seed: 0,
            denoise: false,
            albedo: 1.0,
            g: 0.0,
            aperture: 0.0,
            focus_distance: 0.0,
            jitter: true,
        }
    }
}

/// What [`PathSettings::validate`] found wrong; each message names the scene-file key.
#[derive(Clone, Copy, Debug, PartialEq, thiserror::Error)]
pub enum PathSettingsError {
    #[error("settings.path.spp = {0}: must be in 1..={MAX_SPP}")]
    Spp(u32),
    #[error("settings.path.samples_per_frame = {0}: must be in 1..={MAX_SAMPLES_PER_FRAME}")]
    SamplesPerFrame(u32),
    #[error("settings.path.max_bounces = {0}: must be in 0..={MAX_BOUNCES}")]
    MaxBounces(u32),
    #[error("settings.path.albedo = {0}: must be in [0, 1]")]
    Albedo(f32),
    #[error("settings.path.g = {0}: the Henyey-Greenstein asymmetry must satisfy |g| < 1")]
    G(f32),
    #[error("settings.path.aperture = {0}: must be finite and >= 0 (0 = pinhole)")]
    Aperture(f32),
    #[error("settings.path.focus_distance = {0}: must be finite and >= 0 (0 = the target's distance)")]
    FocusDistance(f32),
}

impl PathSettings {
    /// Rejects impossible settings with a message naming the key.
    pub fn validate(&self) -> Result<(), PathSettingsError> {
        use PathSettingsError as E;
        if self.spp == 0 || self.spp > MAX_SPP {
            return Err(E::Spp(self.spp));
        }
        if self.samples_per_frame == 0 || self.samples_per_frame > MAX_SAMPLES_PER_FRAME {
            return Err(E::SamplesPerFrame(self.samples_per_frame));
        }
        if self.max_bounces > MAX_BOUNCES {
            return Err(E::MaxBounces(self.max_bounces));
        }
        if !(self.albedo.is_finite() && (0.0..=1.0).contains(&self.albedo)) {
            return Err(E::Albedo(self.albedo));
        }
        if !(self.g.is_finite() && self.g.abs() < 1.0) {
            return Err(E::G(self.g));
        }
        if !(self.aperture.is_finite() && self.aperture >= 0.0) {
            return Err(E::Aperture(self.aperture));
        }
        if !(self.focus_distance.is_finite() && self.focus_distance >= 0.0) {
            return Err(E::FocusDistance(self.focus_distance));
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn defaults_are_valid() {
        PathSettings::default().validate().unwrap();
        assert_eq!(Integrator::default(), Integrator::Direct);
    }

    #[test]
    fn bad_values_name_their_key() {
        let bad = [
            PathSettings { spp: 0, ..Default::default() },
            PathSettings { samples_per_frame: 0, ..Default::default() },
            PathSettings { max_bounces: MAX_BOUNCES + 1, ..Default::default() },
            PathSettings { albedo: 1.5, ..Default::default() },
            PathSettings { albedo: -0.1, ..Default::default() },
            PathSettings { albedo: f32::NAN, ..Default::default() },
            PathSettings { g: 1.0, ..Default::default() },
            PathSettings { g: -1.0, ..Default::default() },
            PathSettings { aperture: -1.0, ..Default::default() },
            PathSettings { focus_distance: f32::INFINITY, ..Default::default() },
        ];
        let keys = ["spp", "samples_per_frame", "max_bounces", "albedo", "albedo", "albedo", ".g ", ".g ", "aperture", "focus_distance"];
        for (s, key) in bad.iter().zip(keys) {
            let msg = s.validate().unwrap_err().to_string();
            assert!(msg.contains(key.trim()), "{msg:?} should name {key}");
            assert!(msg.starts_with("settings.path."), "{msg}");
        }
        PathSettings { g: 0.99, albedo: 0.0, max_bounces: 0, ..Default::default() }.validate().unwrap();
    }

    #[test]
    fn integrator_names_round_trip() {
        for i in [Integrator::Direct, Integrator::Path] {
            assert_eq!(Integrator::parse(i.name()), Some(i));
        }
        assert_eq!(Integrator::parse("bogus"), None);
    }
}
