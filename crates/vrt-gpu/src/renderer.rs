//! The renderer: the thesis's interface made idiomatic. Create it on a device and queue you own,
//! `prepare` a scene (the thesis's "compile"), then `render` frames with any camera and read back.
//!
//! ```no_run
//! # fn main() -> Result<(), vrt_gpu::GpuError> {
//! let ctx = vrt_gpu::GpuContext::new(None)?;
//! let renderer = vrt_gpu::Renderer::new(&ctx.device, &ctx.queue)?;
//! let scene = vrt_core::default_scene();
//! let prepared = renderer.prepare(&scene)?;
//! let mut target = renderer.create_target(640, 480)?;
//! renderer.render(&prepared, &mut target, &scene.camera, &scene.settings)?;
//! let rgba8 = target.read_rgba8(&ctx.device, &ctx.queue)?;
//! # Ok(()) }
//! ```

use vrt_core::{Camera, RenderSettings, Scene, TransferFunction};

use crate::gpu_error::{scoped, DeviceHealth, ErrorScope};
use crate::jobs::{LUT_SIZE, MACROCELL};
use crate::layout::*;
use crate::passes::ao_volume::AoVolumePass;
use crate::passes::light_volume::{light_step, LightVolumePass};
use crate::passes::macrocells::MacrocellPass;
use crate::passes::preintegration::PreintPass;
use crate::passes::primary::{PrimaryPass, Specialisation};
use crate::plan::luts::reference_length;
use crate::plan::Change;
use crate::scene_gpu::macrocells::MacrocellGrid;
use crate::scene_gpu::{GpuWrite, PreparedScene, SceneUpdate};
use crate::target::RenderTarget;
use crate::timing::GpuTimer;
use crate::GpuError;

/// How volume AO is computed (surface AO always traces rays).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum AoMode {
    /// An AO volume precomputed on the GPU (rebuilt when the transfer function or the AO
    /// parameters change) and read once per sample. The default. Needs the scene to be prepared
    /// with AO on; otherwise falls back to `Full`.
    Precomputed,
    /// All directions marched per sample, every frame (the reference).
    Full,
    /// A few random directions per frame, averaged across frames while the view rests.
    Progressive { directions_per_frame: u32 },
}

/// How volume self-shadowing (`VolumeDisplay::shadows`) finds the light reaching each sample.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum ShadowMode {
    /// A light-transmittance grid per self-shadowed instance, precomputed on the GPU (rebuilt when
    /// a light, a transfer function, an isosurface or a clipping plane changes) and read once per
    /// sample. The default.
    LightVolume,
    /// A shadow ray per light from every sample, every frame (the reference; slow).
    Rays,
}

/// What a frame did.
#[derive(Clone, Copy, Debug, Default)]
pub struct FrameInfo {
    /// GPU time of the passes in milliseconds, when timestamps were requested and are available.
    pub gpu_ms: Option<f64>,
    /// The volumes were marched with pre-integrated transfer functions (asked for by
    /// `RenderSettings::preintegrate` and available: [`PreparedScene::preint_ready`]).
    pub preintegrated: bool,
    /// The tables were (re)built in this frame.
    pub preint_built: bool,
}

