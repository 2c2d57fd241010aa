//! Command-line interface of the `vrt` binary.

use std::path::PathBuf;

use anyhow::{bail, Context, Result};
use clap::{Args, Parser, Subcommand};

pub mod bench;
pub mod figure;
pub mod figure_args;
pub mod filter_args;
pub mod map_args;
pub mod movie;
pub mod movie_ray;
pub mod render;
pub mod render_args;
pub mod stream;
pub mod zarr_args;

#[derive(Parser, Debug)]
#[command(name = "vrt", version, about = "Real-time ray tracing of volumetric data with triangle meshes (wgpu)")]
pub struct Cli {
    #[command(subcommand)]
    pub command: Command,
}

#[derive(Subcommand, Debug)]
pub enum Command {
    /// Render a scene file, volumes and meshes, or the built-in default scene, to a PNG.
    Render(Box<render::RenderArgs>),
    /// Benchmark standard scenes (or given files) and print a table (or JSON).
    Bench(Box<bench::BenchArgs>),
    /// Print what a volume or mesh file holds; with no file (or --gpu), the GPU adapter.
    Info(Box<InfoArgs>),
    /// Render a movie (turntable, rock, keyframes) to a PNG sequence or, with ffmpeg, MP4 / WebM.
    Movie(Box<movie::MovieArgs>),
}

/// Options shared by commands that open a GPU.
#[derive(Args, Debug, Clone, Default)]
pub struct GpuArgs {
    /// Adapter to use: substring of its name or a backend (vulkan, gl, ...). Also $VRT_ADAPTER.
    #[arg(long)]
    pub adapter: Option<String>,
}

#[derive(Args, Debug)]
pub struct InfoArgs {
    /// Volume (.mrc .map .ccp4 .dx .cube .nrrd .nhdr .raw, optionally .gz; .zarr), mesh (.obj),
    /// molecule (.pdb .cif .gro) or trajectory (.xtc .dcd: frames, atoms, box) files.
    pub files: Vec<PathBuf>,
    /// Also open the GPU, list adapters and run a trivial compute shader.
    #[arg(long)]
    pub gpu: bool,
    /// Read only the header (MRC / CCP4, also .gz), not the voxels: grid, type, the bytes it
    /// takes in memory and on the GPU, placement, the header's statistics. For maps too large to
    /// read just to look at.
    #[arg(long)]
    pub header: bool,
    /// Also plan each volume's GPU storage without a GPU: bytes dense and in 64³ bricks with
    /// sparse residency under the first picture's transfer function or isosurface, against the
    /// voxel bytes at the GPU precision (with --brick-size, --max-texture-3d).
    #[arg(long)]
    pub gpu_plan: bool,
    /// Brick edge for --gpu-plan.
    #[arg(long, value_name = "N", default_value_t = 64)]
    pub brick_size: u32,
    /// Largest 3D texture edge --gpu-plan assumes (wgpu's default limit is 2048; NVIDIA and AMD
    /// Vulkan drivers allow 16384).
    #[arg(long, value_name = "N", default_value_t = 16384)]
    pub max_texture_3d: u32,
    /// Print the WGSL that the shaders share with the CPU (generated from the Rust definitions:
    /// structs, constants and the scene's bindings) and exit.
    #[arg(long)]
    pub wgsl: bool,
    #[command(flatten)]
    pub gpu_args: GpuArgs,
    #[command(flatten)]
    pub raw: RawArgs,
}

