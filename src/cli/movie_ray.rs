//! `vrt movie --ray ADDRESS`: the movie rendered as Ray tasks by the Python driver shipped in
//! the wheel (`python -m vrt.ray_movie`, `python/vrt/ray_movie.py`). The scene as built from the
//! inputs and flags is written to a scene file with its `[movie]` and `[figure]` tables, and the
//! driver renders it (frames in order, ffmpeg encoding, resume as `vrt movie` does).

use std::path::PathBuf;
use std::process::Command;

use anyhow::{bail, Context, Result};
use vrt_core::figure::FigureSettings;
use vrt_core::movie::MovieSpec;
use vrt_core::scene_file::SceneTables;
use vrt_core::Scene;

/// The Python that runs the driver: $VRT_PYTHON, else python3.
fn python() -> PathBuf {
    std::env::var_os("VRT_PYTHON").map(PathBuf::from).unwrap_or_else(|| PathBuf::from("python3"))
}

const INSTALL: &str = "vrt movie --ray runs the Python driver `python -m vrt.ray_movie`: install Python 3 with the vrt wheel and Ray (`pip install ray` and the wheel built from python/ by maturin) on this machine and every Ray node, or point VRT_PYTHON at such a Python";

/// Where the Ray driver writes and how (`vrt movie`'s `-o`, `--resume`, `--keep-frames`).
pub struct RayOutput<'a> {
    pub output: &'a std::path::Path,
    pub resume: bool,
    pub keep_frames: bool,
}

pub fn run(a: &RayOutput<'_>, address: &str, scene: &Scene, spec: &MovieSpec, figure: &FigureSettings) -> Result<()> {
    let py = python();
    let probe = Command::new(&py).args(["-c", "import ray, vrt.ray_movie"]).output();
    match probe {
        Err(e) => bail!("{}: cannot run it ({e}). {INSTALL}", py.display()),
        Ok(o) if !o.status.success() => {
            let why = String::from_utf8_lossy(&o.stderr);
            let last = why.lines().last().unwrap_or("").trim();
            bail!("{} cannot import ray and vrt.ray_movie ({last}). {INSTALL}", py.display());
        }
        Ok(_) => {}
    }
    let dir = std::env::temp_dir().join(format!("vrt-movie-ray-{}", std::process::id()));
    std::fs::create_dir_all(&dir).with_context(|| format!("making {}", dir.display()))?;
    let file = dir.join("scene.toml");
    let tables = SceneTables { figure: Some(figure.clone()), movie: Some(spec.clone()) };
    vrt_core::scene_file::save_scene_with(scene, &tables, &file).context("writing the scene for Ray (every volume, mesh and molecule needs a file)")?;
    let mut cmd = Command::new(&py);
    cmd.args(["-m", "vrt.ray_movie", "--scene"]).arg(&file).arg("--output").arg(a.output);
    if address != "local" {
        cmd.args(["--address", address]);
    }
    if a.resume {
        cmd.arg("--resume");
    }
    if a.keep_frames {
        cmd.arg("--keep-frames");
    }
    eprintln!("rendering on Ray ({address}) through {} -m vrt.ray_movie", py.display());
    let status = cmd.status().with_context(|| format!("running {}", py.display()));
    std::fs::remove_dir_all(&dir).ok();
    let status = status?;
    if !status.success() {
        bail!("the Ray movie driver failed ({status}); its messages are above");
    }
    Ok(())
}