pub struct Renderer {
    pub(crate) device: wgpu::Device,
    pub(crate) queue: wgpu::Queue,
    scene_layout: wgpu::BindGroupLayout,
    primary: PrimaryPass,
    /// The path-tracing pass (`settings.integrator = Path`; `passes::path_trace_render`).
    pub(crate) path: crate::passes::path_trace::PathTracePass,
    macrocells: MacrocellPass,
    ao_pass: AoVolumePass,
    light_pass: LightVolumePass,
    preint_pass: PreintPass,
    pub(crate) timer: Option<GpuTimer>,
    health: DeviceHealth,
    /// Set to true to time every frame with timestamp queries (blocks on the result).
    pub timing: bool,
    /// Count the direct integrator's work ([`crate::WorkCounters`], read by
    /// [`RenderTarget::read_counters`]; the sample and cell counts too) in every frame. Off by
    /// default: the counting kernel sums per workgroup with atomics and barriers, which cost
    /// every adapter a little and SwiftShader (the browser's CPU adapter) much more
    /// (docs/performance.md). The lost-box count ([`RenderTarget::read_lost_box_pixels`]) is
    /// kept either way. The pictures are the same.
    pub work_counters: bool,
    pub ao_mode: AoMode,
    pub shadow_mode: ShadowMode,
    /// How volumes are stored on the GPU (dense or bricked, sparse residency, memory budget);
    /// read by [`Renderer::prepare`].
    pub storage: crate::StorageOptions,
    /// Debug mode: write closest-hit ids and t instead of colour (tests).
    pub debug_hits: bool,
    /// Debug mode: write the first isosurface hit's world normal (xyz) and t (w; -1 for none)
    /// instead of colour (tests).
    pub debug_iso: bool,
    /// Debug mode of the path integrator (tests: media transmittance and free paths).
    pub path_debug: crate::passes::path_trace::PathDebug,
    /// Factor (>= 1) on the path integrator's majorants: 1 normally; tests loosen them.
    pub path_majorant_scale: f32,
    /// Test switch of the path integrator: false turns next-event estimation off (lights and
    /// the environment are then reached only by the paths' own BSDF and phase sampling, with
    /// full weight; delta lights are not reached at all). True normally.
    pub path_nee: bool,
}

impl Renderer {
    /// Builds the pipelines on the given device. Shader errors name the file and line.
    ///
    /// The renderer sets the device's device-lost callback and its uncaptured-error handler
    /// (which records instead of panicking; see [`crate::gpu_error`]): after a loss every call
    /// returns [`GpuError::DeviceLost`].
    pub fn new(device: &wgpu::Device, queue: &wgpu::Queue) -> Result<Self, GpuError> {
        let health = DeviceHealth::install(device);
        health.install_error_handler(device);
        let (scene_layout, primary, path, timer, macrocells, ao_pass, light_pass, preint_pass) = scoped(
            device,
            || "the render pipelines".to_string(),
            || -> Result<_, GpuError> {
                let scene_layout = crate::scene_gpu::bindings::scene_layout(device);
                let primary = PrimaryPass::new(device, &scene_layout)?;
                let path = crate::passes::path_trace::PathTracePass::new(device, queue, &scene_layout)?;
                let timer = GpuTimer::new(device, queue);
                let macrocells = MacrocellPass::new(device)?;
                let ao_pass = AoVolumePass::new(device, &scene_layout)?;
                let light_pass = LightVolumePass::new(device, &scene_layout)?;
                let preint_pass = PreintPass::new(device, &scene_layout)?;
                Ok((scene_layout, primary, path, timer, macrocells, ao_pass, light_pass, preint_pass))
            },
        )??;
        Ok(Self {
            device: device.clone(),
            queue: queue.clone(),
            scene_layout,
            primary,
            path,
            macrocells,
            timer,
            health,
            timing: false,
            work_counters: false,
            ao_mode: AoMode::Precomputed,
            shadow_mode: ShadowMode::LightVolume,
            storage: Default::default(),
            debug_hits: false,
            debug_iso: false,
            path_debug: Default::default(),
            path_majorant_scale: 1.0,
            path_nee: true,
            ao_pass,
            light_pass,
            preint_pass,
        })
    }

    /// The record of the device's loss and of errors no error scope caught.
    pub fn health(&self) -> &DeviceHealth {
        &self.health
    }

    /// `Err(GpuError::DeviceLost)` once the device is lost: drop this renderer and its prepared
    /// scenes, open a new device, build a new renderer and prepare the scene again.
    pub fn check_device(&self) -> Result<(), GpuError> {
        self.health.check()
    }

    pub fn device(&self) -> &wgpu::Device {
        &self.device
    }
    pub fn queue(&self) -> &wgpu::Queue {
        &self.queue
    }
    pub fn has_timestamps(&self) -> bool {
        self.timer.is_some()
    }
    pub fn scene_layout(&self) -> &wgpu::BindGroupLayout {
        &self.scene_layout
    }

