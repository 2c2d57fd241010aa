//! `vrt bench`: the headless benchmark. Named standard scenes × effect settings; per
//! configuration a warm-up, then many frames timed with GPU timestamps (where the adapter has
//! them) and wall clock; median and p95, fps, rays/s, volume samples/s, macrocells visited per
//! ray and GPU memory. With `--ceiling`, also the texture-rate ceiling of each atlas format (a
//! dense trilinear march of the big synthetic volume with no compositing, `vrt_gpu::ceiling`),
//! and every row's samples/s as a share of the ceiling of its volumes' format.

use std::path::PathBuf;
use std::time::Instant;

use anyhow::Result;
use clap::Args;
use serde::Serialize;
use vrt_core::{RenderSettings, Scene};

mod configs;
mod stream;

use super::render::{median_and_spread, scene_from_inputs, EffectArgs};
use super::{open_gpu, GpuArgs, RawArgs};
use configs::{big_scene, large_configs, standard_configs, Config};

#[derive(Args, Debug)]
pub struct BenchArgs {
    /// Only configurations whose name contains this.
    #[arg(long)]
    pub scene: Option<String>,
    /// Measured frames per configuration.
    #[arg(long, default_value_t = 100)]
    pub frames: u32,
    /// Warm-up frames per configuration.
    #[arg(long, default_value_t = 10)]
    pub warmup: u32,
    /// Tiny run for CI: 2 frames, small sizes, small volumes (a run, not a timing).
    #[arg(long)]
    pub quick: bool,
    /// Print JSON instead of a markdown table.
    #[arg(long)]
    pub json: bool,
    /// Benchmark these volume files instead of the standard scenes.
    #[arg(long)]
    pub volume: Vec<PathBuf>,
    /// Benchmark these mesh files (with --volume, or alone).
    #[arg(long)]
    pub mesh: Vec<PathBuf>,
    /// Volume AO strategy: precomputed (AO volume, the default), progressive (2 directions per
    /// frame) or full (all directions per sample every frame).
    #[arg(long, default_value = "precomputed")]
    pub ao_mode: String,
    /// Edge of the synthetic large volume (default 512).
    #[arg(long, default_value_t = 512)]
    pub big: u32,
    /// Also measure the texture-rate ceiling (a dense trilinear march of the big volume's box
    /// with no compositing, R8Unorm and R16Float) and report every row's samples/s as a share
    /// of it.
    #[arg(long)]
    pub ceiling: bool,
    /// Also write each configuration's last frame to `DIR/<configuration>.png` (for comparing
    /// pictures before and after a change).
    #[arg(long, value_name = "DIR")]
    pub png_dir: Option<PathBuf>,
    /// Empty-space skipping walk of every configuration: distance (leave empty cubes of
    /// macrocells in one step, the default) or cells (one macrocell per step). The
    /// `*_cellwalk` row always uses cells.
    #[arg(long, value_enum, default_value_t = SkipWalkArg::Distance)]
    pub skip_walk: SkipWalkArg,
    /// Also print every row's work counters per ray (samples, macrocells, BVH nodes, primitives,
    /// texel and table reads, shadow steps; the same on every adapter). JSON always has them.
    #[arg(long)]
    pub counters: bool,
    /// Instead of the standard rows, the streamed-storage row: a generated u16 volume of --big
    /// voxels a side streamed through a brick cache of BYTES (first coarse picture, frames and
    /// time to full refinement, bricks per frame).
    #[arg(long, value_name = "BYTES")]
    pub stream_cache: Option<String>,
    #[command(flatten)]
    pub effects: EffectArgs,
    #[command(flatten)]
    pub storage: super::StorageArgs,
    #[command(flatten)]
    pub gpu: GpuArgs,
    #[command(flatten)]
    pub raw: RawArgs,
}

/// `--skip-walk`: [`vrt_core::SkipWalk`] on the command line.
#[derive(Clone, Copy, Debug, PartialEq, Eq, clap::ValueEnum)]
pub enum SkipWalkArg {
    Distance,
    Cells,
}

