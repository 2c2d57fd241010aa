//! The figure path of `vrt render`: outlines, depth cue, supersampling, tiles past one target's
//! size, transparent background and 16-bit PNG (`vrt_gpu::figure`).

use std::path::Path;

use anyhow::{bail, Result};
use vrt_core::figure::FigureSettings;
use vrt_core::Scene;
use vrt_gpu::figure::{FigureRenderer, FigureRequest};
use vrt_gpu::{PreparedScene, Renderer};

/// Whether a `w x h` image fits one render target of this adapter.
pub fn fits_one_target(renderer: &Renderer, w: u32, h: u32) -> bool {
    let l = renderer.device().limits();
    vrt_core::figure::TargetLimits { max_texture_2d: l.max_texture_dimension_2d, max_binding: l.max_storage_buffer_binding_size }.fits(w, h)
}

/// `vrt render` with figure options or past one target's size: the figure renderer, straight
/// into the PNG.
pub fn render_figure(renderer: &Renderer, prepared: &PreparedScene, scene: &Scene, figure: &FigureSettings, out: &Path, timing: bool) -> Result<()> {
    if timing {
        bail!("--frames and --progressive time or refine one target; they do not combine with figure options (outlines, depth cue, --supersample, --tile, --transparent, --png16) or an image past one target");
    }
    let t = std::time::Instant::now();
    let figures = FigureRenderer::new(renderer)?;
    let req = FigureRequest { camera: &scene.camera, settings: &scene.settings, figure, bounds: scene.bounds() };
    let stats = figures.save_png(renderer, prepared, &req, out)?;
    eprintln!(
        "figure {}x{} (rendered {}x{} in {} tiles) in {:.2} s",
        scene.settings.width,
        scene.settings.height,
        stats.rendered[0],
        stats.rendered[1],
        stats.tiles,
        t.elapsed().as_secs_f64()
    );
    eprintln!("wrote {}", out.display());
    Ok(())
}
