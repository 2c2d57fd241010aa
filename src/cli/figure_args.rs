//! The figure flags of `vrt render` and `vrt movie` (outlines, depth cue, supersampling,
//! transparent background, 16-bit PNG, tiles): each overrides the scene file's `[figure]` key of
//! the same name (`vrt_core::figure::FigureSettings`).

use anyhow::{bail, Context, Result};
use clap::Args;
use vrt_core::figure::FigureSettings;

#[derive(Args, Debug, Clone, Default)]
pub struct FigureArgs {
    /// Silhouette outlines this many pixels wide (0: none).
    #[arg(long, value_name = "PIXELS")]
    pub outline_width: Option<u32>,
    /// Outline colour r,g,b (0..1; default black).
    #[arg(long, value_name = "R,G,B")]
    pub outline_color: Option<String>,
    /// A silhouette's depth jump beyond the surface's tangent plane, as a fraction of the scene
    /// depth (default 0.03).
    #[arg(long, value_name = "F")]
    pub outline_depth_jump: Option<f32>,
    /// Also outline creases: neighbouring normals turned by more than this angle (degrees).
    #[arg(long, value_name = "DEG")]
    pub outline_crease: Option<f32>,
    /// Depth cue: blend toward the background with distance.
    #[arg(long)]
    pub depth_cue: bool,
    /// Where the depth cue starts and ends, as fractions of the scene depth (0.5, 1).
    #[arg(long, value_name = "F")]
    pub depth_cue_start: Option<f32>,
    #[arg(long, value_name = "F")]
    pub depth_cue_end: Option<f32>,
    /// Colour the depth cue blends toward (default the background).
    #[arg(long, value_name = "R,G,B")]
    pub depth_cue_color: Option<String>,
    /// Render N x N samples per pixel (an N times larger image, box-filtered down; 1..=8).
    #[arg(long, value_name = "N")]
    pub supersample: Option<u32>,
    /// Transparent background (alpha 0; the PNG has straight alpha).
    #[arg(long)]
    pub transparent: bool,
    /// 16 bits per channel in the PNG.
    #[arg(long)]
    pub png16: bool,
    /// Render in tiles of this edge (pixels of the supersampled image; default: one target when
    /// the adapter holds the image, else the largest tile it holds, at most 2048).
    #[arg(long, value_name = "PIXELS")]
    pub tile: Option<u32>,
}

fn rgb(flag: &str, s: &str) -> Result<[f32; 3]> {
    let c: Vec<f32> = s.split(',').map(|x| x.trim().parse::<f32>()).collect::<Result<_, _>>().with_context(|| format!("{flag} {s:?}: expected r,g,b"))?;
    match c[..] {
        [r, g, b] => Ok([r, g, b]),
        _ => bail!("{flag} {s:?}: expected three numbers r,g,b"),
    }
}

impl FigureArgs {
    /// The scene file's `[figure]` (or the defaults) with these flags over it, checked.
    pub fn apply(&self, base: Option<FigureSettings>) -> Result<FigureSettings> {
        let mut f = base.unwrap_or_default();
        if let Some(v) = self.outline_width {
            f.outline_width = v;
        }
        if let Some(s) = &self.outline_color {
            f.outline_color = rgb("--outline-color", s)?;
        }
        if let Some(v) = self.outline_depth_jump {
            f.outline_depth_jump = v;
        }
        if let Some(v) = self.outline_crease {
            f.outline_crease_deg = v;
        }
        f.depth_cue |= self.depth_cue;
        if let Some(v) = self.depth_cue_start {
            f.depth_cue_start = v;
        }
        if let Some(v) = self.depth_cue_end {
            f.depth_cue_end = v;
        }
        if let Some(s) = &self.depth_cue_color {
            f.depth_cue_color = Some(rgb("--depth-cue-color", s)?);
        }
        if let Some(v) = self.supersample {
            f.supersample = v;
        }
        f.transparent |= self.transparent;
        f.png16 |= self.png16;
        if let Some(v) = self.tile {
            f.tile = v;
        }
        f.validate()?;
        Ok(f)
    }
}

/// The `[figure]` and `[movie]` tables when the inputs are one scene file.
pub fn scene_file_tables(inputs: &[std::path::PathBuf]) -> Result<(Option<FigureSettings>, Option<vrt_core::movie::MovieSpec>)> {
    match inputs {
        [p] if p.extension().is_some_and(|e| e.eq_ignore_ascii_case("toml")) => Ok(vrt_core::figure_tables::load_figure_tables(p)?),
        _ => Ok((None, None)),
    }
}