/// How volumes are stored on the GPU (`vrt_gpu::StorageOptions`).
#[derive(Args, Debug, Clone, Default)]
pub struct StorageArgs {
    /// Volume storage: auto (dense where a volume fits one 3D texture and the atlas, bricked
    /// where not or where the memory budget needs it), always (every volume bricked), never, or
    /// streamed (a resolution pyramid in a brick cache of --gpu-memory; only the bricks the view
    /// needs are uploaded, coarser levels stand in for the others until they arrive).
    #[arg(long, value_name = "MODE", default_value = "auto")]
    pub bricks: String,
    /// Brick edge in voxels (a multiple of 8; stored with a one-voxel apron).
    #[arg(long, value_name = "N", default_value_t = 64)]
    pub brick_size: u32,
    /// Sparse bricks: leave bricks that every transfer function and level shows empty off the GPU.
    #[arg(long, value_name = "BOOL", default_value_t = true, action = clap::ArgAction::Set)]
    pub sparse: bool,
    /// GPU memory the volumes may use, e.g. 512M or 6G (also $VRT_GPU_BUDGET): a scene that needs
    /// more is refused with what it needs and which flag helps, before anything is allocated.
    #[arg(long, value_name = "BYTES")]
    pub gpu_budget: Option<String>,
    /// GPU precision of u16, i16 and f32 volumes (a scene file's per-volume `precision` wins):
    /// auto (R16Float of values normalised to the range), u8 (8 bits, 1/255 of the range: half
    /// the memory) or f32 (R32Float, bricked: twice the memory; needs a GPU that filters 32-bit
    /// float textures); u8 and i8 are exact either way.
    #[arg(long, value_name = "P", default_value = "auto")]
    pub precision: String,
    /// GPU brick cache of each streamed volume (--bricks streamed), e.g. 2G.
    #[arg(long, value_name = "BYTES", default_value = "2G")]
    pub gpu_memory: String,
    /// Host memory for decoded bricks of each streamed volume (--bricks streamed), e.g. 1G.
    #[arg(long, value_name = "BYTES", default_value = "1G")]
    pub host_cache: String,
}

impl StorageArgs {
    pub fn options(&self) -> Result<vrt_gpu::StorageOptions> {
        let Some(mode) = vrt_gpu::BrickMode::parse(&self.bricks) else { bail!("--bricks {:?}: expected {}", self.bricks, vrt_gpu::BrickMode::NAMES) };
        let budget = match (&self.gpu_budget, std::env::var("VRT_GPU_BUDGET").ok()) {
            (Some(b), _) => Some(parse_bytes(b).with_context(|| format!("--gpu-budget {b:?}"))?),
            (None, Some(b)) => Some(parse_bytes(&b).with_context(|| format!("VRT_GPU_BUDGET={b:?}"))?),
            (None, None) => None,
        };
        let precision = vrt_core::precision::Precision::parse(&self.precision).map_err(|e| anyhow::anyhow!("--{e}"))?;
        let o = vrt_gpu::StorageOptions {
            mode,
            brick_size: self.brick_size,
            sparse: self.sparse,
            max_texture_3d: None,
            memory_budget: budget,
            precision,
            stream: self.stream_options()?,
        };
        o.validate().map_err(|e| anyhow::anyhow!("--brick-size: {e}"))?;
        Ok(o)
    }
}

impl StorageArgs {
    /// The streamed-storage budgets (`--gpu-memory`, `--host-cache`); an empty default (no flag
    /// parsed: `StorageArgs::default()`) keeps the library's.
    fn stream_options(&self) -> Result<vrt_gpu::stream::StreamOptions> {
        let mut s = vrt_gpu::stream::StreamOptions::default();
        if !self.gpu_memory.is_empty() {
            s.gpu_bytes = parse_bytes(&self.gpu_memory).with_context(|| format!("--gpu-memory {:?}", self.gpu_memory))?;
        }
        if !self.host_cache.is_empty() {
            s.host_bytes = parse_bytes(&self.host_cache).with_context(|| format!("--host-cache {:?}", self.host_cache))?;
        }
        Ok(s)
    }
}

/// Bytes from `123`, `512K`, `64M`, `1.5G`, `2GiB` (powers of 1024; `vrt_core::io::parse_bytes`).
pub fn parse_bytes(s: &str) -> Result<u64> {
    vrt_core::io::parse_bytes(s).map_err(anyhow::Error::msg)
}

/// How to read a headerless `.raw` volume.
#[derive(Args, Debug, Clone, Default)]
pub struct RawArgs {
    /// Dimensions of a .raw volume, e.g. 32x32x32.
    #[arg(long, value_name = "XxYxZ")]
    pub raw_dims: Option<String>,
    /// Voxel type of a .raw volume: u8, i8, u16, i16, f32.
    #[arg(long, default_value = "u8")]
    pub raw_type: String,
    /// A .raw volume is big-endian.
    #[arg(long)]
    pub raw_big_endian: bool,
    #[command(flatten)]
    pub zarr: zarr_args::ZarrArgs,
}