#[derive(Serialize, Debug, Clone)]
pub struct BenchResult {
    pub name: String,
    pub width: u32,
    pub height: u32,
    pub settings: String,
    pub frames: u32,
    pub gpu_ms_median: Option<f64>,
    pub gpu_ms_p95: Option<f64>,
    pub wall_ms_median: f64,
    pub wall_ms_p95: f64,
    pub fps: f64,
    pub rays_per_s: f64,
    pub samples_per_frame: u64,
    pub samples_per_s: f64,
    /// Macrocells examined by the skipping walks in one frame (primary and shadow rays), and
    /// per pixel.
    pub cells_per_frame: u64,
    pub cells_per_ray: f64,
    /// Texture format of the row's volumes (`r8unorm`, `r16float`; none without volumes or with
    /// both kinds).
    pub texture_format: Option<String>,
    /// samples_per_s over the ceiling of that format measured in this run (`--ceiling`).
    pub ceiling_share: Option<f64>,
    pub gpu_mib: f64,
    pub volume_mib: f64,
    pub voxel_mib: f64,
    pub triangles: usize,
    /// Atoms drawn (all copies) and the molecule BLAS build time (representations included).
    pub atoms: u64,
    pub molecule_build_ms: f64,
    /// Wall time of building the precomputed AO volume (AO configurations).
    pub ao_build_ms: Option<f64>,
    /// Wall time of building the light atlas of self-shadowed volumes (what a moved light costs).
    pub light_build_ms: Option<f64>,
    /// Bricked volumes: resident bricks and all bricks (0, 0 when every volume is dense).
    pub bricks_resident: u64,
    pub bricks_total: u64,
    /// Wall time of `Renderer::prepare` (upload, BVH, classification).
    pub prepare_ms: f64,
    /// The work of one frame, counted by the kernel (`vrt_gpu::WorkCounters`).
    pub counters: vrt_gpu::WorkCounters,
}

#[derive(Serialize)]
struct Report {
    adapter: String,
    driver: String,
    timestamps: bool,
    /// The texture-rate ceilings (`--ceiling`; empty without).
    ceiling: Vec<CeilingRow>,
    results: Vec<BenchResult>,
}

/// One measured ceiling (`vrt_gpu::ceiling::measure`).
#[derive(Serialize, Debug, Clone)]
pub struct CeilingRow {
    pub format: String,
    pub dims: [u32; 3],
    pub width: u32,
    pub height: u32,
    pub step_voxels: f32,
    pub frames: u32,
    pub samples_per_frame: u64,
    pub gpu_ms_median: Option<f64>,
    pub wall_ms_median: f64,
    pub samples_per_s: f64,
}

fn settings_label(s: &RenderSettings) -> String {
    format!(
        "step {} (adaptive {}, preint {}) shadows {} (volumes {}) transp {} ao {} ({} dirs x {} steps) skip {} ({:?} walk)",
        s.step_size,
        s.adaptive_step,
        s.preintegrate as u8,
        s.shadows as u8,
        s.volume_shadows as u8,
        s.transparency as u8,
        s.ao.enabled as u8,
        s.ao.directions,
        s.ao.steps,
        s.empty_space_skipping as u8,
        s.skip_walk
    )
}

/// The texture format of a scene's visible volumes, when they share one.
fn scene_format(scene: &Scene) -> Option<vrt_gpu::ceiling::CeilingFormat> {
    let mut formats = scene.volume_instances.iter().filter(|i| i.visible).map(|i| vrt_gpu::ceiling::CeilingFormat::of(&scene.volumes[i.volume]));
    let first = formats.next()?;
    formats.all(|f| f == first).then_some(first)
}

/// The ceilings of both atlas formats: the big synthetic volume's box, camera, resolution and
/// step, marched densely (`vrt_gpu::ceiling`).
fn measure_ceilings(ctx: &vrt_gpu::GpuContext, a: &BenchArgs, frames: u32, warmup: u32) -> Result<Vec<CeilingRow>> {
    let n = if a.quick { 32 } else { a.big };
    let (w, h) = if a.quick { (64, 48) } else { (1920, 1080) };
    let mut s = big_scene(n, false, a.quick);
    a.effects.apply(&mut s.settings)?;
    let inst = &s.volume_instances[0];
    let v = &s.volumes[inst.volume];
    let step = s.settings.step_size * vrt_gpu::scene_gpu::reference_length(v, &inst.transform);
    let mut out = Vec::new();
    for format in [vrt_gpu::ceiling::CeilingFormat::R8Unorm, vrt_gpu::ceiling::CeilingFormat::R16Float] {
        let setup =
            vrt_gpu::ceiling::CeilingSetup { volume: v, transform: inst.transform, format, camera: &s.camera, width: w, height: h, step, frames, warmup };
        let r = vrt_gpu::ceiling::measure(&ctx.device, &ctx.queue, &setup)?;
        out.push(CeilingRow {
            format: format.name().into(),
            dims: r.dims,
            width: r.width,
            height: r.height,
            step_voxels: s.settings.step_size,
            frames: r.frames,
            samples_per_frame: r.samples_per_frame,
            gpu_ms_median: r.gpu_ms_median,
            wall_ms_median: r.wall_ms_median,
            samples_per_s: r.samples_per_s,
        });
    }
    Ok(out)
}

