//! Figure options (outlines, depth cue, supersampling, transparent background, 16-bit PNG,
//! tiles) and the tile plan: the geometry of rendering an image of any size in pieces that the
//! adapter can hold, seamlessly. No GPU here; `vrt_gpu::figure` renders by this plan.

use serde::{Deserialize, Serialize};

/// Largest supersampling factor (N x N samples per output pixel).
pub const MAX_SUPERSAMPLE: u32 = 8;
/// Largest outline width in output pixels.
pub const MAX_OUTLINE_WIDTH: u32 = 16;
/// Largest output image side (any size by tiles; this bounds the arithmetic, not the adapter).
pub const MAX_IMAGE_SIDE: u32 = 65536;

/// How a still (or every frame of a movie) is finished: the scene file's `[figure]` table.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct FigureSettings {
    /// Silhouette outline width in output pixels (0: no outlines).
    pub outline_width: u32,
    /// Outline colour (linear RGB, 0..1).
    pub outline_color: [f32; 3],
    /// A depth jump across a silhouette, as a fraction of the scene depth, beyond what the
    /// surface's tangent plane predicts.
    pub outline_depth_jump: f32,
    /// Normal discontinuities (creases) sharper than this angle in degrees are outlined too
    /// (0: only depth silhouettes).
    pub outline_crease_deg: f32,
    /// Depth cue: blend toward the background colour with distance.
    pub depth_cue: bool,
    /// Where the blend starts and where it is complete, as fractions of the scene depth (0 at
    /// the scene's nearest point to the camera, 1 at its farthest).
    pub depth_cue_start: f32,
    pub depth_cue_end: f32,
    /// Colour the depth cue blends toward (default: the background).
    pub depth_cue_color: Option<[f32; 3]>,
    /// Render N x N samples per pixel (an N times larger image, box-filtered down).
    pub supersample: u32,
    /// Transparent background (alpha 0), written with straight alpha.
    pub transparent: bool,
    /// 16 bits per channel in the PNG.
    pub png16: bool,
    /// Tile edge in rendered pixels (0: automatic, the whole image when the adapter holds it).
    pub tile: u32,
}

impl Default for FigureSettings {
    fn default() -> Self {
        Self {
            outline_width: 0,
            outline_color: [0.0; 3],
            outline_depth_jump: 0.03,
            outline_crease_deg: 0.0,
            depth_cue: false,
            depth_cue_start: 0.5,
            depth_cue_end: 1.0,
            depth_cue_color: None,
            supersample: 1,
            transparent: false,
            png16: false,
            tile: 0,
        }
    }
}

/// What is wrong with figure settings or a tile plan.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum FigureError {
    #[error("supersample {0} must be in 1..={MAX_SUPERSAMPLE}")]
    Supersample(u32),
    #[error("outline width {0} pixels must be at most {MAX_OUTLINE_WIDTH}")]
    OutlineWidth(u32),
    #[error("{name} {value} must be in {range}")]
    Range { name: &'static str, value: f32, range: &'static str },
    #[error("depth cue start {start} must be below its end {end}")]
    DepthCueOrder { start: f32, end: f32 },
    #[error("image size {width}x{height} (after supersampling) must be 1..={MAX_IMAGE_SIDE} on a side")]
    ImageSize { width: u64, height: u64 },
    #[error(
        "tile size {tile} (plus a margin of {margin} pixels on each side for the outline kernel) is above this adapter's limit of {limit} pixels a side{why}"
    )]
    TileTooLarge { tile: u32, margin: u32, limit: u32, why: String },
    #[error("tile size {tile} must be a multiple of the supersampling factor {supersample}")]
    TileMultiple { tile: u32, supersample: u32 },
}