impl RawArgs {
    pub fn load_options(&self) -> Result<vrt_core::io::LoadOptions> {
        let mut o = vrt_core::io::LoadOptions { zarr: self.zarr.options()?, ..Default::default() };
        if let Some(d) = &self.raw_dims {
            let dims: Vec<u32> = d
                .split(['x', 'X', ','])
                .map(|s| s.trim().parse::<u32>())
                .collect::<Result<_, _>>()
                .with_context(|| format!("--raw-dims {d:?}: expected e.g. 32x32x32"))?;
            if dims.len() != 3 {
                bail!("--raw-dims {d:?}: expected three numbers, e.g. 32x32x32");
            }
            let voxel_type = match self.raw_type.as_str() {
                "u8" => vrt_core::VoxelType::U8,
                "i8" => vrt_core::VoxelType::I8,
                "u16" => vrt_core::VoxelType::U16,
                "i16" => vrt_core::VoxelType::I16,
                "f32" => vrt_core::VoxelType::F32,
                t => bail!("--raw-type {t:?}: expected u8, i8, u16, i16 or f32"),
            };
            o.raw = Some(vrt_core::io::RawSpec {
                dims: [dims[0], dims[1], dims[2]],
                voxel_type,
                big_endian: self.raw_big_endian,
                header_bytes: 0,
                spacing: [1.0; 3],
            });
        }
        Ok(o)
    }
}

pub fn open_gpu(args: &GpuArgs) -> Result<vrt_gpu::GpuContext> {
    let ctx = vrt_gpu::GpuContext::new(args.adapter.as_deref())?;
    Ok(ctx)
}

pub fn run(cli: Cli) -> Result<()> {
    match cli.command {
        Command::Render(a) => render::run(*a),
        Command::Bench(a) => bench::run(*a),
        Command::Info(a) => info(*a),
        Command::Movie(a) => movie::run(*a),
    }
}

fn info(a: InfoArgs) -> Result<()> {
    if a.wgsl {
        use std::io::Write;
        let mut out = std::io::stdout().lock();
        for (path, text) in vrt_gpu::shader::generated_files(Default::default()) {
            // A closed pipe (`| head`) ends the listing quietly.
            if writeln!(out, "// ---- {path}\n{text}").is_err() {
                break;
            }
        }
        return Ok(());
    }
    let opts = a.raw.load_options()?;
    for f in &a.files {
        if a.header {
            println!("{}", vrt_core::info::describe_mrc_header(f)?);
            continue;
        }
        let text = if vrt_core::molecule::trajectory::TrajectoryFormat::of_path(f).is_some() {
            vrt_core::molecule::trajectory::describe_trajectory(f)?
        } else if vrt_core::io::is_mesh_path(f) || vrt_core::molecule::is_molecule_path(f) || opts.raw.is_none() {
            vrt_core::info::describe_file_with(f, &opts)?
        } else {
            let v = vrt_core::io::load_volume_with(f, &with_progress(&opts, f))?;
            vrt_core::info::describe_volume(&v)
        };
        println!("{text}");
        if a.gpu_plan && vrt_core::io::volume_format(f).is_some() {
            println!("{}", gpu_plan(f, &a)?);
        }
    }
    if a.gpu || a.files.is_empty() {
        let instance = wgpu::Instance::new(wgpu::InstanceDescriptor::new_without_display_handle().with_env());
        let adapters = vrt_gpu::GpuContext::adapters(&instance);
        println!("adapters:");
        for ad in &adapters {
            println!("  {}", vrt_gpu::describe_adapter(&ad.get_info()));
        }
        let ctx = open_gpu(&a.gpu_args)?;
        let info = ctx.info();
        println!("using: {}", vrt_gpu::describe_adapter(&info));
        let l = ctx.device.limits();
        println!(
            "limits: 3D texture {}, storage buffer binding {} MiB, buffer {} MiB; timestamps: {}",
            l.max_texture_dimension_3d,
            l.max_storage_buffer_binding_size / (1 << 20),
            l.max_buffer_size / (1 << 20),
            ctx.device.features().contains(wgpu::Features::TIMESTAMP_QUERY)
        );
        let input: Vec<u32> = (0..256).collect();
        let out = vrt_gpu::run_trivial(&ctx.device, &ctx.queue, &input)?;
        let ok = out.iter().enumerate().all(|(i, &v)| v == (i as u32) * (i as u32) + i as u32);
        println!("trivial compute shader: {}", if ok { "ok" } else { "WRONG RESULT" });
        if !ok {
            bail!("the trivial compute shader returned wrong values on {}", info.name);
        }
    }
    Ok(())
}

