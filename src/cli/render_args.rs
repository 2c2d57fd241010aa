//! The flags of `vrt render` (and, for the effects, of `vrt bench`) and how each applies to a
//! scene: image and effects, molecules, volumes.

use anyhow::{bail, Context, Result};
use clap::Args;
use std::path::PathBuf;

use vrt_core::Scene;

#[derive(Args, Debug, Clone, Default)]
pub struct EffectArgs {
    /// Image width in pixels.
    #[arg(long)]
    pub width: Option<u32>,
    /// Image height in pixels.
    #[arg(long)]
    pub height: Option<u32>,
    /// March step as a fraction of a voxel.
    #[arg(long)]
    pub step: Option<f32>,
    /// Turn triangle shadow rays on or off.
    #[arg(long)]
    pub shadows: Option<bool>,
    /// Volumes cast shadows on surfaces (shadow rays march them) or not.
    #[arg(long)]
    pub volume_shadows: Option<bool>,
    /// Honour material opacity (translucent triangles) or draw every triangle opaque.
    #[arg(long)]
    pub transparency: Option<bool>,
    /// Ambient occlusion on or off.
    #[arg(long)]
    pub ao: Option<bool>,
    /// AO directions.
    #[arg(long)]
    pub ao_directions: Option<u32>,
    /// AO march steps per direction.
    #[arg(long)]
    pub ao_steps: Option<u32>,
    /// AO radius in voxels (volumes).
    #[arg(long)]
    pub ao_radius: Option<f32>,
    /// AO radius in world units (surfaces).
    #[arg(long)]
    pub ao_surface_radius: Option<f32>,
    /// AO strength in [0, 1].
    #[arg(long)]
    pub ao_strength: Option<f32>,
    /// Empty-space skipping on or off.
    #[arg(long)]
    pub skipping: Option<bool>,
    /// Adaptive step: largest opacity one step may composite in low-extinction macrocells
    /// (steps grow up to 8x there); 0 = off. Default 0.05. Needs skipping.
    #[arg(long, value_name = "ALPHA")]
    pub adaptive_step: Option<f32>,
    /// Pre-integrated transfer functions on or off (each step composites the integral between
    /// its two end values instead of a midpoint sample; docs/rendering-model.md). Default off.
    #[arg(long)]
    pub preintegrate: Option<bool>,
    /// Most translucent layers per ray.
    #[arg(long)]
    pub max_layers: Option<u32>,
    /// Background colour as r,g,b (0..1).
    #[arg(long, value_name = "R,G,B")]
    pub background: Option<String>,
    /// The path tracer's environment light: a Radiance .hdr or OpenEXR .exr equirectangular map, or a constant
    /// radiance r,g,b (replaces the scene file's `[environment]`; the direct integrator
    /// ignores it).
    #[arg(long, value_name = "FILE|R,G,B")]
    pub environment: Option<String>,
    /// The path tracer's flags (`--integrator path`).
    #[command(flatten)]
    pub path: PathArgs,
}

/// The path integrator's flags (`[settings.path]` in a scene file).
#[derive(Args, Debug, Clone, Default)]
pub struct PathArgs {
    /// Light transport: `direct` (emission-absorption DVR and local shading, the default) or
    /// `path` (progressive path tracing; volumes scatter).
    #[arg(long, value_name = "direct|path")]
    pub integrator: Option<String>,
    /// Path tracing: samples per pixel of the still.
    #[arg(long, value_name = "N")]
    pub spp: Option<u32>,
    /// Path tracing: most scattering events per path.
    #[arg(long, value_name = "B")]
    pub max_bounces: Option<u32>,
    /// Path tracing: seed of the random numbers (same seed and spp, same image).
    #[arg(long, value_name = "N")]
    pub seed: Option<u32>,
    /// Path tracing: single-scattering albedo of the volumes in [0, 1] (times the TF colour).
    #[arg(long, value_name = "A")]
    pub albedo: Option<f32>,
    /// Path tracing: Henyey-Greenstein asymmetry g of the volumes, |g| < 1.
    #[arg(long, value_name = "G", allow_hyphen_values = true)]
    pub anisotropy: Option<f32>,
    /// Path tracing: thin-lens radius in world units (0 = pinhole).
    #[arg(long, value_name = "R")]
    pub aperture: Option<f32>,
    /// Path tracing: distance of the plane in focus (0 = the camera target's).
    #[arg(long, value_name = "D")]
    pub focus_distance: Option<f32>,
    /// Path tracing: denoise the still.
    #[arg(long)]
    pub denoise: bool,
}