pub fn run(a: BenchArgs) -> Result<()> {
    let ctx = open_gpu(&a.gpu)?;
    let info = ctx.info();
    let mut renderer = vrt_gpu::Renderer::new(&ctx.device, &ctx.queue)?;
    renderer.storage = a.storage.options()?;
    renderer.ao_mode = match a.ao_mode.as_str() {
        "precomputed" => vrt_gpu::AoMode::Precomputed,
        "progressive" => vrt_gpu::AoMode::Progressive { directions_per_frame: 2 },
        "full" => vrt_gpu::AoMode::Full,
        m => anyhow::bail!("--ao-mode {m:?}: expected precomputed, progressive or full"),
    };
    if let Some(c) = &a.stream_cache {
        let bytes = super::parse_bytes(c).map_err(|e| anyhow::anyhow!("--stream-cache {c:?}: {e}"))?;
        eprintln!("adapter: {}", vrt_gpu::describe_adapter(&info));
        return stream::run(&renderer, if a.quick { 64 } else { a.big }, bytes, a.quick, a.json);
    }
    let (frames, warmup) = if a.quick { (2, 1) } else { (a.frames.max(1), a.warmup) };
    let skip_walk = match a.skip_walk {
        SkipWalkArg::Distance => vrt_core::SkipWalk::Distance,
        SkipWalkArg::Cells => vrt_core::SkipWalk::Cells,
    };
    let mut configs = if a.volume.is_empty() && a.mesh.is_empty() {
        standard_configs(&a)
    } else {
        let inputs: Vec<PathBuf> = a.volume.iter().chain(a.mesh.iter()).cloned().collect();
        let s = scene_from_inputs(&inputs, &a.raw)?;
        vec![Config::new("files".into(), s)]
    };
    if let Some(f) = &a.scene {
        configs.retain(|c| c.name.contains(f.as_str()));
        configs.extend(large_configs(f, a.quick));
    }
    let mut results = Vec::new();
    // Bring the GPU out of its idle clocks before the first configuration (warm_clocks).
    if let (Some(c), false) = (configs.first(), a.quick) {
        let p = renderer.prepare(&c.scene)?;
        let mut t = renderer.create_target(c.scene.settings.width, c.scene.settings.height)?;
        warm_clocks(&renderer, &p, &mut t, &c.scene.camera, &c.scene.settings)?;
    }
    // The ceilings after the clocks are up, before the configurations that are shares of them.
    let ceiling = if a.ceiling { measure_ceilings(&ctx, &a, frames, warmup)? } else { Vec::new() };
    if !a.json {
        for c in &ceiling {
            eprintln!("ceiling {} {:?} at {}x{}: {:.2} G samples/s", c.format, c.dims, c.width, c.height, c.samples_per_s / 1e9);
        }
    }
    for mut c in configs {
        if !c.run.own_skip_walk {
            c.scene.settings.skip_walk = skip_walk;
        }
        a.effects.apply(&mut c.scene.settings)?;
        if c.run.shadow_rays {
            // The shadow-ray reference runs at a quarter of the pixels of the size asked for.
            let st = &mut c.scene.settings;
            (st.width, st.height) = ((st.width / 2).max(1), (st.height / 2).max(1));
            let prefix = c.name.rsplit_once('_').map_or(c.name.clone(), |(p, _)| p.to_string());
            c.name = format!("{prefix}_{}x{}", st.width, st.height);
        }
        let s = c.scene.settings;
        renderer.shadow_mode = if c.run.shadow_rays { vrt_gpu::ShadowMode::Rays } else { vrt_gpu::ShadowMode::LightVolume };
        renderer.set_environment(c.scene.environment.as_ref())?;
        let t_prepare = Instant::now();
        let prepared = if c.run.bricked {
            renderer.prepare_with(&c.scene, &vrt_gpu::StorageOptions { mode: vrt_gpu::BrickMode::Always, sparse: true, ..renderer.storage })?
        } else {
            renderer.prepare(&c.scene)?
        };
        let prepare_ms = t_prepare.elapsed().as_secs_f64() * 1e3;
        let (bricks_resident, bricks_total) = prepared.atlas().brick_counts();
        if let (true, Some(why)) = (s.preintegrate, prepared.preint_unavailable()) {
            eprintln!("warning: {}: {why}", c.name);
        }
        let mut target = renderer.create_target(s.width, s.height)?;
        renderer.timing = false;
        let ao_build_ms = if s.ao.enabled && renderer.ao_mode == vrt_gpu::AoMode::Precomputed && prepared.has_ao_volume() {
            // Warm the pipeline once, then time a rebuild.
            renderer.precompute_ao(&prepared, &s)?;
            Some(renderer.precompute_ao(&prepared, &s)?)
        } else {
            None
        };
        let light_build_ms = if renderer.shadow_mode == vrt_gpu::ShadowMode::LightVolume && prepared.has_self_shadows() {
            renderer.precompute_shadows(&prepared, &s)?;
            Some(renderer.precompute_shadows(&prepared, &s)?)
        } else {
            None
        };
        renderer.work_counters = a.quick;
        for _ in 0..warmup {
            renderer.render(&prepared, &mut target, &c.scene.camera, &s)?;
        }
        renderer.wait()?;
        // A preparation long enough for the clocks to drop (a 512³ volume: about 0.85 s with the
        // GPU idle) is followed by the same warm-up as the first configuration: after one, the
        // big512 rows of BENCHMARKS.md run 6 came out 2-5x slow with 5 warm-up frames.
        if !a.quick && prepare_ms > REWARM_AFTER_PREPARE_MS {
            warm_clocks(&renderer, &prepared, &mut target, &c.scene.camera, &s)?;
        }
        // Samples of one frame, counted; the timed frames run the uncounted kernel users run
        // (`Renderer::work_counters`), except with --quick, whose times are a smoke test and
        // whose rows (the counter gate's) then need one pipeline each.
        target.clear_stats(&ctx.queue);
        renderer.work_counters = true;
        renderer.render(&prepared, &mut target, &c.scene.camera, &s)?;
        renderer.work_counters = a.quick;
        let counters = target.read_counters(&ctx.device, &ctx.queue)?;
        let (samples, cells) = (counters.samples, counters.cells);
        let format = scene_format(&c.scene);
        renderer.timing = renderer.has_timestamps();
        let mut wall = Vec::new();
        let mut gpu = Vec::new();
        for _ in 0..frames {
            let t = Instant::now();
            let fi = renderer.render(&prepared, &mut target, &c.scene.camera, &s)?;
            renderer.wait()?;
            wall.push(t.elapsed().as_secs_f64() * 1e3);
            if let Some(g) = fi.gpu_ms {
                gpu.push(g);
            }
            target.reset_accumulation();
        }
        if let Some(dir) = &a.png_dir {
            let px = target.read_rgba8(&ctx.device, &ctx.queue)?;
            std::fs::create_dir_all(dir)?;
            crate::save_png(&dir.join(format!("{}.png", c.name)), s.width, s.height, px)?;
        }
        let (wm, _, wp95) = median_and_spread(&mut wall);
        let (gm, gp95) = if gpu.is_empty() {
            (None, None)
        } else {
            let (m, _, p) = median_and_spread(&mut gpu);
            (Some(m), Some(p))
        };
        let t_ms = gm.unwrap_or(wm);
        let r = BenchResult {
            name: c.name.clone(),
            width: s.width,
            height: s.height,
            settings: settings_label(&s),
            frames,
            gpu_ms_median: gm,
            gpu_ms_p95: gp95,
            wall_ms_median: wm,
            wall_ms_p95: wp95,
            fps: 1e3 / t_ms,
            rays_per_s: (s.width as f64 * s.height as f64) / (t_ms * 1e-3),
            samples_per_frame: samples,
            samples_per_s: samples as f64 / (t_ms * 1e-3),
            cells_per_frame: cells,
            cells_per_ray: cells as f64 / (s.width as f64 * s.height as f64),
            texture_format: format.map(|f| f.name().to_string()),
            ceiling_share: format
                .and_then(|f| ceiling.iter().find(|c| c.format == f.name()))
                .map(|c| samples as f64 / (t_ms * 1e-3) / c.samples_per_s)
                .filter(|_| samples > 0),
            gpu_mib: (prepared.memory.gpu_bytes + target.gpu_bytes()) as f64 / (1 << 20) as f64,
            volume_mib: prepared.memory.atlas_bytes as f64 / (1 << 20) as f64,
            voxel_mib: prepared.memory.voxel_bytes as f64 / (1 << 20) as f64,
            triangles: prepared.accel.triangles.len(),
            atoms: c
                .scene
                .molecule_instances
                .iter()
                .filter(|m| m.visible)
                .map(|mi| {
                    let m = &c.scene.molecules[mi.molecule];
                    m.atoms.len() as u64 * m.assembly_operators(mi.assembly.as_deref()).map(|o| o.len() as u64).unwrap_or(1)
                })
                .sum(),
            molecule_build_ms: prepared.accel.stats.molecule_build_time.as_secs_f64() * 1e3,
            ao_build_ms,
            light_build_ms,
            bricks_resident: bricks_resident as u64,
            bricks_total: bricks_total as u64,
            prepare_ms,
            counters,
        };
        if !a.json {
            eprintln!(
                "{}: {:.3} ms ({:.1} fps), prepared in {:.0} ms{}{}{}",
                r.name,
                t_ms,
                r.fps,
                r.prepare_ms,
                if r.bricks_total > 0 {
                    format!(
                        ", {} of {} bricks resident, volume {:.1} MiB on the GPU for {:.1} MiB of voxels",
                        r.bricks_resident, r.bricks_total, r.volume_mib, r.voxel_mib
                    )
                } else {
                    String::new()
                },
                r.ao_build_ms.map(|m| format!(", AO volume built in {m:.1} ms")).unwrap_or_default(),
                r.light_build_ms.map(|m| format!(", light atlas built in {m:.1} ms")).unwrap_or_default()
            );
        }
        results.push(r);
    }
    let report =
        Report { adapter: info.name.clone(), driver: format!("{} {}", info.driver, info.driver_info), timestamps: renderer.has_timestamps(), ceiling, results };
    if a.json {
        println!("{}", serde_json::to_string_pretty(&report)?);
    } else {
        println!("adapter: {} ({:?}), driver {}; GPU timestamps: {}\n", report.adapter, info.backend, report.driver, report.timestamps);
        let f = |x: Option<f64>| x.map(|v| format!("{v:.3}")).unwrap_or_else(|| "n/a".into());
        if !report.ceiling.is_empty() {
            println!("| ceiling (dense trilinear march, no compositing) | resolution | volume | step (voxels) | GPU ms median | wall ms median | samples/frame | Gsamples/s |");
            println!("|---|---|---|---|---|---|---|---|");
            for c in &report.ceiling {
                println!(
                    "| ceiling_{} | {}x{} | {}x{}x{} | {} | {} | {:.3} | {} | {:.2} |",
                    c.format,
                    c.width,
                    c.height,
                    c.dims[0],
                    c.dims[1],
                    c.dims[2],
                    c.step_voxels,
                    f(c.gpu_ms_median),
                    c.wall_ms_median,
                    c.samples_per_frame,
                    c.samples_per_s / 1e9
                );
            }
            println!();
        }
        println!("| configuration | resolution | GPU ms median | GPU ms p95 | wall ms median | wall ms p95 | fps | Mrays/s | Gsamples/s | % of ceiling | cells/ray | samples/frame | GPU MiB | volume MiB (voxels) | triangles | atoms | AO build ms | light build ms |");
        println!("|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|");
        for r in &report.results {
            println!(
                "| {} | {}x{} | {} | {} | {:.3} | {:.3} | {:.1} | {:.1} | {:.2} | {} | {:.2} | {} | {:.1} | {:.1} ({:.1}) | {} | {} | {} | {} |",
                r.name,
                r.width,
                r.height,
                f(r.gpu_ms_median),
                f(r.gpu_ms_p95),
                r.wall_ms_median,
                r.wall_ms_p95,
                r.fps,
                r.rays_per_s / 1e6,
                r.samples_per_s / 1e9,
                r.ceiling_share.map(|x| format!("{:.1} ({})", 100.0 * x, r.texture_format.as_deref().unwrap_or(""))).unwrap_or_default(),
                r.cells_per_ray,
                r.samples_per_frame,
                r.gpu_mib,
                r.volume_mib,
                r.voxel_mib,
                r.triangles,
                r.atoms,
                f(r.ao_build_ms),
                f(r.light_build_ms)
            );
        }
        if a.counters {
            print_counters(&report.results);
        }
        println!("\nsettings: {}", report.results.first().map(|r| r.settings.as_str()).unwrap_or(""));
    }
    Ok(())
}