    /// Uploads a scene: validation, GPU limit checks, BVH build, textures and buffers.
    /// GPU failures (out of memory, limits) come back as errors naming what was being created.
    pub fn prepare(&self, scene: &Scene) -> Result<PreparedScene, GpuError> {
        self.prepare_with(scene, &self.storage)
    }

    /// [`Renderer::prepare`] with these storage options instead of [`Renderer::storage`] (the
    /// prepared scene keeps them: an update that prepares it again uses them too).
    pub fn prepare_with(&self, scene: &Scene, storage: &crate::StorageOptions) -> Result<PreparedScene, GpuError> {
        self.check_device()?;
        let scope = ErrorScope::push(&self.device);
        let prepared = PreparedScene::new(&self.device, &self.queue, scene, &self.scene_layout, storage)?;
        self.classify_macrocells(&prepared);
        scope.pop(|| format!("the scene upload ({} volumes, {} meshes)", scene.volumes.len(), scene.meshes.len()))?;
        self.check_device()?;
        Ok(prepared)
    }

    /// The macrocells of a new upload: the texel ranges of its dense volumes, then every
    /// instance's classification.
    fn classify_macrocells(&self, p: &PreparedScene) {
        let (mc, luts) = (&p.macrocells, &p.volumes.lut_buffer);
        for (job, slot) in MacrocellGrid::range_jobs(p.plan()) {
            self.macrocells.run(&self.device, &self.queue, p.atlas.view_of(&slot), &mc.minmax, luts, &mc.cells, &job, false);
        }
        for job in p.plan().classify_jobs() {
            self.macrocells.run(&self.device, &self.queue, &p.atlas.view, &mc.minmax, luts, &mc.cells, &job, true);
        }
    }

    /// Classifies instance `k`'s macrocells again (after its LUT or levels changed).
    fn reclassify(&self, p: &PreparedScene, k: usize) {
        if let Some(job) = p.plan().classify_job(&p.plan().states[k]) {
            let mc = &p.macrocells;
            self.macrocells.run(&self.device, &self.queue, &p.atlas.view, &mc.minmax, &p.volumes.lut_buffer, &mc.cells, &job, true);
        }
    }

    /// Classifies the macrocells of every instance of volume `volume` again, after their texel
    /// ranges changed on the GPU (a volume streamed from its file's levels: call it when
    /// `stream::StreamStats::tightened` is not 0, before the next frame).
    pub fn reclassify_volume(&self, p: &PreparedScene, volume: usize) {
        for k in 0..p.plan().states.len() {
            if p.plan().states[k].volume == volume {
                self.reclassify(p, k);
            }
        }
    }

    /// Runs the classifications `writes` ask for (`GpuWrite::Classify`), each once, and returns
    /// the writes without duplicates.
    fn finish_writes(&self, p: &PreparedScene, writes: impl IntoIterator<Item = GpuWrite>) -> Vec<GpuWrite> {
        let mut out = Vec::new();
        for w in writes {
            if out.contains(&w) {
                continue;
            }
            if let GpuWrite::Classify(k) = w {
                self.reclassify(p, k);
            }
            out.push(w);
        }
        out
    }

    /// A render target of the given size.
    pub fn create_target(&self, width: u32, height: u32) -> Result<RenderTarget, GpuError> {
        self.check_device()?;
        let bytes = width as u64 * height as u64 * 36;
        scoped(
            &self.device,
            || format!("a {width}x{height} render target ({})", vrt_core::io::human_bytes(bytes)),
            || RenderTarget::new(&self.device, width, height),
        )?
    }