impl PathArgs {
    pub fn apply(&self, s: &mut vrt_core::RenderSettings) -> Result<()> {
        if let Some(i) = &self.integrator {
            s.integrator = vrt_core::Integrator::parse(i).with_context(|| format!("--integrator {i:?}: expected `direct` or `path`"))?;
        }
        let p = &mut s.path;
        if let Some(v) = self.spp {
            p.spp = v;
            // A still renders its samples in frames of at most 16 (progress between them).
            p.samples_per_frame = p.samples_per_frame.max(v.min(16));
        }
        if let Some(v) = self.max_bounces {
            p.max_bounces = v;
        }
        if let Some(v) = self.seed {
            p.seed = v;
        }
        if let Some(v) = self.albedo {
            p.albedo = v;
        }
        if let Some(v) = self.anisotropy {
            p.g = v;
        }
        if let Some(v) = self.aperture {
            p.aperture = v;
        }
        if let Some(v) = self.focus_distance {
            p.focus_distance = v;
        }
        if self.denoise {
            p.denoise = true;
        }
        Ok(())
    }
}

impl EffectArgs {
    /// `--environment` onto the scene (checked here: a missing file or bad colour is named).
    pub fn apply_environment(&self, scene: &mut Scene) -> Result<()> {
        if let Some(e) = &self.environment {
            let env = vrt_core::Environment::parse_arg(e).with_context(|| format!("--environment {e:?}"))?;
            if let vrt_core::Environment::Map { path, .. } = &env {
                if !path.is_file() {
                    bail!("--environment {e:?}: no such file {}", path.display());
                }
            }
            scene.environment = Some(env);
        }
        Ok(())
    }

    pub fn apply(&self, s: &mut vrt_core::RenderSettings) -> Result<()> {
        if let Some(v) = self.width {
            s.width = v;
        }
        if let Some(v) = self.height {
            s.height = v;
        }
        if let Some(v) = self.step {
            s.step_size = v;
        }
        if let Some(v) = self.shadows {
            s.shadows = v;
        }
        if let Some(v) = self.volume_shadows {
            s.volume_shadows = v;
        }
        if let Some(v) = self.transparency {
            s.transparency = v;
        }
        if let Some(v) = self.ao {
            s.ao.enabled = v;
        }
        if let Some(v) = self.ao_directions {
            s.ao.directions = v;
        }
        if let Some(v) = self.ao_steps {
            s.ao.steps = v;
        }
        if let Some(v) = self.ao_radius {
            s.ao.radius_voxels = v;
        }
        if let Some(v) = self.ao_surface_radius {
            s.ao.surface_radius = v;
        }
        if let Some(v) = self.ao_strength {
            s.ao.strength = v;
        }
        if let Some(v) = self.skipping {
            s.empty_space_skipping = v;
        }
        if let Some(v) = self.adaptive_step {
            s.adaptive_step = v;
        }
        if let Some(v) = self.preintegrate {
            s.preintegrate = v;
        }
        if let Some(v) = self.max_layers {
            s.max_layers = v;
        }
        if let Some(b) = &self.background {
            let c: Vec<f32> =
                b.split(',').map(|x| x.trim().parse::<f32>()).collect::<Result<_, _>>().with_context(|| format!("--background {b:?}: expected r,g,b"))?;
            if c.len() != 3 {
                bail!("--background {b:?}: expected three numbers r,g,b");
            }
            s.background = [c[0], c[1], c[2], 1.0];
        }
        self.path.apply(s)?;
        s.validate().map_err(|e| anyhow::anyhow!("{e}"))?;
        Ok(())
    }
}

