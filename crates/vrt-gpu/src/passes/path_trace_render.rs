//! The renderer's path-tracing frames: `Renderer::render` of a frame whose settings choose the
//! path integrator lands here ([`Renderer::render_path_frame`]); [`Renderer::render_still`]
//! renders a whole still (all `spp` samples, either integrator).

use vrt_core::{Camera, Integrator, Projection, RenderSettings};

use super::path_trace::{PathParams, PathSpec, PT_FLAG_JITTER, PT_FLAG_NO_NEE, PT_MODE_MEDIA, PT_MODE_PATHS};
use crate::renderer::{FrameInfo, Renderer};
use crate::scene_gpu::pack::Slot;
use crate::scene_gpu::PreparedScene;
use crate::target::RenderTarget;
use crate::GpuError;

/// Most samples per pixel one path dispatch takes on a CPU adapter (see `render_path`).
pub const CPU_SAMPLES_PER_DISPATCH: u32 = 8;

pub use super::path_trace::PathDebug;

impl Renderer {
    /// One path-traced frame: `settings.path.samples_per_frame` more samples per pixel (fewer
    /// when that would pass `spp`; none once `spp` are in), averaged into the target's running
    /// mean, which goes to its colour buffer and image. The accumulation restarts when the
    /// target's was reset ([`RenderTarget::reset_accumulation`]): call that on any change.
    pub(crate) fn render_path_frame(
        &self,
        scene: &PreparedScene,
        target: &mut RenderTarget,
        camera: &Camera,
        settings: &RenderSettings,
    ) -> Result<FrameInfo, GpuError> {
        let ps = settings.path;
        let fresh = target.accumulated == 0;
        let debug = self.path_debug;
        let focus = ps.focus_distance.max(0.0);
        let focus = if focus > 0.0 { focus } else { (camera.target - camera.eye).length() };
        let aperture = if matches!(camera.projection, Projection::Perspective { .. }) { ps.aperture } else { 0.0 };
        let spec = PathSpec {
            surfaces: scene.accel.has_surfaces(),
            volumes: scene.accel.volume_tlas_root != crate::layout::NONE,
            bricks: scene.accel.volume_tlas_root != crate::layout::NONE && scene.has_bricks(),
            isos: scene.accel.volume_tlas_root != crate::layout::NONE && scene.has_iso_levels(),
        };
        let size = [target.width, target.height];
        let pb = self.path.buffers(&self.device, target);
        if fresh {
            pb.samples = 0;
        }
        // On CPU adapters, few samples per dispatch: Mesa's llvmpipe ends every loop of a shader
        // invocation once 65535 loop iterations have run in it (all loops together,
        // LP_MAX_TGSI_LOOP_ITERATIONS; vrt_core::path_settings::MAX_SAMPLES_PER_FRAME), so many
        // samples of long paths in one invocation come out cut short and dark, with no error
        // (the environment-lit furnace: 0.87 at 64 per dispatch, 1.000 at 8; with isosurfaces,
        // whose search walks the march's step grid, the medium in front of one 0.93 and 0.74 of
        // exp(-sigma L) at 64, 0.99 and 1.00 at 1; tests/path_trace.rs, 2026-12-21). The random
        // numbers are keyed by (pixel, sample), so the split changes rounding, not the estimate.
        let per_dispatch = if crate::util::cpu_adapter(&self.device) {
            if spec.isos {
                1
            } else {
                ps.samples_per_frame.min(CPU_SAMPLES_PER_DISPATCH)
            }
        } else {
            ps.samples_per_frame
        };
        let samples = match debug {
            PathDebug::Media => 1,
            PathDebug::Off => per_dispatch.min(ps.spp.saturating_sub(pb.samples)),
        };
        if samples == 0 {
            return Ok(FrameInfo::default());
        }
        let params = PathParams {
            sample_base: pb.samples,
            samples,
            seed: ps.seed,
            max_bounces: ps.max_bounces,
            rr_start: ps.rr_start,
            mode: if debug == PathDebug::Media { PT_MODE_MEDIA } else { PT_MODE_PATHS },
            flags: if ps.jitter { PT_FLAG_JITTER } else { 0 } | if self.path_nee { 0 } else { PT_FLAG_NO_NEE },
            majorant_scale: self.path_majorant_scale,
            albedo: ps.albedo,
            g: ps.g,
            aperture,
            focus,
        };
        self.queue.write_buffer(&pb.params, 0, bytemuck::bytes_of(&params));
        let timer = self.timer.as_ref().filter(|_| self.timing);
        let mut enc = self.device.create_command_encoder(&wgpu::CommandEncoderDescriptor { label: Some("vrt path frame") });
        {
            let mut pass = enc.begin_compute_pass(&wgpu::ComputePassDescriptor { label: Some("path trace"), timestamp_writes: timer.map(|t| t.writes()) });
            self.path.dispatch(&self.device, &mut pass, &scene.bind_group, pb, size, spec);
        }
        pb.samples += samples;
        let total = pb.samples;
        // Denoised: the a-trous filter over the running mean, resolved into the target instead.
        if ps.denoise && debug == PathDebug::Off {
            let denoiser = self.path.denoiser.get_or_init(|| super::denoise::Denoiser::new(&self.device));
            let denoiser = denoiser.as_ref().map_err(|e| GpuError::Other(format!("the denoiser: {e}")))?;
            let pb = target.path.as_ref().expect("made above");
            let inputs = super::denoise::DenoiseInputs {
                width: size[0],
                height: size[1],
                color: &pb.color,
                moments: &Slot::whole(&pb.moments),
                samples: total,
                albedo: &pb.albedo,
                normal_depth: &pb.normal_depth,
                out: &Slot::whole(&pb.denoised),
            };
            denoiser.encode(&self.device, &mut enc, &inputs, &Default::default());
            self.path.encode_resolve(&self.device, &mut enc, &scene.bind_group, target, &pb.denoised);
        }
        let gpu_ms = self.finish_frame(enc, target, timer)?;
        Ok(FrameInfo { gpu_ms, ..Default::default() })
    }

    /// Sets the environment light of the path integrator's frames (`None`: black, and the
    /// background colour lights the scene as a uniform environment). Loads and uploads a map
    /// file; errors name it.
    pub fn set_environment(&self, env: Option<&vrt_core::Environment>) -> Result<(), GpuError> {
        let e = super::environment::EnvironmentGpu::new(&self.device, &self.queue, &self.path.env_layout, env)?;
        *self.path.env.lock().unwrap_or_else(|e| e.into_inner()) = e;
        Ok(())
    }

    /// Renders a whole still into `target` from a fresh accumulation: one frame for the direct
    /// integrator; for the path integrator frames until `settings.path.spp` samples per pixel
    /// are in. Submits; returns the last frame's info (its GPU time is the last frame's).
    pub fn render_still(&self, scene: &PreparedScene, target: &mut RenderTarget, camera: &Camera, settings: &RenderSettings) -> Result<FrameInfo, GpuError> {
        target.reset_accumulation();
        let mut info = self.render(scene, target, camera, settings)?;
        if settings.integrator == Integrator::Path {
            while target.path_samples() < settings.path.spp {
                info = self.render(scene, target, camera, settings)?;
            }
        }
        Ok(info)
    }
}