/// The work counters of every row, per ray (primary rays = pixels): adapter-independent, so a
/// change's effect on a frame's work shows on lavapipe as on a GPU.
fn print_counters(results: &[BenchResult]) {
    let names = vrt_gpu::WorkCounters::default().named().map(|(n, _)| n);
    println!("\n| configuration (work per ray) | {} |", names.join(" | "));
    println!("|---|{}", "---|".repeat(names.len()));
    for r in results {
        let rays = (r.width as f64 * r.height as f64).max(1.0);
        let cols: Vec<String> = r.counters.named().iter().map(|(_, v)| format!("{:.2}", *v as f64 / rays)).collect();
        println!("| {} | {} |", r.name, cols.join(" | "));
    }
}

/// Preparations longer than this (ms) are followed by [`warm_clocks`] before the configuration is timed.
const REWARM_AFTER_PREPARE_MS: f64 = 100.0;

/// Renders `prepared` until the GPU's clocks have settled ([`clocks_settled`]; at least 0.5 s, at
/// most 5 s). A fixed 0.5 s was not always enough on a freshly started machine.
fn warm_clocks(
    renderer: &vrt_gpu::Renderer,
    prepared: &vrt_gpu::PreparedScene,
    target: &mut vrt_gpu::RenderTarget,
    camera: &vrt_core::Camera,
    settings: &vrt_core::RenderSettings,
) -> Result<()> {
    let t0 = Instant::now();
    let mut times: Vec<f64> = Vec::new();
    loop {
        let f = Instant::now();
        renderer.render(prepared, target, camera, settings)?;
        renderer.wait()?;
        times.push(f.elapsed().as_secs_f64());
        let elapsed = t0.elapsed().as_secs_f64();
        if elapsed > 5.0 || (elapsed >= 0.5 && clocks_settled(&times)) {
            return Ok(());
        }
    }
}

