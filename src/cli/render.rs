//! `vrt render`: render a scene to a PNG.

use std::path::{Path, PathBuf};
use std::time::Instant;

use anyhow::{bail, Context, Result};
use clap::Args;
use vrt_core::Scene;

use super::{open_gpu, GpuArgs, RawArgs};

pub use super::render_args::{parse_scene_clip_plane, EffectArgs, MoleculeArgs, VolumeArgs};

#[derive(Args, Debug)]
pub struct RenderArgs {
    /// Scene file (.toml), or volume, mesh and molecule (.pdb, .cif) files to show together. None: the default scene.
    pub inputs: Vec<PathBuf>,
    /// Output PNG.
    #[arg(short, long, default_value = "vrt.png")]
    pub output: PathBuf,
    /// Render N frames and print the median and spread of the frame time.
    #[arg(long, default_value_t = 1)]
    pub frames: u32,
    /// Progressive AO: accumulate this many frames with a few directions each.
    #[arg(long)]
    pub progressive: Option<u32>,
    #[command(flatten)]
    pub effects: EffectArgs,
    #[command(flatten)]
    pub gpu: GpuArgs,
    #[command(flatten)]
    pub raw: RawArgs,
    #[command(flatten)]
    pub molecules: MoleculeArgs,
    #[command(flatten)]
    pub volumes: VolumeArgs,
    #[command(flatten)]
    pub filters: super::filter_args::FilterArgs,
    #[command(flatten)]
    pub maps: super::map_args::MapArgs,
    #[command(flatten)]
    pub storage: super::StorageArgs,
    #[command(flatten)]
    pub figure: super::figure_args::FigureArgs,
}

/// Builds a scene from inputs: a scene file, or volumes and meshes (camera fitted).
pub fn scene_from_inputs(inputs: &[PathBuf], raw: &RawArgs) -> Result<Scene> {
    scene_from_inputs_with(inputs, raw, &MoleculeArgs::default(), None)
}

/// [`scene_from_inputs`] with molecule flags: volumes, meshes and molecules (PDB, mmCIF) shown
/// together in their files' frames, so a map and its model line up.
/// With `effects`, the image size (and the other settings) are applied before the camera is
/// framed, so the framing fits the final image.
pub fn scene_from_inputs_with(inputs: &[PathBuf], raw: &RawArgs, mol: &MoleculeArgs, effects: Option<&EffectArgs>) -> Result<Scene> {
    if inputs.is_empty() {
        return Ok(vrt_core::default_scene());
    }
    if inputs.len() == 1 && is_scene_file(&inputs[0]) {
        let scene = vrt_core::scene_file::load_scene(&inputs[0])?;
        for v in scene.volumes.iter().filter(|v| matches!(v.file_format, vrt_core::VolumeFileFormat::Zarr(z) if z.auto_level)) {
            eprintln!("{}: {}", v.source.as_deref().unwrap_or(std::path::Path::new(&v.name)).display(), v.format);
        }
        return Ok(scene);
    }
    let opts = raw.load_options()?;
    let mut scene = Scene::default();
    // The first picture's camera: on the structure when every input is a volume with a focus.
    let mut view = vrt_core::first_picture::FirstView::default();
    for f in inputs {
        if is_scene_file(f) {
            bail!("{}: a scene file must be given alone", f.display());
        } else if vrt_core::molecule::is_molecule_path(f) {
            let opts = vrt_core::molecule::MoleculeOptions { model: mol.model, ..Default::default() };
            let mut m = vrt_core::molecule::load_molecule_with(f, &opts)?;
            if m.source.is_none() {
                m.source = Some(f.clone());
            }
            if let Some(a) = &mol.assembly {
                m.assembly_operators(Some(a)).map_err(|e| anyhow::anyhow!("{}: {e}", f.display()))?;
            }
            if let Some(t) = &mol.trajectory {
                m.attach_trajectory(t)?;
            }
            if let Some(n) = mol.frame {
                m.set_frame(n)?;
            }
            // Without style flags, the first picture (vrt_core::first_picture_molecule).
            let reps = if mol.style.is_none() && mol.color_by.is_none() && mol.selection.is_none() {
                let auto = vrt_core::first_picture_molecule::auto_molecule_representation(&m, mol.assembly.as_deref());
                eprintln!("{}: {}", f.display(), auto.reason);
                vrt_core::first_picture_molecule::apply_molecule_settings(&mut scene.settings);
                let mut reps = auto.representations;
                if let Some(o) = mol.molecule_opacity {
                    reps.iter_mut().for_each(|r| r.material.opacity = o);
                }
                reps
            } else {
                vec![mol.representation()?]
            };
            let i = scene.add_molecule(m, glam::Mat4::IDENTITY, reps);
            scene.molecule_instances[i].assembly = mol.assembly.clone();
            if mol.periodic_box {
                let k = scene.molecule_instances[i].molecule;
                vrt_core::molecule::trajectory::scene::add_periodic_box(&mut scene, k, i..i + 1).map_err(anyhow::Error::msg)?;
            }
        } else if vrt_core::io::is_mesh_path(f) {
            let m = vrt_core::io::load_mesh(f)?;
            scene.add_mesh(m, glam::Mat4::IDENTITY);
        } else {
            let v = vrt_core::io::load_volume_with(f, &super::with_progress(&opts, f))?;
            if matches!(v.file_format, vrt_core::VolumeFileFormat::Zarr(z) if z.auto_level) {
                eprintln!("{}: {}", f.display(), v.format);
            }
            // The first picture: one rule for the CLI, the viewer, the web page and the library.
            let (_, reason) = view.add_volume(&mut scene, v);
            eprintln!("{}: {reason}", f.display());
        }
    }
    if let Some(e) = effects {
        e.apply(&mut scene.settings)?;
    }
    view.frame(&mut scene);
    Ok(scene)
}