/// How molecule files given on the command line are shown.
#[derive(Args, Debug, Clone, Default)]
pub struct MoleculeArgs {
    /// Molecule style: space-filling, ball-and-stick, licorice or cartoon. Without style,
    /// colour and selection flags, the first picture: cartoon by chain, ligands ball-and-stick.
    #[arg(long, value_name = "STYLE")]
    pub style: Option<String>,
    /// Molecule colours: element (default), chain, residue, b-factor, secondary-structure, rainbow, or r,g,b.
    #[arg(long, value_name = "SCHEME")]
    pub color_by: Option<String>,
    /// Which atoms to draw, e.g. "not water" (default), "protein", "chain A and not hydrogen".
    #[arg(long, value_name = "SELECTION")]
    pub selection: Option<String>,
    /// Opacity of the molecule (0..1).
    #[arg(long)]
    pub molecule_opacity: Option<f32>,
    /// Model number of multi-model files (1-based; default the first).
    #[arg(long, value_name = "N")]
    pub model: Option<u32>,
    /// Build this biological assembly (e.g. 1) instead of the stored model.
    #[arg(long, value_name = "ID")]
    pub assembly: Option<String>,
    /// An MD trajectory (.xtc, .dcd) of the molecule file (its topology: .pdb, .cif, .gro).
    #[arg(long, value_name = "FILE")]
    pub trajectory: Option<std::path::PathBuf>,
    /// The frame to show (0-based; the models of a multi-model file are frames, model 1 is 0).
    #[arg(long, value_name = "N")]
    pub frame: Option<usize>,
    /// Draw the periodic box (GRO box line, XTC/DCD unit cell) as thin edges.
    #[arg(long)]
    pub periodic_box: bool,
}

impl MoleculeArgs {
    /// The representation these flags describe.
    pub fn representation(&self) -> Result<vrt_core::Representation> {
        use vrt_core::molecule::scene_entry::{ColorSpec, RepresentationSpec};
        // An r,g,b outside [0, 1] is clamped, with a word (a scene file's is refused).
        let color = self.color_by.clone().map(|c| match vrt_core::molecule::ColorBy::parse(&c) {
            Some(vrt_core::molecule::ColorBy::Uniform(rgb)) if rgb.iter().any(|v| !(0.0..=1.0).contains(v)) => {
                let k = rgb.map(|v| v.clamp(0.0, 1.0));
                eprintln!("warning: --color-by {}: components outside [0, 1] clamped to {},{},{}", vrt_core::io::quote::truncated(&c, 80), k[0], k[1], k[2]);
                ColorSpec::Rgb(k)
            }
            _ => ColorSpec::Name(c),
        });
        let spec =
            RepresentationSpec { style: self.style.clone(), color, selection: self.selection.clone(), opacity: self.molecule_opacity, ..Default::default() };
        spec.to_representation().map_err(|e| anyhow::anyhow!("molecule flags: {e}"))
    }

    /// The molecule flags that were given (by their names).
    pub fn given(&self) -> Vec<&'static str> {
        let mut v = Vec::new();
        for (set, name) in [
            (self.style.is_some(), "--style"),
            (self.color_by.is_some(), "--color-by"),
            (self.selection.is_some(), "--selection"),
            (self.molecule_opacity.is_some(), "--molecule-opacity"),
            (self.model.is_some(), "--model"),
            (self.assembly.is_some(), "--assembly"),
            (self.trajectory.is_some(), "--trajectory"),
            (self.frame.is_some(), "--frame"),
            (self.periodic_box, "--periodic-box"),
        ] {
            if set {
                v.push(name);
            }
        }
        v
    }
}