    /// Replaces the transfer function of volume instance `instance`: rewrites its LUT, its record
    /// and its macrocell classification (largest extinction per cell) without re-uploading the
    /// volume. Touches no other instance. Returns what was written.
    pub fn set_transfer(&self, scene: &mut PreparedScene, instance: usize, tf: &TransferFunction) -> Result<Vec<GpuWrite>, GpuError> {
        self.check_device()?;
        let st = scene.states().get(instance).ok_or_else(|| GpuError::Other(format!("no volume instance {instance}")))?;
        tf.validate().map_err(|source| GpuError::Scene(vrt_core::SceneError::Transfer { instance, volume: format!("volume {}", st.volume), source }))?;
        if st.shared {
            return Err(GpuError::Other(format!(
                "volume instance {instance} shares its LUT with other instances of the same volume and transfer function (the scene has more instances than the LUT buffer holds one each); change the scene and call Renderer::update, which prepares it again"
            )));
        }
        if let Some(g) = &scene.atlas().grids[st.volume] {
            let slot = st.slot.expect("a bricked volume is uploaded");
            let need = crate::plan::atlas::instance_need(&slot, tf, &st.display);
            if !g.covers(&g.needed(&[need], true, false)) {
                return Err(GpuError::Other(format!(
                    "volume instance {instance}'s new transfer function shows bricks of its sparse volume that are not on the GPU; change the scene and call Renderer::update, which uploads them"
                )));
            }
        }
        let writes = scene.set_transfer(&self.queue, instance, tf);
        Ok(self.finish_writes(scene, writes))
    }

    /// Replaces the lights without re-uploading the scene. The count may shrink, or grow up to
    /// the count the scene was prepared with (else prepare again).
    pub fn set_lights(&self, scene: &mut PreparedScene, lights: &[vrt_core::Light]) -> Result<(), GpuError> {
        for (index, l) in lights.iter().enumerate() {
            l.validate().map_err(|source| GpuError::Scene(vrt_core::SceneError::Light { index, source }))?;
        }
        let capacity = scene.plan().light_capacity;
        if lights.len() > capacity {
            return Err(GpuError::Other(format!("{} lights but the scene was prepared with room for {capacity}; prepare it again", lights.len())));
        }
        scene.set_lights(&self.queue, lights);
        Ok(())
    }

    /// Brings a prepared scene in line with `scene`, rewriting only what changed: a transfer
    /// function rewrites that instance's LUT, record and classification; isosurface levels and
    /// colours, DVR and lighting toggles, self-shadowing, clipping (scene planes, instance planes
    /// and boxes, their number included), the colour map and range of colouring by a second
    /// volume, and lights are rewritten in place; a change of structure (volumes, meshes,
    /// molecules, instances, transforms, visibility, the number of isosurfaces of an instance,
    /// which volume colours it, AO turned on, more lights)
    /// prepares the scene again. Returns what was written. Data arrays are compared by identity
    /// (address and length): after editing voxels in place, call `prepare`.
    pub fn update(&self, prepared: &mut PreparedScene, scene: &Scene) -> Result<SceneUpdate, GpuError> {
        self.check_device()?;
        let changes = prepared.plan().diff(scene)?;
        if let Some(Change::Prepare(_)) = changes.first() {
            let storage = prepared.storage();
            *prepared = self.prepare_with(scene, &storage)?;
            return Ok(SceneUpdate { writes: vec![GpuWrite::Full] });
        }
        let mut writes = Vec::new();
        for change in &changes {
            writes.extend(prepared.apply(&self.queue, scene, change));
        }
        // A molecule frame whose rebuilt BVH no longer fits the buffers asks for a new upload.
        if writes.contains(&GpuWrite::Full) {
            let storage = prepared.storage();
            *prepared = self.prepare_with(scene, &storage)?;
            return Ok(SceneUpdate { writes: vec![GpuWrite::Full] });
        }
        // Classified after every change is in the plan (the levels included).
        Ok(SceneUpdate { writes: self.finish_writes(prepared, writes) })
    }

