//! `vrt render` flags for reading maps: the isosurface mesh style, the zone around atoms
//! (`vrt_core::zone`) and planes drawn in 3D (`vrt_core::planes`). Applied after the volume
//! flags, to every volume of the scene.

use anyhow::{anyhow, bail, Context, Result};
use clap::Args;
use vrt_core::planes::{PlaneColor, PlaneSpec, Planes};
use vrt_core::{IsoStyle, Scene};

#[derive(Args, Debug, Clone, Default)]
pub struct MapArgs {
    /// Isosurface style: solid, or mesh (lines where the surface crosses the voxel grid planes).
    #[arg(long, value_name = "solid|mesh")]
    pub iso_style: Option<String>,
    /// Width of the mesh style's lines, in pixels (default 1.5).
    #[arg(long, value_name = "PX")]
    pub line_width: Option<f32>,
    /// Show every volume only within D (world units, Å) of the atoms of the first molecule that
    /// SELECTION matches (default all), e.g. `--zone 3` or `--zone "2.5:chain A"`.
    #[arg(long, value_name = "D[:SELECTION]")]
    pub zone: Option<String>,
    /// Planes through every volume, drawn in 3D with the other objects: any of the grid axes
    /// x, y, z (e.g. `--planes xyz` for orthoplanes).
    #[arg(long, value_name = "AXES")]
    pub planes: Option<String>,
    /// An arbitrary plane through every volume: px,py,pz,nx,ny,nz (a world point and normal);
    /// may be repeated.
    #[arg(long, value_name = "PX,PY,PZ,NX,NY,NZ")]
    pub plane: Vec<String>,
    /// Where the axis planes lie, in voxel index coordinates (default: the grid's centre).
    #[arg(long, value_name = "X,Y,Z")]
    pub plane_position: Option<String>,
    /// Plane colours: a colour map (grey (default), rainbow, viridis, blue-white-red) or
    /// `transfer` (the transfer function's colours).
    #[arg(long, value_name = "MAP")]
    pub plane_colors: Option<String>,
    /// Value range shown by the planes' colour map: lo,hi (default: the volume's min and max).
    #[arg(long, value_name = "LO,HI")]
    pub plane_range: Option<String>,
    /// Thick slab: N samples one voxel apart along each plane's normal.
    #[arg(long, value_name = "N")]
    pub slab: Option<u32>,
    /// How a slab's samples combine: max (default) or mean.
    #[arg(long, value_name = "max|mean")]
    pub slab_mode: Option<String>,
    /// Planes' opacity (default 1).
    #[arg(long, value_name = "A")]
    pub plane_opacity: Option<f32>,
    /// Draw only the planes: no DVR and no isosurfaces.
    #[arg(long)]
    pub planes_only: bool,
}

fn numbers(flag: &str, text: &str, n: usize) -> Result<Vec<f32>> {
    let v: Vec<f32> = text
        .split(',')
        .map(|x| x.trim().parse::<f32>())
        .collect::<Result<_, _>>()
        .with_context(|| format!("--{flag} {text:?}: expected comma-separated numbers"))?;
    if v.len() != n {
        bail!("--{flag} {text:?}: expected {n} comma-separated numbers");
    }
    Ok(v)
}

impl MapArgs {
    fn has_planes(&self) -> bool {
        self.planes.is_some() || !self.plane.is_empty()
    }

    /// The planes the flags ask for, if any.
    pub fn planes_spec(&self) -> Result<Option<Planes>> {
        if !self.has_planes() {
            for (set, name) in [
                (self.plane_position.is_some(), "--plane-position"),
                (self.plane_colors.is_some(), "--plane-colors"),
                (self.plane_range.is_some(), "--plane-range"),
                (self.slab.is_some(), "--slab"),
                (self.slab_mode.is_some(), "--slab-mode"),
                (self.plane_opacity.is_some(), "--plane-opacity"),
                (self.planes_only, "--planes-only"),
            ] {
                if set {
                    bail!("{name} applies to planes: add --planes AXES or --plane PX,PY,PZ,NX,NY,NZ");
                }
            }
            return Ok(None);
        }
        let mut p = Planes::axes(self.planes.as_deref().unwrap_or(""));
        for t in &self.plane {
            let c = numbers("plane", t, 6)?;
            p.planes.push(PlaneSpec { point: [c[0], c[1], c[2]], normal: [c[3], c[4], c[5]] });
        }
        if let Some(t) = &self.plane_position {
            let c = numbers("plane-position", t, 3)?;
            p.position = Some([c[0], c[1], c[2]]);
        }
        match self.plane_colors.as_deref() {
            None => {}
            Some(t) if t.eq_ignore_ascii_case("transfer") => p.color = PlaneColor::Transfer,
            Some(t) => p.colormap = t.parse::<vrt_core::ColorMap>().map_err(|e| anyhow!("--plane-colors: {e}"))?,
        }
        if let Some(t) = &self.plane_range {
            let c = numbers("plane-range", t, 2)?;
            p.range = Some([c[0], c[1]]);
        }
        if let Some(n) = self.slab {
            p.slab = n;
        }
        if let Some(m) = &self.slab_mode {
            p.slab_mode = vrt_core::planes::parse_slab_mode(m).map_err(|e| anyhow!("--slab-mode: {e}"))?;
        }
        if let Some(a) = self.plane_opacity {
            p.opacity = a;
        }
        p.validate().map_err(|e| anyhow!("{e}"))?;
        Ok(Some(p))
    }

    /// Applies the flags to every volume (zone first, then the style, then the planes).
    pub fn apply(&self, scene: &mut Scene) -> Result<()> {
        if let Some(t) = &self.zone {
            let z = vrt_core::zone::Zone::parse(t).map_err(|e| anyhow!("--zone {t:?}: {e}"))?;
            if scene.molecules.is_empty() {
                bail!("--zone {t:?}: the scene has no molecule whose atoms would define the zone (give a PDB or mmCIF file too)");
            }
            for i in 0..scene.volumes.len() {
                vrt_core::zone::apply(scene, i, &z).map_err(|e| anyhow!("--zone: volume {i} ({}): {e}", scene.volumes[i].name))?;
            }
        }
        let style = self.iso_style.as_deref().map(IsoStyle::parse).transpose().map_err(|e| anyhow!("--iso-style: {e}"))?;
        if let Some(w) = self.line_width {
            if !(w.is_finite() && w > 0.0 && w <= vrt_core::iso_style::MAX_LINE_WIDTH) {
                bail!("--line-width {w}: must be in (0, {}] pixels", vrt_core::iso_style::MAX_LINE_WIDTH);
            }
        }
        for vi in &mut scene.volume_instances {
            for s in &mut vi.display.isosurfaces {
                if let Some(st) = style {
                    s.style = st;
                }
                if let Some(w) = self.line_width {
                    s.line_width = w;
                }
            }
        }
        if let Some(p) = self.planes_spec()? {
            for k in 0..scene.volume_instances.len() {
                if self.planes_only {
                    let d = &mut scene.volume_instances[k].display;
                    d.dvr = false;
                    d.isosurfaces.clear();
                }
                vrt_core::planes::add(scene, k, p.clone()).map_err(|e| anyhow!("volume instance {k}: {e}"))?;
            }
        }
        Ok(())
    }
}