/// How the volumes are shown (every volume instance of the scene or the command line).
#[derive(Args, Debug, Clone, Default)]
pub struct VolumeArgs {
    /// Isosurfaces at these levels (data units, comma-separated, at most 8), e.g. `--iso 0.8,1.2`.
    /// Their material: colour 0.7,0.75,0.85, opacity 1, Phong specular 0.3,0.3,0.3 with
    /// shininess 32 (a scene file sets each per surface).
    #[arg(long, value_name = "LEVELS")]
    pub iso: Option<String>,
    /// Isosurface opacity (0..1; below 1 they composite with what is behind).
    #[arg(long, value_name = "A")]
    pub iso_opacity: Option<f32>,
    /// Isosurface colour as r,g,b (0..1; default 0.7,0.75,0.85).
    #[arg(long, value_name = "R,G,B")]
    pub iso_color: Option<String>,
    /// Draw the transfer function's volume (DVR) or not; `--iso` alone turns it off.
    #[arg(long)]
    pub dvr: Option<bool>,
    /// Lit DVR: gradient Blinn-Phong of the volume samples from the lights (default off).
    #[arg(long)]
    pub lit: Option<bool>,
    /// Volume self-shadowing: the volume samples are shadowed by the volumes (this one
    /// included) and surfaces between them and each light (default off).
    #[arg(long)]
    pub self_shadows: Option<bool>,
    /// How self-shadowing finds the light at each sample: light-volume (a precomputed
    /// transmittance grid, the default) or rays (a shadow ray per sample and light: the slow
    /// reference).
    #[arg(long, value_name = "MODE", default_value = "light-volume")]
    pub shadow_mode: String,
    /// Draw only this region of every volume's grid: voxel index ranges x0:x1,y0:y1,z0:z1 (end
    /// exclusive; an empty side is the grid's start or end, e.g. `:,:,100:300`), placed where it
    /// lies in the volume. For maps larger than the GPU's 3D-texture size or memory.
    #[arg(long, value_name = "X0:X1,Y0:Y1,Z0:Z1")]
    pub region: Option<String>,
    /// Average every volume over blocks of N^3 voxels (after --region): N times fewer voxels per
    /// axis, for maps larger than the GPU's 3D-texture size or memory.
    #[arg(long, value_name = "N")]
    pub downsample: Option<u32>,
    /// A clipping plane through point p with normal n (world; the normal's side is kept), as
    /// px,py,pz,nx,ny,nz; repeat for more (at most 8).
    #[arg(long, value_name = "PX,PY,PZ,NX,NY,NZ")]
    pub clip_plane: Vec<String>,
    /// Clipping box in voxel index coordinates, as i0,j0,k0,i1,j1,k1.
    #[arg(long, value_name = "I0,J0,K0,I1,J1,K1")]
    pub clip_box: Option<String>,
    /// A scene-wide clipping plane through point p with normal n (world; the normal's side is
    /// kept): clips every volume instance, and with a trailing `,surfaces` also the meshes and
    /// molecules (their inside shows through the cut; clipped parts cast no shadow). Added to the
    /// scene file's `[[clip_planes]]`; repeat for more (at most 8 in all).
    #[arg(long, value_name = "PX,PY,PZ,NX,NY,NZ[,surfaces]")]
    pub scene_clip_plane: Vec<String>,
    /// Colour every volume (DVR and isosurfaces) by this second volume, sampled at the same
    /// world point through `--color-map` (e.g. a map by its local-resolution map). The file is
    /// loaded but not drawn itself.
    #[arg(long, value_name = "FILE")]
    pub color_by_volume: Option<PathBuf>,
    /// Voxel size of the `--color-by-volume` file, replacing its header's: one number or x,y,z
    /// (e.g. 3.54 for NGL's localResolution.mrc over betaGal.mrc).
    #[arg(long, value_name = "S|X,Y,Z")]
    pub color_by_voxel_size: Option<String>,
    /// Origin (world position of voxel 0,0,0) of the `--color-by-volume` file, replacing its header's.
    #[arg(long, value_name = "X,Y,Z")]
    pub color_by_origin: Option<String>,
    /// Colour map of colouring by a volume, piecewise linear through evenly spaced knots: rainbow
    /// (default: red, yellow, green, cyan, blue, so red = low), viridis (the published map at
    /// 0, 1/8, ..., 1), grey (black to white), blue-white-red.
    #[arg(long, value_name = "NAME")]
    pub color_map: Option<String>,
    /// Value range of the colouring volume (its data units) mapped to the colour map's ends, as
    /// lo,hi (default: its minimum and maximum); values outside clamp.
    #[arg(long, value_name = "LO,HI")]
    pub color_range: Option<String>,
}

