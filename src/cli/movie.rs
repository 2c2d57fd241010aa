//! `vrt movie`: a camera path (turntable, rock, keyframes) and keyframed values rendered to a
//! PNG sequence or, through ffmpeg, an MP4 / WebM.

use std::io::Write;
use std::path::PathBuf;

use anyhow::{bail, Context, Result};
use clap::Args;
use vrt_core::movie::{CameraPath, MoviePlan, MovieSpec, SeriesSpec, TimeTrack};
use vrt_gpu::figure::FigureRenderer;
use vrt_gpu::Renderer;

use super::figure_args::FigureArgs;
use super::render::{EffectArgs, MoleculeArgs};
use super::{GpuArgs, RawArgs};

#[derive(Args, Debug)]
pub struct MovieArgs {
    /// Scene file (.toml; its [movie] table gives the path and keyframes), or volume, mesh and
    /// molecule files. None: the default scene.
    pub inputs: Vec<PathBuf>,
    /// Output: a folder for a PNG sequence (frame_000000.png, ...), or movie.mp4 (H.264) /
    /// movie.webm (VP9) encoded by ffmpeg.
    #[arg(short, long)]
    pub output: PathBuf,
    /// Frames (over the scene file's `frames`).
    #[arg(long)]
    pub frames: Option<u32>,
    /// Frames per second of an encoded movie (30).
    #[arg(long)]
    pub fps: Option<f32>,
    /// Camera path: turntable, rock, keyframes (the scene file's) or still.
    #[arg(long, value_name = "PATH")]
    pub path: Option<String>,
    /// Turn axis x,y,z (default the camera's up).
    #[arg(long, value_name = "X,Y,Z")]
    pub axis: Option<String>,
    /// Turntable angle over the movie (360).
    #[arg(long)]
    pub degrees: Option<f32>,
    /// Rock amplitude in degrees (15) and swings (1).
    #[arg(long)]
    pub rock_degrees: Option<f32>,
    #[arg(long)]
    pub cycles: Option<f32>,
    /// Video codec: h264 or vp9 (default by the output's extension).
    #[arg(long)]
    pub codec: Option<String>,
    /// Time: "linear" (frame i shows trajectory frame / series volume time_start + i *
    /// time_stride; without --frames, one frame per step) or "none".
    #[arg(long, value_name = "TRACK")]
    pub time: Option<String>,
    #[arg(long, value_name = "STEP")]
    pub time_start: Option<u32>,
    #[arg(long, value_name = "STEPS")]
    pub time_stride: Option<u32>,
    /// A numbered volume series replacing the first volume (`[movie] volume`), one file per
    /// time step: a pattern such as "maps/map_*.mrc" (quote it) or one file; sets --time linear
    /// unless a time track is given.
    #[arg(long, value_name = "PATTERN")]
    pub series: Option<String>,
    /// Render the frames as tasks on the Ray cluster at ADDRESS ("auto", "ray://head:10001",
    /// "local": a Ray started on this machine) through the Python driver `python -m
    /// vrt.ray_movie` (python3 or $VRT_PYTHON, with `pip install ray` and the vrt wheel).
    #[arg(long, value_name = "ADDRESS")]
    pub ray: Option<String>,
    /// Keep the frames already rendered (an interrupted movie) and render the rest.
    #[arg(long)]
    pub resume: bool,
    /// Render over frames already in the output folder.
    #[arg(long)]
    pub overwrite: bool,
    /// Keep the PNG frames of an encoded movie (OUTPUT.frames/).
    #[arg(long)]
    pub keep_frames: bool,
    #[command(flatten)]
    pub molecules: MoleculeArgs,
    #[command(flatten)]
    pub effects: EffectArgs,
    #[command(flatten)]
    pub figure: FigureArgs,
    #[command(flatten)]
    pub gpu: GpuArgs,
    #[command(flatten)]
    pub raw: RawArgs,
    #[command(flatten)]
    pub storage: super::StorageArgs,
}