impl FigureSettings {
    pub fn validate(&self) -> Result<(), FigureError> {
        if !(1..=MAX_SUPERSAMPLE).contains(&self.supersample) {
            return Err(FigureError::Supersample(self.supersample));
        }
        if self.outline_width > MAX_OUTLINE_WIDTH {
            return Err(FigureError::OutlineWidth(self.outline_width));
        }
        let unit = |name, value: f32| if (0.0..=1.0).contains(&value) { Ok(()) } else { Err(FigureError::Range { name, value, range: "0..=1" }) };
        for (i, c) in self.outline_color.iter().enumerate() {
            unit(["outline_color red", "outline_color green", "outline_color blue"][i], *c)?;
        }
        for c in self.depth_cue_color.iter().flatten() {
            unit("depth_cue_color", *c)?;
        }
        if !(self.outline_depth_jump > 0.0 && self.outline_depth_jump.is_finite()) {
            return Err(FigureError::Range { name: "outline_depth_jump", value: self.outline_depth_jump, range: "(0, inf)" });
        }
        if !(0.0..180.0).contains(&self.outline_crease_deg) {
            return Err(FigureError::Range { name: "outline_crease_deg", value: self.outline_crease_deg, range: "0..180" });
        }
        if !(self.depth_cue_start.is_finite() && self.depth_cue_end.is_finite()) {
            return Err(FigureError::Range { name: "depth_cue_start/end", value: self.depth_cue_start, range: "finite numbers" });
        }
        if self.depth_cue && self.depth_cue_start >= self.depth_cue_end {
            return Err(FigureError::DepthCueOrder { start: self.depth_cue_start, end: self.depth_cue_end });
        }
        Ok(())
    }

    /// Outline width in rendered pixels (scaled by the supersampling factor).
    pub fn render_outline_width(&self) -> u32 {
        self.outline_width * self.supersample
    }

    /// Pixels a tile must render past its core on each side so that the post pass sees every
    /// neighbour its kernel reads: the outline disc plus the one-pixel edge test.
    pub fn margin(&self) -> u32 {
        match self.render_outline_width() {
            0 => 0,
            w => w + 1,
        }
    }

    /// Whether anything beyond a plain render is asked for.
    pub fn is_plain(&self) -> bool {
        *self
            == Self { outline_depth_jump: self.outline_depth_jump, depth_cue_start: self.depth_cue_start, depth_cue_end: self.depth_cue_end, ..Self::default() }
    }
}

/// A rectangle of pixels in the whole rendered image.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Rect {
    pub x: u32,
    pub y: u32,
    pub w: u32,
    pub h: u32,
}

/// One tile: the pixels it delivers (`core`) and the pixels it renders (`render`: the core and
/// a margin, clipped to the image).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Tile {
    pub core: Rect,
    pub render: Rect,
}

/// The adapter's limits that bound one render target.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct TargetLimits {
    pub max_texture_2d: u32,
    /// Largest storage-buffer binding in bytes (the float colour buffer: 16 bytes a pixel).
    pub max_binding: u64,
}

impl TargetLimits {
    /// The largest square edge a target may have.
    pub fn max_edge(&self) -> u32 {
        let by_buffer = ((self.max_binding / 16) as f64).sqrt().floor() as u32;
        self.max_texture_2d.min(by_buffer)
    }
    /// Whether a `w x h` target fits.
    pub fn fits(&self, w: u32, h: u32) -> bool {
        w <= self.max_texture_2d && h <= self.max_texture_2d && w as u64 * h as u64 * 16 <= self.max_binding
    }
}