/// The inputs for a message (at most three named).
fn inputs_list(inputs: &[PathBuf]) -> String {
    match inputs.len() {
        0 => "the default scene".into(),
        1..=3 => inputs.iter().map(|p| p.display().to_string()).collect::<Vec<_>>().join(", "),
        n => format!("{} and {} more files", inputs[..3].iter().map(|p| p.display().to_string()).collect::<Vec<_>>().join(", "), n - 3),
    }
}

fn is_scene_file(p: &Path) -> bool {
    p.extension().is_some_and(|e| e.eq_ignore_ascii_case("toml"))
}

pub fn median_and_spread(v: &mut [f64]) -> (f64, f64, f64) {
    v.sort_by(|a, b| a.total_cmp(b));
    let n = v.len();
    if n == 0 {
        return (0.0, 0.0, 0.0);
    }
    let q = |p: f64| v[((n - 1) as f64 * p).round() as usize];
    (q(0.5), q(0.05), q(0.95))
}

/// Refuses flags that would do nothing for the scene: volume flags without a volume, molecule
/// flags without a molecule file on the command line (a scene file sets its own
/// representations).
pub fn check_flags_apply(scene: &Scene, inputs: &[PathBuf], vol: &VolumeArgs, mol: &MoleculeArgs) -> Result<()> {
    let given = vol.given();
    if scene.volume_instances.is_empty() && !given.is_empty() {
        bail!("{} do nothing: the scene has no volume", given.join(", "));
    }
    let given = mol.given();
    let cli_molecules = !(inputs.len() == 1 && is_scene_file(&inputs[0])) && inputs.iter().any(|p| vrt_core::molecule::is_molecule_path(p));
    if !cli_molecules && !given.is_empty() {
        if scene.molecules.is_empty() {
            bail!("{} do nothing: the scene has no molecule", given.join(", "));
        }
        bail!(
            "{} apply to molecule files given on the command line; a scene file sets [[molecules.representations]], model and assembly itself",
            given.join(", ")
        );
    }
    Ok(())
}

