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
use glam::{Mat4, Vec3};
use serde::Serialize;
use vrt_core::{Camera, ControlPoint, Light, Material, RenderSettings, Scene, TransferFunction};

use super::render::{median_and_spread, scene_from_inputs, EffectArgs};
use super::{open_gpu, GpuArgs, RawArgs};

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

struct Config {
    name: String,
    scene: Scene,
}

fn effects(s: &mut RenderSettings, name: &str) {
    s.shadows = false;
    s.transparency = false;
    s.ao.enabled = false;
    match name {
        "none" => {}
        "shadows" => s.shadows = true,
        "transparency" => s.transparency = true,
        "all_but_ao" => {
            s.shadows = true;
            s.transparency = true;
        }
        "all" => {
            s.shadows = true;
            s.transparency = true;
            s.ao.enabled = true;
        }
        _ => unreachable!("unknown effect set {name}"),
    }
}

/// The density preset of the big synthetic volume: opaque above about half an atom's peak.
fn atoms_transfer() -> TransferFunction {
    TransferFunction::new(vec![
        ControlPoint { value: 0.0, rgba: [0.0, 0.0, 0.0, 0.0] },
        ControlPoint { value: 0.25, rgba: [0.3, 0.5, 1.0, 0.0] },
        ControlPoint { value: 0.5, rgba: [0.9, 0.7, 0.4, 0.25] },
        ControlPoint { value: 1.2, rgba: [1.0, 0.9, 0.8, 0.9] },
    ])
}

/// A faint haze over most of the value range and a dense core only above 0.8: the kind of
/// transfer function (a translucent envelope around the high density) the adaptive step is for.
fn haze_transfer() -> TransferFunction {
    TransferFunction::new(vec![
        ControlPoint { value: 0.0, rgba: [0.0, 0.0, 0.0, 0.0] },
        ControlPoint { value: 0.05, rgba: [0.3, 0.5, 1.0, 0.01] },
        ControlPoint { value: 0.6, rgba: [0.4, 0.6, 1.0, 0.02] },
        ControlPoint { value: 0.8, rgba: [0.9, 0.7, 0.4, 0.4] },
        ControlPoint { value: 1.2, rgba: [1.0, 0.9, 0.8, 0.9] },
    ])
}

/// The 512^3 scene: a synthetic protein-like density, optionally with a 120k-triangle torus inside.
pub fn big_scene(n: u32, with_mesh: bool, quick: bool) -> Scene {
    let mut s = Scene::default();
    let atoms = if quick { 200 } else { 4000 };
    let v = vrt_core::synthetic::gaussian_atoms(n, atoms, 7);
    s.add_volume(v, Mat4::from_scale(Vec3::splat(2.0)), atoms_transfer());
    if with_mesh {
        let (su, sv) = if quick { (40, 20) } else { (400, 150) };
        let m = vrt_core::synthetic::torus(0.55, 0.12, su, sv, Material { diffuse: [0.3, 0.8, 0.4], specular: [0.3; 3], shininess: 30.0, opacity: 0.6 });
        s.add_mesh(m, Mat4::from_rotation_x(0.5));
    }
    s.lights.push(Light::default_key());
    s.camera = Camera::look_at(Vec3::new(0.4, 0.6, 3.2), Vec3::ZERO, Vec3::Y, 40.0);
    s
}