/// Where the frames go and what encodes them.
enum Output {
    Frames(PathBuf),
    Encoded { out: PathBuf, frames: PathBuf, encoder: &'static str, ffmpeg: PathBuf },
}

impl MovieArgs {
    /// The scene file's [movie] (or the defaults) with the flags over it.
    fn spec(&self, base: Option<MovieSpec>) -> Result<MovieSpec> {
        let mut s = base.unwrap_or_default();
        if let Some(v) = self.frames {
            s.frames = Some(v);
        }
        if let Some(v) = self.fps {
            s.fps = v;
        }
        if let Some(p) = &self.path {
            s.path = match p.as_str() {
                "turntable" => CameraPath::Turntable,
                "rock" => CameraPath::Rock,
                "keyframes" => CameraPath::Keyframes,
                "still" => CameraPath::Still,
                _ => bail!("--path {p:?}: expected turntable, rock, keyframes or still"),
            };
        }
        if let Some(a) = &self.axis {
            let v: Vec<f32> =
                a.split(',').map(|x| x.trim().parse::<f32>()).collect::<Result<_, _>>().with_context(|| format!("--axis {a:?}: expected x,y,z"))?;
            let [x, y, z] = v[..] else { bail!("--axis {a:?}: expected three numbers x,y,z") };
            s.axis = Some([x, y, z]);
        }
        if let Some(v) = self.degrees {
            s.degrees = v;
        }
        if let Some(v) = self.rock_degrees {
            s.rock_degrees = v;
        }
        if let Some(v) = self.cycles {
            s.cycles = v;
        }
        if let Some(c) = &self.codec {
            s.codec = Some(c.clone());
        }
        if let Some(t) = &self.time {
            s.time = match t.as_str() {
                "linear" => TimeTrack::Linear,
                "none" => TimeTrack::None,
                _ => bail!("--time {t:?}: expected linear or none"),
            };
        }
        if let Some(v) = self.time_start {
            s.time_start = v;
        }
        if let Some(v) = self.time_stride {
            s.time_stride = v;
        }
        if let Some(p) = &self.series {
            s.series = Some(SeriesSpec::Pattern(p.clone()));
            if self.time.is_none() && !s.keyframes.iter().any(|k| k.time.is_some()) {
                s.time = TimeTrack::Linear;
            }
        }
        s.validate()?;
        Ok(s)
    }