/// Tiles of a `width x height` rendered image, row-major (every tile of a row shares its core
/// rows, so rows of tiles can be written out in order). `tile` 0 chooses: the whole image in one
/// target when it fits, else the largest square (a multiple of `multiple`, at most 2048) that
/// fits with its margin.
pub fn plan_tiles(width: u32, height: u32, tile: u32, margin: u32, multiple: u32, limits: &TargetLimits) -> Result<Vec<Tile>, FigureError> {
    if width == 0 || height == 0 || width > MAX_IMAGE_SIDE || height > MAX_IMAGE_SIDE {
        return Err(FigureError::ImageSize { width: width as u64, height: height as u64 });
    }
    let multiple = multiple.max(1);
    let max_edge = limits.max_edge();
    let edge = if tile == 0 {
        if limits.fits(width, height) {
            return Ok(vec![Tile { core: Rect { x: 0, y: 0, w: width, h: height }, render: Rect { x: 0, y: 0, w: width, h: height } }]);
        }
        let e = max_edge.saturating_sub(2 * margin).min(2048) / multiple * multiple;
        if e == 0 {
            return Err(FigureError::TileTooLarge { tile: multiple, margin, limit: max_edge, why: String::new() });
        }
        e
    } else {
        if !tile.is_multiple_of(multiple) {
            return Err(FigureError::TileMultiple { tile, supersample: multiple });
        }
        if tile + 2 * margin > max_edge {
            return Err(FigureError::TileTooLarge {
                tile,
                margin,
                limit: max_edge,
                why: format!(
                    " (the smaller of its largest 2D texture, {}, and the square whose colour buffer fits its {}-byte storage binding)",
                    limits.max_texture_2d, limits.max_binding
                ),
            });
        }
        tile
    };
    let mut tiles = Vec::new();
    for y in (0..height).step_by(edge as usize) {
        for x in (0..width).step_by(edge as usize) {
            let core = Rect { x, y, w: edge.min(width - x), h: edge.min(height - y) };
            let (x0, y0) = (x.saturating_sub(margin), y.saturating_sub(margin));
            let (x1, y1) = ((x + core.w + margin).min(width), (y + core.h + margin).min(height));
            tiles.push(Tile { core, render: Rect { x: x0, y: y0, w: x1 - x0, h: y1 - y0 } });
        }
    }
    Ok(tiles)
}

/// The scene's depth range seen from `camera`: the nearest and farthest view depth (distance
/// along the view direction from the eye) of the eight corners of `bounds`, the near end at
/// least 0. `None` without bounds.
pub fn scene_depth_range(camera: &crate::Camera, bounds: Option<(glam::Vec3, glam::Vec3)>) -> Option<(f32, f32)> {
    let (lo, hi) = bounds?;
    let w = camera.forward();
    let (mut near, mut far) = (f32::INFINITY, f32::NEG_INFINITY);
    for i in 0..8 {
        let c = glam::Vec3::new(if i & 1 == 0 { lo.x } else { hi.x }, if i & 2 == 0 { lo.y } else { hi.y }, if i & 4 == 0 { lo.z } else { hi.z });
        let d = (c - camera.eye).dot(w);
        near = near.min(d);
        far = far.max(d);
    }
    let near = near.max(0.0);
    Some((near, far.max(near + 1e-6)))
}

/// The depth-cue blend weight toward the background at view depth `z`, for a scene spanning
/// `near..far`: 0 before `start`, 1 past `end` (fractions of the scene depth), linear between.
/// The shader (`shaders/post_figure.wgsl`) computes the same.
pub fn depth_cue_weight(z: f32, near: f32, far: f32, start: f32, end: f32) -> f32 {
    let f = (z - near) / (far - near);
    ((f - start) / (end - start)).clamp(0.0, 1.0)
}

/// Box-filters a `w x h` block of premultiplied RGBA (rows top to bottom) by `n`: each output
/// pixel is the mean of an `n x n` block (w and h multiples of n).
pub fn box_filter(src: &[[f32; 4]], w: u32, h: u32, n: u32) -> Vec<[f32; 4]> {
    if n == 1 {
        return src.to_vec();
    }
    let (ow, oh) = (w / n, h / n);
    let inv = 1.0 / (n * n) as f32;
    let mut out = vec![[0.0f32; 4]; (ow * oh) as usize];
    for oy in 0..oh {
        for ox in 0..ow {
            let mut s = [0.0f32; 4];
            for dy in 0..n {
                let row = ((oy * n + dy) * w + ox * n) as usize;
                for p in &src[row..row + n as usize] {
                    for c in 0..4 {
                        s[c] += p[c];
                    }
                }
            }
            out[(oy * ow + ox) as usize] = s.map(|v| v * inv);
        }
    }
    out
}