fn standard_configs(a: &BenchArgs) -> Vec<Config> {
    let mut out = Vec::new();
    let bucky = if a.quick { 16 } else { 32 };
    let thesis = [("small", 1, 1), ("two_volumes", 1, 2), ("two_meshes", 2, 1), ("both_doubled", 2, 2)];
    let res: &[(u32, u32)] = if a.quick { &[(64, 48)] } else { &[(1024, 768), (2048, 1536)] };
    for &(w, h) in res {
        for (scene, cows, vols) in thesis {
            let sets: &[&str] = if scene == "small" { &["none", "shadows", "transparency", "all_but_ao", "all"] } else { &["all_but_ao", "all"] };
            for e in sets {
                let mut s = vrt_core::default_scene::thesis_scene(bucky, cows, vols);
                s.settings.width = w;
                s.settings.height = h;
                effects(&mut s.settings, e);
                out.push(Config { name: format!("thesis_{scene}_{e}_{w}x{h}"), scene: s });
            }
        }
    }
    let n = if a.quick { 32 } else { a.big };
    let (w, h) = if a.quick { (64, 48) } else { (1920, 1080) };
    for (mesh, e, ess, adaptive, label) in [
        (false, "none", true, true, "volume"),
        (false, "none", true, false, "volume_fixedstep"),
        (false, "none", true, true, "volume_haze"),
        (false, "none", true, false, "volume_haze_fixedstep"),
        (false, "none", false, false, "volume_noskip"),
        (false, "none", true, true, "volume_noterm"),
        (false, "none", true, true, "volume_cellwalk"),
        (false, "all", true, true, "volume_ao"),
        (true, "all_but_ao", true, true, "volume_mesh"),
        (true, "all", true, true, "volume_mesh_ao"),
    ] {
        let mut s = big_scene(n, mesh, a.quick);
        s.settings.width = w;
        s.settings.height = h;
        effects(&mut s.settings, e);
        s.settings.empty_space_skipping = ess;
        if !adaptive {
            s.settings.adaptive_step = 0.0;
        }
        if label.ends_with("noterm") {
            // Early ray termination off: rays march until they leave the volume.
            s.settings.early_termination = 1.0;
        }
        if label.contains("haze") {
            s.volume_instances[0].transfer = haze_transfer();
        }
        if label.ends_with("cellwalk") {
            // The cell-by-cell skipping walk, compared with big{n}_volume's distance walk.
            s.settings.skip_walk = vrt_core::SkipWalk::Cells;
        }
        out.push(Config { name: format!("big{n}_{label}_{w}x{h}"), scene: s });
    }
    // Pre-integrated transfer functions (README "Pre-integrated transfer functions"): the
    // image at step 2 against the midpoint rule at 2 and at the 0.05 reference, fixed and
    // adaptive step, for the speed gained at a longer step.
    for (step, preint, adaptive, label) in [
        (2.0, true, true, "volume_preint_step2"),
        (2.0, true, false, "volume_preint_step2_fixedstep"),
        (1.0, true, true, "volume_preint_step1"),
        (0.5, true, true, "volume_preint_step05"),
        (2.0, false, true, "volume_step2"),
        (0.05, false, false, "volume_step005_fixedstep"),
    ] {
        let mut s = big_scene(n, false, a.quick);
        s.settings.width = w;
        s.settings.height = h;
        effects(&mut s.settings, "none");
        s.settings.step_size = step;
        s.settings.preintegrate = preint;
        if !adaptive {
            s.settings.adaptive_step = 0.0;
        }
        out.push(Config { name: format!("big{n}_{label}_{w}x{h}"), scene: s });
    }
    // The synthetic with one volume option (no triangles), compared with big{n}_volume.
    let variant = |effect: &str, edit: &dyn Fn(&mut vrt_core::VolumeDisplay)| {
        let mut s = big_scene(n, false, a.quick);
        s.settings.width = w;
        s.settings.height = h;
        effects(&mut s.settings, effect);
        edit(&mut s.volume_instances[0].display);
        s
    };
    // Lit DVR (the issue allows 1.5x).
    out.push(Config { name: format!("big{n}_volume_lit_{w}x{h}"), scene: variant("none", &|d| d.lit = true) });
    // Coloured by a second volume (here itself, through the rainbow map): one more texture read
    // per sample.
    out.push(Config { name: format!("big{n}_volume_colored_{w}x{h}"), scene: variant("none", &|d| d.color_by = Some(vrt_core::ColorByVolume::new(0))) });
    // Self-shadowed DVR: the light atlas (rebuilt when the light moves; its build time is
    // reported), and the per-sample shadow-ray reference at a quarter of the pixels (halved in
    // `run`, after the size flags: a shadow ray per sample is that slow).
    let s = variant("none", &|d| d.shadows = true);
    out.push(Config { name: format!("big{n}_volume_shadows_{w}x{h}"), scene: s.clone() });
    out.push(Config { name: format!("big{n}_volume_shadow_rays_{w}x{h}"), scene: s });
    // Isosurface at half an atom's peak (opaque, DVR off), with shadow rays (through the
    // isosurface: it shadows itself).
    out.push(Config { name: format!("big{n}_iso_shadows_{w}x{h}"), scene: variant("shadows", &|d| *d = vrt_core::VolumeDisplay::isosurfaces(&[0.5])) });
    // Molecules: `copies` copies of a 10,000-atom protein-like molecule on a grid, as one
    // assembly (one BLAS, one TLAS entry per copy): 1M atoms in ball-and-stick.
    let (copies, atoms) = if a.quick { (8, 500) } else { (100, 10_000) };
    for (e, label) in [("shadows", "molecule_1m_bs_shadows"), ("all", "molecule_1m_bs_ao")] {
        let mut s = molecule_scene(copies, atoms);
        s.settings.width = w;
        s.settings.height = h;
        effects(&mut s.settings, e);
        if e == "all" {
            s.settings.shadows = true;
        }
        out.push(Config { name: format!("{label}_{w}x{h}"), scene: s });
    }
    out
}