/// Parses `px,py,pz,nx,ny,nz[,surfaces]` (the `--scene-clip-plane` value).
pub fn parse_scene_clip_plane(t: &str) -> Result<vrt_core::SceneClipPlane> {
    vrt_core::SceneClipPlane::parse(t).map_err(|e| anyhow::anyhow!("--scene-clip-plane {e}"))
}

fn parse_list(flag: &str, text: &str) -> Result<Vec<f32>> {
    text.split(',').map(|x| x.trim().parse::<f32>()).collect::<Result<_, _>>().with_context(|| format!("--{flag} {text:?}: expected comma-separated numbers"))
}

impl VolumeArgs {
    /// The volume flags that were given (by their names; `--shadow-mode` has a default and is
    /// left out).
    pub fn given(&self) -> Vec<&'static str> {
        let mut v = Vec::new();
        for (set, name) in [
            (self.iso.is_some(), "--iso"),
            (self.iso_opacity.is_some(), "--iso-opacity"),
            (self.iso_color.is_some(), "--iso-color"),
            (self.dvr.is_some(), "--dvr"),
            (self.lit.is_some(), "--lit"),
            (self.self_shadows.is_some(), "--self-shadows"),
            (self.region.is_some(), "--region"),
            (self.downsample.is_some(), "--downsample"),
            (!self.clip_plane.is_empty(), "--clip-plane"),
            (self.clip_box.is_some(), "--clip-box"),
            (self.color_by_volume.is_some(), "--color-by-volume"),
            (self.color_map.is_some(), "--color-map"),
            (self.color_range.is_some(), "--color-range"),
        ] {
            if set {
                v.push(name);
            }
        }
        v
    }

    /// `--region` and `--downsample` applied to every volume of the scene (before anything is
    /// uploaded); returns whether a volume changed.
    pub fn resample(&self, scene: &mut Scene) -> Result<bool> {
        let region = self.region.as_deref().map(|t| vrt_core::Region::parse(t).map_err(|e| anyhow::anyhow!("--region {e}"))).transpose()?;
        if region.is_none() && self.downsample.is_none_or(|f| f == 1) {
            return Ok(false);
        }
        for v in &mut scene.volumes {
            if let Some(r) = region {
                *v = v.crop(r).map_err(|e| anyhow::anyhow!("--region: {e}"))?;
            }
            if let Some(f) = self.downsample {
                *v = v.downsample(f).map_err(|e| anyhow::anyhow!("--downsample {f}: {e}"))?;
            }
        }
        Ok(true)
    }

    /// The `--shadow-mode` flag.
    pub fn shadow_mode(&self) -> Result<vrt_gpu::ShadowMode> {
        match self.shadow_mode.as_str() {
            "light-volume" => Ok(vrt_gpu::ShadowMode::LightVolume),
            "rays" => Ok(vrt_gpu::ShadowMode::Rays),
            m => bail!("--shadow-mode {m:?}: expected light-volume or rays"),
        }
    }

    /// Applies the flags to every volume instance.
    pub fn apply(&self, scene: &mut Scene) -> Result<()> {
        let levels = self.iso.as_deref().map(|t| parse_list("iso", t)).transpose()?;
        let color = match &self.iso_color {
            Some(t) => {
                let c = parse_list("iso-color", t)?;
                if c.len() != 3 {
                    bail!("--iso-color {t:?}: expected three numbers r,g,b");
                }
                Some([c[0], c[1], c[2]])
            }
            None => None,
        };
        let mut planes = Vec::new();
        for t in &self.clip_plane {
            let c = parse_list("clip-plane", t)?;
            if c.len() != 6 {
                bail!("--clip-plane {t:?}: expected six numbers px,py,pz,nx,ny,nz");
            }
            planes.push(vrt_core::ClipPlane { point: [c[0], c[1], c[2]], normal: [c[3], c[4], c[5]] });
        }
        let clip_box = match &self.clip_box {
            Some(t) => {
                let c = parse_list("clip-box", t)?;
                if c.len() != 6 {
                    bail!("--clip-box {t:?}: expected six numbers i0,j0,k0,i1,j1,k1");
                }
                Some(vrt_core::ClipBox { min: [c[0], c[1], c[2]], max: [c[3], c[4], c[5]] })
            }
            None => None,
        };
        let color_map = self.color_map.as_deref().map(|m| m.parse::<vrt_core::ColorMap>().map_err(|e| anyhow::anyhow!("--color-map: {e}"))).transpose()?;
        let color_range = match &self.color_range {
            Some(t) => {
                let c = parse_list("color-range", t)?;
                if c.len() != 2 || !c.iter().all(|x| x.is_finite()) || c[0] >= c[1] {
                    bail!("--color-range {t:?}: expected two numbers lo,hi with lo < hi");
                }
                Some([c[0], c[1]])
            }
            None => None,
        };
        let color_volume = match &self.color_by_volume {
            Some(f) => {
                let mut v = vrt_core::io::load_volume(f).with_context(|| format!("--color-by-volume {}", f.display()))?;
                let size = match &self.color_by_voxel_size {
                    Some(t) => {
                        let c = parse_list("color-by-voxel-size", t)?;
                        match c.len() {
                            1 => Some(glam::Vec3::splat(c[0])),
                            3 => Some(glam::Vec3::from_slice(&c)),
                            _ => bail!("--color-by-voxel-size {t:?}: expected one number or x,y,z"),
                        }
                    }
                    None => None,
                };
                let origin = match &self.color_by_origin {
                    Some(t) => {
                        let c = parse_list("color-by-origin", t)?;
                        if c.len() != 3 {
                            bail!("--color-by-origin {t:?}: expected three numbers x,y,z");
                        }
                        Some(glam::Vec3::from_slice(&c))
                    }
                    None => None,
                };
                v.override_placement(origin, size).map_err(|e| anyhow::anyhow!("--color-by-volume {}: {e}", f.display()))?;
                scene.volumes.push(v);
                Some(scene.volumes.len() - 1)
            }
            None => {
                if self.color_by_voxel_size.is_some() || self.color_by_origin.is_some() {
                    bail!("--color-by-voxel-size and --color-by-origin need --color-by-volume FILE");
                }
                None
            }
        };
        for vi in &mut scene.volume_instances {
            if let Some(c) = color_volume {
                vi.display.color_by = Some(vrt_core::ColorByVolume::new(c));
            }
            if let Some(cb) = &mut vi.display.color_by {
                if let Some(m) = color_map {
                    cb.map = m;
                }
                if color_range.is_some() {
                    cb.range = color_range;
                }
            }
            if !planes.is_empty() {
                vi.display.clip_planes = planes.clone();
            }
            if clip_box.is_some() {
                vi.display.clip_box = clip_box;
            }
            if let Some(l) = &levels {
                vi.display.isosurfaces = l.iter().map(|&x| vrt_core::Isosurface::new(x)).collect();
                vi.display.dvr = false;
            }
            for s in &mut vi.display.isosurfaces {
                if let Some(a) = self.iso_opacity {
                    s.opacity = a;
                }
                if let Some(c) = color {
                    s.color = c;
                }
            }
            if let Some(d) = self.dvr {
                vi.display.dvr = d;
            }
            if let Some(l) = self.lit {
                vi.display.lit = l;
            }
            if let Some(sh) = self.self_shadows {
                vi.display.shadows = sh;
            }
            vi.display.validate().map_err(|e| anyhow::anyhow!("volume flags: {e}"))?;
        }
        for t in &self.scene_clip_plane {
            scene.clip_planes.push(parse_scene_clip_plane(t)?);
        }
        vrt_core::SceneClipPlane::validate_all(&scene.clip_planes).map_err(|e| anyhow::anyhow!("--scene-clip-plane: {e}"))?;
        if (color_map.is_some() || color_range.is_some()) && !scene.volume_instances.iter().any(|vi| vi.display.color_by.is_some()) {
            bail!("--color-map and --color-range need --color-by-volume FILE (or a scene file's color_by)");
        }
        Ok(())
    }
}