/// Premultiplied RGBA to 16-bit straight alpha (colour divided by alpha; 0 where alpha rounds
/// to 0 in 16 bits), each channel clamped to 0..1 and rounded.
pub fn straight_rgba16(premultiplied: &[[f32; 4]]) -> Vec<u16> {
    let q = |x: f32| (x.clamp(0.0, 1.0) * 65535.0).round() as u16;
    premultiplied
        .iter()
        .flat_map(|&[r, g, b, a]| {
            let a16 = q(a);
            if a16 == 0 {
                return [0, 0, 0, 0];
            }
            let a = a.clamp(0.0, 1.0);
            [q(r / a), q(g / a), q(b / a), a16]
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    const LIMITS: TargetLimits = TargetLimits { max_texture_2d: 1000, max_binding: 128 << 20 };

    #[test]
    fn tiles_cover_the_image_once() {
        let tiles = plan_tiles(2500, 1200, 0, 3, 2, &LIMITS).unwrap();
        let mut hits = vec![0u8; 2500 * 1200];
        for t in &tiles {
            assert!(LIMITS.fits(t.render.w, t.render.h));
            assert!(t.render.x <= t.core.x && t.render.x + t.render.w >= t.core.x + t.core.w);
            for y in t.core.y..t.core.y + t.core.h {
                for x in t.core.x..t.core.x + t.core.w {
                    hits[(y * 2500 + x) as usize] += 1;
                }
            }
        }
        assert!(hits.iter().all(|&h| h == 1));
        // 994 / 2 * 2 = 994 edge: 3 columns, 2 rows.
        assert_eq!(tiles.len(), 6);
        assert_eq!(tiles[1].render, Rect { x: 991, y: 0, w: 1000, h: 997 });
    }

    #[test]
    fn bad_tiles_are_refused() {
        assert!(matches!(plan_tiles(100, 100, 999, 1, 1, &LIMITS), Err(FigureError::TileTooLarge { .. })));
        assert!(matches!(plan_tiles(100, 100, 33, 0, 2, &LIMITS), Err(FigureError::TileMultiple { .. })));
        assert!(matches!(plan_tiles(0, 100, 0, 0, 1, &LIMITS), Err(FigureError::ImageSize { .. })));
        assert_eq!(plan_tiles(800, 600, 0, 2, 1, &LIMITS).unwrap().len(), 1);
    }

    #[test]
    fn box_filter_means() {
        let src = vec![[1.0, 0.0, 0.0, 1.0], [0.0, 0.0, 0.0, 0.0], [0.0, 1.0, 0.0, 1.0], [0.0, 0.0, 1.0, 1.0]];
        assert_eq!(box_filter(&src, 2, 2, 2), vec![[0.25, 0.25, 0.25, 0.75]]);
    }

    #[test]
    fn settings_are_checked() {
        assert!(FigureSettings::default().validate().is_ok());
        assert!(FigureSettings::default().is_plain());
        let bad = FigureSettings { supersample: 0, ..Default::default() };
        assert_eq!(bad.validate(), Err(FigureError::Supersample(0)));
        let bad = FigureSettings { depth_cue: true, depth_cue_start: 0.8, depth_cue_end: 0.2, ..Default::default() };
        assert!(matches!(bad.validate(), Err(FigureError::DepthCueOrder { .. })));
        assert!(!FigureSettings { outline_width: 2, ..Default::default() }.is_plain());
        assert_eq!(depth_cue_weight(7.5, 5.0, 10.0, 0.25, 0.75), 0.5);
    }
}