    /// The scene block: the scene's roots and counts and the settings that shape how it is
    /// marched and shaded (no camera, no target: the precomputes read only this).
    pub(crate) fn scene_block(&self, scene: &PreparedScene, s: &RenderSettings) -> GpuFrame {
        let mut flags = 0;
        if s.shadows {
            flags |= FLAG_SHADOWS;
            if s.volume_shadows {
                flags |= FLAG_VOLUME_SHADOWS;
            }
        }
        if s.transparency {
            flags |= FLAG_TRANSPARENCY;
        }
        if s.ao.enabled {
            flags |= FLAG_AO;
        }
        if s.empty_space_skipping {
            flags |= FLAG_ESS;
            if s.skip_walk == vrt_core::SkipWalk::Distance {
                flags |= FLAG_DISTANCE_WALK;
            }
        }
        if s.ao.enabled && self.ao_mode == AoMode::Precomputed && scene.has_ao_volume() {
            flags |= FLAG_AO_VOLUME_TEX;
        }
        let factor = scene.states().iter().filter_map(|s| s.shadow_slot.map(|sl| sl.factor)).max().unwrap_or(1);
        GpuFrame {
            flags,
            mesh_root: scene.accel.mesh_tlas_root,
            volume_root: scene.accel.volume_tlas_root,
            molecule_root: scene.accel.molecule_tlas_root,
            light_count: scene.plan().lights.len() as u32,
            volume_instance_count: scene.volume_instance_count(),
            mesh_instance_count: scene.mesh_instance_count(),
            lut_size: LUT_SIZE as u32,
            macrocell_size: MACROCELL,
            ao_directions: s.ao.directions,
            ao_steps: s.ao.steps,
            scene_clip_count: scene.plan().clips.scene_count,
            surface_clip_count: scene.plan().clips.surface_count,
            early_termination: s.early_termination,
            ambient: s.ambient,
            ao_strength: s.ao.strength,
            surface_ao_radius: s.ao.surface_radius,
            ao_radius_voxels: s.ao.radius_voxels,
            // Adaptive step budget as optical depth per step (0: off; needs the macrocells).
            adaptive_depth: if s.empty_space_skipping { -(1.0 - s.adaptive_step.min(0.5)).ln() } else { 0.0 },
            step_size: s.step_size,
            light_step: light_step(s.step_size, factor),
            ..scene.pack_bases()
        }
    }

    /// The per-view block: the camera, the image and the target's progressive accumulation.
    pub(crate) fn view_block(&self, target: &RenderTarget, camera: &Camera, s: &RenderSettings) -> GpuView {
        // The whole image's aspect: a tile (RenderTarget::set_window) is a window of its plane.
        let aspect = target.window[2] as f32 / target.window[3] as f32;
        let b = camera.basis(aspect);
        let mut flags = 0;
        if self.debug_hits {
            flags |= FLAG_DEBUG_HITS;
        }
        if self.debug_iso {
            flags |= FLAG_DEBUG_ISO;
        }
        if b.orthographic {
            flags |= FLAG_ORTHO;
        }
        let mut per_frame = s.ao.directions;
        let mut blend = 1.0;
        if let (true, AoMode::Progressive { directions_per_frame }) = (s.ao.enabled, self.ao_mode) {
            flags |= FLAG_AO_PROGRESSIVE;
            per_frame = directions_per_frame.max(1);
            blend = 1.0 / (target.accumulated as f32 + 1.0);
        }
        GpuView {
            eye: b.eye.into(),
            frame_index: target.accumulated,
            cam_u: b.u.into(),
            flags,
            cam_v: b.v.into(),
            width: target.width,
            cam_w: b.w.into(),
            height: target.height,
            background: s.background,
            max_layers: s.max_layers,
            ao_directions_per_frame: per_frame,
            ao_seed: 0x9e37_79b9,
            ao_blend: blend,
            window: target.window,
        }
    }

    /// Renders one frame into `target` (submits; does not wait unless timing is on).
    pub fn render(&self, scene: &PreparedScene, target: &mut RenderTarget, camera: &Camera, settings: &RenderSettings) -> Result<FrameInfo, GpuError> {
        self.check_device()?;
        let scope = ErrorScope::push(&self.device);
        let info = self.render_frame(scene, target, camera, settings)?;
        scope.pop(|| format!("a {}x{} frame (pipelines compiled on first use, bind groups, dispatch)", target.width, target.height))?;
        self.check_device()?;
        Ok(info)
    }