/// The large u8 maps (issue 13), built only when `--scene` names them (a 2048³ map is 8 GiB
/// of host memory): `big{n}u8_volume` dense where the adapter's 3D textures allow, and
/// `_bricked` in 64³ bricks (sparse residency) for n = 1024 and 2048; `big4096u8_sparse`
/// bricked and sparse (dense it would be 64 GiB). The atoms transfer function at the u8 scale.
fn large_configs(filter: &str, quick: bool) -> Vec<Config> {
    let (w, h) = if quick { (64, 48) } else { (1920, 1080) };
    let names = |n: u32| -> Vec<String> {
        if n == 4096 {
            vec![format!("big{n}u8_sparse_{w}x{h}")]
        } else {
            vec![format!("big{n}u8_volume_{w}x{h}"), format!("big{n}u8_volume_bricked_{w}x{h}")]
        }
    };
    let mut out = Vec::new();
    for n in [1024u32, 2048, 4096] {
        let wanted: Vec<String> = names(n).into_iter().filter(|name| name.contains(filter)).collect();
        if wanted.is_empty() || !filter.contains("u8") {
            continue;
        }
        let v = vrt_core::synthetic::gaussian_atoms_u8(if quick { 64 } else { n }, 4000, 7);
        let tf = TransferFunction::new(atoms_transfer().points.iter().map(|p| ControlPoint { value: p.value * 200.0, rgba: p.rgba }).collect());
        for name in wanted {
            let mut s = Scene::default();
            s.add_volume(v.clone(), Mat4::from_scale(Vec3::splat(2.0)), tf.clone());
            s.lights.push(Light::default_key());
            s.camera = Camera::look_at(Vec3::new(0.4, 0.6, 3.2), Vec3::ZERO, Vec3::Y, 40.0);
            s.settings.width = w;
            s.settings.height = h;
            effects(&mut s.settings, "none");
            out.push(Config { name, scene: s });
        }
    }
    out
}