    fn output(&self, spec: &MovieSpec) -> Result<Output> {
        let o = &self.output;
        let ext = o.extension().and_then(|e| e.to_str()).map(str::to_ascii_lowercase);
        let folder = o.is_dir() || o.to_string_lossy().ends_with('/') || ext.is_none();
        if folder {
            if let Some(c) = &spec.codec {
                bail!("{}: a folder gets a PNG sequence; codec {c:?} needs an output such as movie.mp4 or movie.webm", o.display());
            }
            return Ok(Output::Frames(o.clone()));
        }
        let ext = ext.expect("not a folder");
        let codec = match (&spec.codec, ext.as_str()) {
            (Some(c), _) => c.clone(),
            (None, "mp4" | "mov" | "mkv") => "h264".into(),
            (None, "webm") => "vp9".into(),
            (None, "png") => bail!("{}: a PNG sequence goes into a folder: give -o a folder (e.g. frames/)", o.display()),
            (None, e) => bail!("{}: unknown movie container .{e}; use .mp4 (H.264), .webm (VP9) or a folder for PNG frames", o.display()),
        };
        let (cext, encoder) = vrt_core::movie::codec(&codec)?;
        if cext != ext && !(cext == "mp4" && matches!(ext.as_str(), "mov" | "mkv")) {
            bail!("{}: codec {codec} goes into .{cext}, not .{ext}", o.display());
        }
        let ffmpeg = vrt_gpu::movie::find_ffmpeg().ok_or_else(|| vrt_gpu::movie::ffmpeg_missing(o))?;
        let mut frames = o.clone().into_os_string();
        frames.push(".frames");
        Ok(Output::Encoded { out: o.clone(), frames: frames.into(), encoder, ffmpeg })
    }
}

pub fn run(a: MovieArgs) -> Result<()> {
    let (fig_base, movie_base) = super::figure_args::scene_file_tables(&a.inputs)?;
    let spec = a.spec(movie_base)?;
    let figure = a.figure.apply(fig_base)?;
    // Checked before anything is loaded or rendered: a missing ffmpeg fails now.
    let output = a.output(&spec)?;
    let dir = match &output {
        Output::Frames(d) | Output::Encoded { frames: d, .. } => d.clone(),
    };
    let existing = vrt_gpu::movie::frame_path(&dir, 0).is_file();
    if existing && !a.resume && !a.overwrite {
        bail!("{} already holds frames: --resume continues that movie, --overwrite renders them again", dir.display());
    }
    let mut scene = super::render::scene_from_inputs_with(&a.inputs, &a.raw, &a.molecules, Some(&a.effects))?;
    if a.inputs.iter().any(|p| p.extension().is_some_and(|e| e.eq_ignore_ascii_case("toml"))) {
        if let Some(f) = a.molecules.given().first() {
            bail!("{f} applies to molecule files on the command line; a scene file sets it in [[molecules]]");
        }
    }
    a.effects.apply(&mut scene.settings)?;
    scene.validate().context("the movie's scene")?;
    let plan = MoviePlan::new(&spec, &scene).map_err(|e| anyhow::anyhow!("[movie]: {e}"))?;
    if let Some(address) = &a.ray {
        let out = super::movie_ray::RayOutput { output: &a.output, resume: a.resume, keep_frames: a.keep_frames };
        return super::movie_ray::run(&out, address, &scene, &spec, &figure);
    }
    let ctx = super::open_gpu(&a.gpu)?;
    eprintln!("adapter: {}", vrt_gpu::describe_adapter(&ctx.info()));
    let mut renderer = Renderer::new(&ctx.device, &ctx.queue)?;
    renderer.storage = a.storage.options()?;
    // (A moving molecule drawn as a cartoon or surface was refused by MoviePlan::new.)
    vrt_core::molecule::derived::add_derived_geometry_with(&mut scene, vrt_gpu::density_provider_for(&ctx.info(), &ctx.device, &ctx.queue)?)
        .map_err(anyhow::Error::msg)?;
    let mut prepared = renderer.prepare(&scene)?;
    let figures = FigureRenderer::new(&renderer)?;
    let (w, h) = (scene.settings.width, scene.settings.height);
    eprintln!("{} frames of {w}x{h} ({:?} path) into {}", plan.frames, spec.path, dir.display());
    let stats = vrt_gpu::movie::render_frames(&renderer, &figures, &mut prepared, &mut scene, &plan, &figure, &dir, a.resume, &mut |p| {
        eprint!("\rframe {}/{}  {:.2} frames/s  {:.0} s left   ", p.done, p.total, p.fps(), p.eta());
        std::io::stderr().flush().ok();
    })?;
    eprintln!();
    if stats.skipped > 0 {
        eprintln!("resumed: {} frames were already there, {} rendered", stats.skipped, stats.rendered);
    }
    match output {
        Output::Frames(d) => eprintln!("wrote {} frames to {}", plan.frames, d.display()),
        Output::Encoded { out, frames, encoder, ffmpeg } => {
            vrt_gpu::movie::encode(&ffmpeg, &frames, spec.fps, encoder, &out)?;
            if !a.keep_frames {
                std::fs::remove_dir_all(&frames).with_context(|| format!("removing {}", frames.display()))?;
            }
            eprintln!("wrote {} ({} frames, {encoder})", out.display(), plan.frames);
        }
    }
    Ok(())
}