    fn render_frame(&self, scene: &PreparedScene, target: &mut RenderTarget, camera: &Camera, settings: &RenderSettings) -> Result<FrameInfo, GpuError> {
        settings.validate().map_err(|e| GpuError::Scene(e.into()))?;
        camera.validate().map_err(|e| GpuError::Scene(e.into()))?;
        let frame = self.scene_block(scene, settings);
        self.queue.write_buffer(&scene.frame_buffer, 0, bytemuck::bytes_of(&frame));
        self.queue.write_buffer(&scene.view_buffer, 0, bytemuck::bytes_of(&self.view_block(target, camera, settings)));
        if settings.integrator == vrt_core::Integrator::Path {
            return self.render_path_frame(scene, target, camera, settings);
        }
        // The target's output bind group is made once, not every frame.
        if target.outputs.is_none() {
            target.outputs = Some(self.primary.bind_group(&self.device, target));
        }
        let outputs = target.outputs.as_ref().expect("just set");
        let mut enc = self.device.create_command_encoder(&wgpu::CommandEncoderDescriptor { label: Some("vrt frame") });
        let timer = self.timer.as_ref().filter(|_| self.timing);
        if frame.flags & FLAG_AO_VOLUME_TEX != 0 {
            let key = (settings.ao.radius_voxels, settings.ao.directions, settings.ao.steps, scene.ao.generation.get());
            if scene.ao.built.get() != Some(key) {
                self.ao_pass.encode(&self.device, &self.queue, &mut enc, &scene.bind_group, &scene.ao.texture, scene.states());
                scene.ao.built.set(Some(key));
            }
        }
        let shadow_rays = self.shadow_mode == ShadowMode::Rays;
        if !shadow_rays {
            self.encode_light_volume(scene, &frame, &mut enc, false);
        }
        // Pre-integration, when asked for and the scene holds its tables (else the midpoint
        // rule; `PreparedScene::preint_unavailable` says why): the tables are built for the
        // frame's step when a LUT or the step changed since they were.
        let preint = settings.preintegrate && scene.preint_ready();
        let mut preint_built = false;
        if preint {
            let key = (settings.step_size.to_bits(), scene.preint.generation.get());
            if scene.preint.built.get() != Some(key) {
                self.preint_pass.encode(&self.device, &self.queue, &mut enc, &scene.bind_group, &scene.preint.texture, scene.preint.layers, settings.step_size);
                scene.preint.built.set(Some(key));
                preint_built = true;
            }
        }
        {
            let mut pass = enc.begin_compute_pass(&wgpu::ComputePassDescriptor { label: Some("primary"), timestamp_writes: timer.map(|t| t.writes()) });
            let spec = specialisation(scene, frame.flags, shadow_rays, preint).with(Specialisation::COUNTERS, self.work_counters);
            self.primary.dispatch(&self.device, &mut pass, &scene.bind_group, outputs, [target.width, target.height], spec);
        }
        let gpu_ms = self.finish_frame(enc, target, timer)?;
        Ok(FrameInfo { gpu_ms, preintegrated: preint, preint_built })
    }

    /// The end of every frame, either integrator: resolves the timestamps (when timing), submits
    /// `enc`, counts the frame into the target's accumulation and reads the GPU time back.
    pub(crate) fn finish_frame(&self, mut enc: wgpu::CommandEncoder, target: &mut RenderTarget, timer: Option<&GpuTimer>) -> Result<Option<f64>, GpuError> {
        if let Some(t) = timer {
            t.resolve(&mut enc);
        }
        self.queue.submit([enc.finish()]);
        target.accumulated = target.accumulated.saturating_add(1);
        timer.map(|t| t.read_ms(&self.device, &self.queue)).transpose()
    }