/// `copies` copies (a 5 x 5 x 4 grid for 100) of a protein-like molecule of `atoms` atoms, in
/// ball-and-stick coloured by element, with one light and a 4 Å surface-AO radius.
pub fn molecule_scene(copies: u32, atoms: u32) -> Scene {
    let mut s = Scene::default();
    let mut m = vrt_core::synthetic::protein_like_molecule(atoms, 11);
    let spacing = 2.2 * (atoms as f32 * 12.0 * 3.0 / (4.0 * std::f32::consts::PI)).cbrt();
    let side = (copies as f32).cbrt().ceil() as u32;
    let mut ops = Vec::new();
    for k in 0..copies {
        let (x, y, z) = (k % side, (k / side) % side, k / (side * side));
        let c = (Vec3::new(x as f32, y as f32, z as f32) - Vec3::splat((side - 1) as f32 * 0.5)) * spacing;
        ops.push(Mat4::from_translation(c) * Mat4::from_rotation_y(k as f32 * 0.7) * Mat4::from_rotation_x(k as f32 * 0.3));
    }
    m.assemblies.push(vrt_core::molecule::Assembly { id: "grid".into(), operators: ops, parts: Vec::new() });
    let i = s.add_molecule(m, Mat4::IDENTITY, vec![vrt_core::Representation::new(vrt_core::molecule::Style::BallAndStick)]);
    s.molecule_instances[i].assembly = Some("grid".into());
    s.lights.push(Light::default_key());
    s.settings.ao.surface_radius = 4.0;
    s.camera = Camera::look_at(Vec3::new(0.6, 0.5, 1.0), Vec3::ZERO, Vec3::Y, 40.0);
    s.fit_camera();
    s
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
        vec![Config { name: "files".into(), scene: s }]
    };
    if let Some(f) = &a.scene {
        configs.retain(|c| c.name.contains(f.as_str()));
        configs.extend(large_configs(f, a.quick));
    }
    let mut results = Vec::new();
    // Bring the GPU out of its idle clocks before the first configuration: render it until the
    // median frame time of the last 50 frames is within 2% of the 50 before (at least 0.5 s,
    // at most 5 s). A fixed 0.5 s was not always enough on a freshly started machine.
    if let (Some(c), false) = (configs.first(), a.quick) {
        let p = renderer.prepare(&c.scene)?;
        let mut t = renderer.create_target(c.scene.settings.width, c.scene.settings.height)?;
        let t0 = Instant::now();
        let mut times: Vec<f64> = Vec::new();
        loop {
            let f = Instant::now();
            renderer.render(&p, &mut t, &c.scene.camera, &c.scene.settings)?;
            renderer.wait()?;
            times.push(f.elapsed().as_secs_f64());
            let elapsed = t0.elapsed().as_secs_f64();
            if elapsed > 5.0 {
                break;
            }
            if elapsed >= 0.5 && times.len() >= 100 {
                let n = times.len();
                let (mut prev, mut last) = (times[n - 100..n - 50].to_vec(), times[n - 50..].to_vec());
                let (pm, lm) = (median_and_spread(&mut prev).0, median_and_spread(&mut last).0);
                if (lm - pm).abs() <= 0.02 * pm {
                    break;
                }
            }
        }
    }
    // The ceilings after the clocks are up, before the configurations that are shares of them.
    let ceiling = if a.ceiling { measure_ceilings(&ctx, &a, frames, warmup)? } else { Vec::new() };
    if !a.json {
        for c in &ceiling {
            eprintln!("ceiling {} {:?} at {}x{}: {:.2} G samples/s", c.format, c.dims, c.width, c.height, c.samples_per_s / 1e9);
        }
    }
    for mut c in configs {
        if !c.name.contains("_cellwalk_") {
            c.scene.settings.skip_walk = skip_walk;
        }
        a.effects.apply(&mut c.scene.settings)?;
        if c.name.contains("shadow_rays") {
            // The shadow-ray reference runs at a quarter of the pixels of the size asked for.
            let st = &mut c.scene.settings;
            (st.width, st.height) = ((st.width / 2).max(1), (st.height / 2).max(1));
            let prefix = c.name.rsplit_once('_').map_or(c.name.clone(), |(p, _)| p.to_string());
            c.name = format!("{prefix}_{}x{}", st.width, st.height);
        }
        let s = c.scene.settings;
        renderer.shadow_mode = if c.name.contains("shadow_rays") { vrt_gpu::ShadowMode::Rays } else { vrt_gpu::ShadowMode::LightVolume };
        // `_bricked` / `_sparse` rows: every volume bricked (64³, sparse residency).
        let t_prepare = Instant::now();
        let prepared = if c.name.contains("_bricked") || c.name.contains("_sparse") {
            renderer.prepare_with(&c.scene, &vrt_gpu::StorageOptions { mode: vrt_gpu::BrickMode::Always, sparse: true, ..renderer.storage })?
        } else {
            renderer.prepare(&c.scene)?
        };
        let prepare_ms = t_prepare.elapsed().as_secs_f64() * 1e3;
        let (bricks_resident, bricks_total) = prepared.atlas.brick_counts();
        if let (true, Some(why)) = (s.preintegrate, prepared.preint_unavailable()) {
            eprintln!("warning: {}: {why}", c.name);
        }
        let mut target = renderer.create_target(s.width, s.height)?;
        renderer.timing = false;
        let ao_build_ms = if s.ao.enabled && renderer.ao_mode == vrt_gpu::AoMode::Precomputed && prepared.has_ao_volume() {
            // Warm the pipeline once, then time a rebuild.
            renderer.precompute_ao(&prepared, &s, &target, &c.scene.camera)?;
            Some(renderer.precompute_ao(&prepared, &s, &target, &c.scene.camera)?)
        } else {
            None
        };
        let light_build_ms = if renderer.shadow_mode == vrt_gpu::ShadowMode::LightVolume && prepared.has_self_shadows() {
            renderer.precompute_shadows(&prepared, &s, &target, &c.scene.camera)?;
            Some(renderer.precompute_shadows(&prepared, &s, &target, &c.scene.camera)?)
        } else {
            None
        };
        for _ in 0..warmup {
            renderer.render(&prepared, &mut target, &c.scene.camera, &s)?;
        }
        renderer.wait()?;
        // Samples of one frame.
        target.clear_stats(&ctx.queue);
        renderer.render(&prepared, &mut target, &c.scene.camera, &s)?;
        let samples = target.read_sample_count(&ctx.device, &ctx.queue)? as u64;
        let cells = target.read_cell_count(&ctx.device, &ctx.queue)? as u64;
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
        println!("\nsettings: {}", report.results.first().map(|r| r.settings.as_str()).unwrap_or(""));
    }
    Ok(())
}