/// Whether frame times `times` (oldest first) have settled: the median of the last 50 within 2%
/// of the median of the 50 before.
fn clocks_settled(times: &[f64]) -> bool {
    let n = times.len();
    if n < 100 {
        return false;
    }
    let (mut prev, mut last) = (times[n - 100..n - 50].to_vec(), times[n - 50..].to_vec());
    let (pm, lm) = (median_and_spread(&mut prev).0, median_and_spread(&mut last).0);
    (lm - pm).abs() <= 0.02 * pm
}

#[cfg(test)]
mod warm_tests {
    use super::clocks_settled;

    #[test]
    fn clocks_settle_only_when_the_last_frames_match_the_ones_before() {
        assert!(!clocks_settled(&[1.0; 99]), "fewer than 100 frames");
        assert!(clocks_settled(&[1.0; 100]));
        // Clocks still ramping: the last 50 frames 10% faster than the 50 before.
        let ramp: Vec<f64> = (0..100).map(|i| if i < 50 { 1.0 } else { 0.9 }).collect();
        assert!(!clocks_settled(&ramp));
        // Within 2%: settled; an old slow start does not count.
        let late: Vec<f64> = (0..150)
            .map(|i| {
                if i < 50 {
                    3.0
                } else if i < 100 {
                    1.0
                } else {
                    0.985
                }
            })
            .collect();
        assert!(clocks_settled(&late));
    }
}