    /// What of the scene block the light pass reads, as the key of its build: the scene block
    /// with the flags its shadow rays do not test and the primary march's step cleared (the
    /// light-grid pipeline marches at `light_step`, cell by cell: `LIGHT_GRID`), so that turning
    /// AO on or moving the primary step within the light step does not rebuild.
    fn light_key(frame: &GpuFrame) -> GpuFrame {
        GpuFrame { flags: frame.flags & (FLAG_SHADOWS | FLAG_TRANSPARENCY | FLAG_ESS), step_size: 0.0, ..*frame }
    }

    /// Encodes the light-atlas build when the scene has self-shadowed volumes and what the
    /// atlas depends on changed since it was built (or always, with `force`); `frame` is what
    /// the scene block holds when `enc` runs. Returns whether it did.
    fn encode_light_volume(&self, scene: &PreparedScene, frame: &GpuFrame, enc: &mut wgpu::CommandEncoder, force: bool) -> bool {
        if !scene.has_self_shadows() {
            return false;
        }
        let lf = Self::light_key(frame);
        let generation = scene.shadow.generation.get();
        let lights = &scene.plan().lights;
        if !force && scene.shadow.built.borrow().as_ref().is_some_and(|k| k.matches(&lf, lights, generation)) {
            return false;
        }
        self.light_pass.encode(&self.device, &self.queue, enc, &scene.bind_group, &scene.shadow.texture, scene.states(), &scene.accel.volume_instances);
        *scene.shadow.built.borrow_mut() = Some(crate::scene_gpu::ShadowKey { frame: lf, lights: lights.clone(), generation });
        true
    }

    /// Builds the light atlas of the self-shadowed volumes now (normally `render` does it when
    /// needed) and waits; returns the wall time in milliseconds. Errors if no volume is
    /// self-shadowed.
    pub fn precompute_shadows(&self, scene: &PreparedScene, settings: &RenderSettings) -> Result<f64, GpuError> {
        if !scene.has_self_shadows() {
            return Err(GpuError::Other("no volume instance is self-shadowed (VolumeDisplay::shadows): there is no light atlas to build".into()));
        }
        let frame = self.scene_block(scene, settings);
        self.queue.write_buffer(&scene.frame_buffer, 0, bytemuck::bytes_of(&frame));
        self.wait()?;
        let t = std::time::Instant::now();
        let mut enc = self.device.create_command_encoder(&wgpu::CommandEncoderDescriptor { label: Some("light volume") });
        self.encode_light_volume(scene, &frame, &mut enc, true);
        self.queue.submit([enc.finish()]);
        self.wait()?;
        Ok(t.elapsed().as_secs_f64() * 1e3)
    }

    /// Builds the precomputed AO volume now (normally `render` does it when needed) and waits;
    /// returns the wall time in milliseconds. Errors if the scene was prepared without AO.
    pub fn precompute_ao(&self, scene: &PreparedScene, settings: &RenderSettings) -> Result<f64, GpuError> {
        if !scene.has_ao_volume() {
            return Err(GpuError::Other("the scene was prepared with AO off: there is no AO volume to build".into()));
        }
        let frame = self.scene_block(scene, settings);
        self.queue.write_buffer(&scene.frame_buffer, 0, bytemuck::bytes_of(&frame));
        self.wait()?;
        let t = std::time::Instant::now();
        let mut enc = self.device.create_command_encoder(&wgpu::CommandEncoderDescriptor { label: Some("ao volume") });
        self.ao_pass.encode(&self.device, &self.queue, &mut enc, &scene.bind_group, &scene.ao.texture, scene.states());
        self.queue.submit([enc.finish()]);
        self.wait()?;
        scene.ao.built.set(Some((settings.ao.radius_voxels, settings.ao.directions, settings.ao.steps, scene.ao.generation.get())));
        Ok(t.elapsed().as_secs_f64() * 1e3)
    }