/// `vrt info --gpu-plan`: the volume's GPU bytes dense and bricked (sparse under the first
/// picture's display), planned on the CPU as `Renderer::prepare` would.
fn gpu_plan(f: &std::path::Path, a: &InfoArgs) -> Result<String> {
    use vrt_gpu::scene_gpu::AtlasPlan;
    let scene = render::scene_from_inputs(&[f.to_path_buf()], &a.raw)?;
    let used: Vec<bool> = scene.volumes.iter().map(|_| true).collect();
    let o = vrt_gpu::StorageOptions { brick_size: a.brick_size, ..Default::default() };
    o.validate().map_err(|e| anyhow::anyhow!("--brick-size: {e}"))?;
    let v = &scene.volumes[0];
    let bits = o.texels(v).bits();
    let voxel_bytes = v.voxel_count() * bits / 8;
    let ratio = |b: u64| b as f64 / voxel_bytes as f64;
    let mut out = format!("GPU plan ({bits}-bit texels, {} of voxels):", vrt_core::io::human_bytes(voxel_bytes));
    if v.dims.iter().all(|&n| n <= a.max_texture_3d) {
        out += &format!("\n  dense: {} ({:.2}x)", vrt_core::io::human_bytes(voxel_bytes), 1.0);
    } else {
        out += &format!("\n  dense: not possible (a side over {} voxels)", a.max_texture_3d);
    }
    for sparse in [false, true] {
        let o = vrt_gpu::StorageOptions { sparse, ..o };
        let p = AtlasPlan::new(&scene, &used, &used, &o, a.max_texture_3d).map_err(|e| anyhow::anyhow!("{e}"))?;
        let g = p.grids[0].as_ref().expect("bricked");
        out += &format!(
            "\n  bricked {}³{}: {} of {} bricks, {} with aprons and page table ({:.2}x); the pool texture {} ({:.2}x)",
            a.brick_size,
            if sparse { ", sparse under the first picture" } else { ", all resident" },
            g.resident_count(),
            g.count(),
            vrt_core::io::human_bytes(p.per_volume[0]),
            ratio(p.per_volume[0]),
            vrt_core::io::human_bytes(p.bytes),
            ratio(p.bytes)
        );
    }
    Ok(out)
}

/// `opts` with a progress bar on stderr for reading `f`'s voxels, shown once a load has taken a
/// second (and only when stderr is a terminal).
pub fn with_progress(opts: &vrt_core::io::LoadOptions, f: &std::path::Path) -> vrt_core::io::LoadOptions {
    use std::io::IsTerminal;
    if !std::io::stderr().is_terminal() {
        return opts.clone();
    }
    let name = f.file_name().map(|n| n.to_string_lossy().into_owned()).unwrap_or_default();
    let start = std::time::Instant::now();
    let bar: std::sync::Mutex<Option<indicatif::ProgressBar>> = std::sync::Mutex::new(None);
    let progress = vrt_core::io::Progress::new(move |done, total| {
        let mut b = bar.lock().unwrap_or_else(|e| e.into_inner());
        if b.is_none() && start.elapsed().as_secs_f64() > 1.0 && done < total {
            let p = indicatif::ProgressBar::new(total);
            p.set_style(
                indicatif::ProgressStyle::with_template("reading {msg} [{bar:40}] {bytes}/{total_bytes} ({bytes_per_sec}, {eta})")
                    .unwrap_or_else(|_| indicatif::ProgressStyle::default_bar())
                    .progress_chars("=> "),
            );
            p.set_message(name.clone());
            *b = Some(p);
        }
        if let Some(p) = b.as_ref() {
            p.set_position(done);
            if done >= total {
                p.finish_and_clear();
            }
        }
    });
    vrt_core::io::LoadOptions { progress, ..opts.clone() }
}