/// After `--region`/`--downsample`, the first picture of each command-line volume again, on the
/// data as drawn (a small map downsampled keeps its automatic level inside its new range).
fn redo_first_pictures(scene: &mut Scene) {
    for vi in &mut scene.volume_instances {
        let Some(v) = scene.volumes.get(vi.volume) else { continue };
        let auto = vrt_core::auto_representation(v);
        eprintln!("{} as drawn: {}", v.name, auto.reason);
        vi.transfer = auto.transfer;
        vi.display = auto.display;
    }
}

pub fn run(a: RenderArgs) -> Result<()> {
    // --bricks streamed: an OME-Zarr streams from its own levels (level 0 is never loaded whole);
    // with --bricks auto, so does one whose level 0 is larger than --gpu-memory.
    let mut raw = a.raw.clone();
    let auto = match (a.storage.bricks.as_str(), raw.zarr.zarr_level) {
        ("auto", None) => super::stream::auto_stream(&a.inputs, a.storage.options()?.stream.gpu_bytes)?,
        _ => None,
    };
    if let Some(why) = &auto {
        eprintln!("{why}");
    }
    raw.zarr.stream = a.storage.bricks == "streamed" || auto.is_some();
    let mut scene = scene_from_inputs_with(&a.inputs, &raw, &a.molecules, Some(&a.effects))?;
    check_flags_apply(&scene, &a.inputs, &a.volumes, &a.molecules)?;
    a.effects.apply(&mut scene.settings)?;
    a.effects.apply_environment(&mut scene)?;
    if let Some(c) = vrt_core::placement::recenter(&mut scene) {
        eprintln!(
            "warning: the scene lies far from the origin; moved by -({:.6e}, {:.6e}, {:.6e}) so 32-bit floats resolve its voxels (the picture is the same)",
            c.x, c.y, c.z
        );
    }
    let scene_file = a.inputs.iter().any(|p| p.extension().is_some_and(|e| e.eq_ignore_ascii_case("toml")));
    if a.volumes.resample(&mut scene)? && !scene_file {
        redo_first_pictures(&mut scene);
        if a.volumes.region.is_some() {
            // Frame the region (a scene file's camera stays).
            scene.fit_camera();
        }
    }
    a.filters.apply(&mut scene)?;
    a.volumes.apply(&mut scene)?;
    a.maps.apply(&mut scene)?;
    for w in vrt_core::scene_warnings::scene_warnings(&scene) {
        eprintln!("warning: {w}");
    }
    // Named here: the renderer's own check would not say which inputs made the scene.
    scene.validate().with_context(|| format!("the scene of {}", inputs_list(&a.inputs)))?;
    let ctx = open_gpu(&a.gpu)?;
    let info = ctx.info();
    eprintln!("adapter: {}", vrt_gpu::describe_adapter(&info));
    // Refused from the counts before any molecule geometry or BVH is built.
    let l = ctx.device.limits();
    let limits =
        vrt_core::accel::budget::BufferLimits { max_storage_buffer_binding_size: l.max_storage_buffer_binding_size, max_buffer_size: l.max_buffer_size };
    vrt_core::accel::budget::check_scene_budget(&scene, &limits)?;
    let mut renderer = vrt_gpu::Renderer::new(&ctx.device, &ctx.queue)?;
    renderer.shadow_mode = a.volumes.shadow_mode()?;
    renderer.storage = a.storage.options()?;
    // A volume streamed from its file's levels (--bricks streamed, the auto rule above, or a scene
    // file's `storage = "streamed"`) needs streamed storage.
    if auto.is_some() || scene.volumes.iter().any(|v| v.levels.is_some()) {
        renderer.storage.mode = vrt_gpu::BrickMode::Streamed;
    }
    // Surface densities on this GPU unless it is a CPU adapter (and on the CPU where a grid does
    // not fit it; the summary says).
    let density = vrt_gpu::density_provider_for(&info, &ctx.device, &ctx.queue)?;
    let derived = vrt_core::molecule::derived::add_derived_geometry_with(&mut scene, density).map_err(anyhow::Error::msg)?;
    if !derived.is_empty() {
        eprintln!("molecule geometry: {}", derived.summary());
    }
    let t0 = Instant::now();
    let prepared = renderer.prepare(&scene)?;
    if scene.settings.integrator == vrt_core::Integrator::Path {
        renderer.set_environment(scene.environment.as_ref())?;
    }
    eprintln!(
        "prepared in {:.1} ms: {} volume instances, {} mesh instances, {} triangles, {} molecule copies ({} spheres, {} cylinders), {:.1} MiB on the GPU",
        t0.elapsed().as_secs_f64() * 1e3,
        prepared.volume_instance_count(),
        prepared.mesh_instance_count(),
        prepared.accel.triangles.len(),
        prepared.accel.molecule_instances.len(),
        prepared.accel.spheres.len(),
        prepared.accel.cylinders.len(),
        prepared.memory.gpu_bytes as f64 / (1 << 20) as f64
    );
    if let (true, Some(why)) = (scene.settings.preintegrate, prepared.preint_unavailable()) {
        eprintln!("warning: {why}");
    }
    super::stream::refine(&renderer, &prepared, &scene)?;
    let (w, h) = (scene.settings.width, scene.settings.height);
    let figure = a.figure.apply(super::figure_args::scene_file_tables(&a.inputs)?.0)?;
    if !figure.is_plain() || !super::figure::fits_one_target(&renderer, w, h) {
        return super::figure::render_figure(&renderer, &prepared, &scene, &figure, &a.output, a.frames > 1 || a.progressive.is_some());
    }
    let mut target = renderer.create_target(w, h)?;
    let frames = match a.progressive {
        Some(n) => {
            renderer.ao_mode = vrt_gpu::AoMode::Progressive { directions_per_frame: (scene.settings.ao.directions / n.max(1)).max(1) };
            n.max(a.frames)
        }
        None => a.frames.max(1),
    };
    renderer.timing = frames > 1 && renderer.has_timestamps();
    let mut wall = Vec::new();
    let mut gpu = Vec::new();
    for _ in 0..frames {
        let t = Instant::now();
        // The path integrator renders all of its spp into the still (frame by frame).
        let fi = match scene.settings.integrator {
            vrt_core::Integrator::Path => renderer.render_still(&prepared, &mut target, &scene.camera, &scene.settings)?,
            vrt_core::Integrator::Direct => renderer.render(&prepared, &mut target, &scene.camera, &scene.settings)?,
        };
        renderer.wait()?;
        wall.push(t.elapsed().as_secs_f64() * 1e3);
        if let Some(g) = fi.gpu_ms {
            gpu.push(g);
        }
        if a.progressive.is_none() {
            target.reset_accumulation();
        }
    }
    if frames > 1 {
        // The first frame includes pipeline warm-up: leave it out.
        let (m, lo, hi) = median_and_spread(&mut wall[1..].to_vec());
        eprintln!("{} frames at {w}x{h}: wall median {m:.3} ms (p5 {lo:.3}, p95 {hi:.3}), {:.1} fps", frames - 1, 1e3 / m);
        if gpu.len() > 1 {
            let (m, lo, hi) = median_and_spread(&mut gpu[1..].to_vec());
            eprintln!("GPU median {m:.3} ms (p5 {lo:.3}, p95 {hi:.3}), {:.1} fps", 1e3 / m);
        }
    }
    let lost = target.read_lost_box_pixels(&ctx.device, &ctx.queue)?;
    if lost > 0 {
        eprintln!(
            "warning: {} pixel rays met more than 8 volume boxes overlapping at one point; the farthest-entered of them were not marched there (boxes in sequence are all marched)",
            lost / frames.max(1)
        );
    }
    let px = target.read_rgba8(&ctx.device, &ctx.queue)?;
    crate::save_png(&a.output, w, h, px)?;
    eprintln!("wrote {}", a.output.display());
    Ok(())
}