    /// Reads back the precomputed occlusion (0 = unoccluded, 1 = fully) of volume instance
    /// `instance`, x fastest, on its AO grid (`scene.states()[instance].ao_slot`). For tests.
    pub fn read_ao_volume(&self, scene: &PreparedScene, instance: usize) -> Result<Vec<f32>, GpuError> {
        let slot =
            scene.states().get(instance).and_then(|s| s.ao_slot).ok_or_else(|| GpuError::Other(format!("volume instance {instance} has no AO volume")))?;
        let [nx, ny, nz] = slot.dims;
        let pitch = nx.div_ceil(256) * 256;
        let size = pitch as u64 * ny as u64 * nz as u64;
        let buf = self.device.create_buffer(&wgpu::BufferDescriptor {
            label: Some("ao readback"),
            size,
            usage: wgpu::BufferUsages::COPY_DST | wgpu::BufferUsages::COPY_SRC,
            mapped_at_creation: false,
        });
        let mut enc = self.device.create_command_encoder(&Default::default());
        enc.copy_texture_to_buffer(
            wgpu::TexelCopyTextureInfo {
                texture: &scene.ao.texture,
                mip_level: 0,
                origin: wgpu::Origin3d { x: 0, y: 0, z: slot.z_offset },
                aspect: wgpu::TextureAspect::All,
            },
            wgpu::TexelCopyBufferInfo { buffer: &buf, layout: wgpu::TexelCopyBufferLayout { offset: 0, bytes_per_row: Some(pitch), rows_per_image: Some(ny) } },
            wgpu::Extent3d { width: nx, height: ny, depth_or_array_layers: nz },
        );
        self.queue.submit([enc.finish()]);
        let bytes = crate::util::read_buffer(&self.device, &self.queue, &buf, size)?;
        let mut out = Vec::with_capacity((nx * ny * nz) as usize);
        for z in 0..nz {
            for y in 0..ny {
                let row = ((z * ny + y) * pitch) as usize;
                out.extend(bytes[row..row + nx as usize].iter().map(|&b| b as f32 / 255.0));
            }
        }
        Ok(out)
    }

    /// Blocks until the GPU is idle.
    pub fn wait(&self) -> Result<(), GpuError> {
        self.check_device()?;
        self.device.poll(wgpu::PollType::wait_indefinitely()).map(|_| ()).map_err(|e| GpuError::Other(e.to_string()))?;
        self.check_device()
    }
}

/// World length of one voxel of an instance (re-exported helper for tests).
pub fn instance_reference_length(scene: &Scene, instance: usize) -> f32 {
    let vi = &scene.volume_instances[instance];
    reference_length(&scene.volumes[vi.volume], &vi.transform)
}

/// The primary pipeline's specialisation for a prepared scene and its frame's scene-block
/// `flags` (`shadow_rays`: self-shadowing by per-sample shadow rays; `preint`: pre-integrated
/// transfer functions, tables built).
pub fn specialisation(scene: &PreparedScene, flags: u32, shadow_rays: bool, preint: bool) -> Specialisation {
    let vols = scene.accel.volume_tlas_root != crate::layout::NONE;
    let iso = vols && scene.has_iso();
    // Volume AO by rays per sample: AO on, and not every volume reads an AO volume.
    let ao_rays = flags & FLAG_AO != 0 && (flags & FLAG_AO_VOLUME_TEX == 0 || !scene.every_ao_volume());
    let meshes = scene.accel.mesh_tlas_root != crate::layout::NONE;
    let molecules = scene.accel.molecule_tlas_root != crate::layout::NONE;
    Specialisation::default()
        .with(Specialisation::MESHES, meshes)
        .with(Specialisation::MOLECULES, molecules)
        .with(Specialisation::VOLUMES, vols)
        .with(Specialisation::OVERLAP, vols && scene.volume_instance_count() > 1)
        .with(Specialisation::ISO, iso)
        .with(Specialisation::SHADOW_RAYS, iso && shadow_rays && scene.has_self_shadows())
        .with(Specialisation::ISO_LEVELS, iso && scene.has_iso_levels())
        .with(Specialisation::PREINT, vols && preint)
        .with(Specialisation::BRICKS, vols && scene.has_bricks())
        .with(Specialisation::AO_RAYS, ao_rays)
        .with(Specialisation::SURFACE_CLIP, (meshes || molecules) && scene.plan().clips.surface_count > 0)
}
