//! The benchmark's configurations: named standard scenes and effect settings, each with its
//! typed run options.

use glam::{Mat4, Vec3};
use vrt_core::{Camera, ControlPoint, Light, Material, RenderSettings, Scene, TransferFunction};

use super::BenchArgs;

pub(super) struct Config {
    pub name: String,
    pub scene: Scene,
    pub run: RunOptions,
}

/// How a configuration runs besides its scene (typed, not read from its name).
#[derive(Clone, Copy, Debug, Default)]
pub(super) struct RunOptions {
    /// Self-shadowing by a shadow ray per sample (`ShadowMode::Rays`, the reference), at a
    /// quarter of the pixels asked for.
    pub shadow_rays: bool,
    /// Every volume bricked (64³, sparse residency).
    pub bricked: bool,
    /// Keeps its own skipping walk (`--skip-walk` does not apply).
    pub own_skip_walk: bool,
}

impl Config {
    pub fn new(name: String, scene: Scene) -> Self {
        Self { name, scene, run: RunOptions::default() }
    }
}

/// A variant of the big synthetic volume's scene.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum BigVariant {
    Plain,
    /// The haze transfer function (a faint envelope, a dense core).
    Haze,
    /// Early ray termination off: rays march until they leave the volume.
    NoTermination,
    /// The cell-by-cell skipping walk.
    CellWalk,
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
pub(super) fn atoms_transfer() -> TransferFunction {
    TransferFunction::new(vec![
        ControlPoint { value: 0.0, rgba: [0.0, 0.0, 0.0, 0.0], albedo: None },
        ControlPoint { value: 0.25, rgba: [0.3, 0.5, 1.0, 0.0], albedo: None },
        ControlPoint { value: 0.5, rgba: [0.9, 0.7, 0.4, 0.25], albedo: None },
        ControlPoint { value: 1.2, rgba: [1.0, 0.9, 0.8, 0.9], albedo: None },
    ])
}

/// A faint haze over most of the value range and a dense core only above 0.8: the kind of
/// transfer function (a translucent envelope around the high density) the adaptive step is for.
fn haze_transfer() -> TransferFunction {
    TransferFunction::new(vec![
        ControlPoint { value: 0.0, rgba: [0.0, 0.0, 0.0, 0.0], albedo: None },
        ControlPoint { value: 0.05, rgba: [0.3, 0.5, 1.0, 0.01], albedo: None },
        ControlPoint { value: 0.6, rgba: [0.4, 0.6, 1.0, 0.02], albedo: None },
        ControlPoint { value: 0.8, rgba: [0.9, 0.7, 0.4, 0.4], albedo: None },
        ControlPoint { value: 1.2, rgba: [1.0, 0.9, 0.8, 0.9], albedo: None },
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
        let m = vrt_core::synthetic::torus(
            0.55,
            0.12,
            su,
            sv,
            Material { diffuse: [0.3, 0.8, 0.4], specular: [0.3; 3], shininess: 30.0, opacity: 0.6, ..Default::default() },
        );
        s.add_mesh(m, Mat4::from_rotation_x(0.5));
    }
    s.lights.push(Light::default_key());
    s.camera = Camera::look_at(Vec3::new(0.4, 0.6, 3.2), Vec3::ZERO, Vec3::Y, 40.0);
    s
}

pub(super) fn standard_configs(a: &BenchArgs) -> Vec<Config> {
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
                out.push(Config::new(format!("thesis_{scene}_{e}_{w}x{h}"), s));
            }
        }
    }
    let n = if a.quick { 32 } else { a.big };
    let (w, h) = if a.quick { (64, 48) } else { (1920, 1080) };
    use BigVariant::*;
    for (mesh, e, ess, adaptive, variant, label) in [
        (false, "none", true, true, Plain, "volume"),
        (false, "none", true, false, Plain, "volume_fixedstep"),
        (false, "none", true, true, Haze, "volume_haze"),
        (false, "none", true, false, Haze, "volume_haze_fixedstep"),
        (false, "none", false, false, Plain, "volume_noskip"),
        (false, "none", true, true, NoTermination, "volume_noterm"),
        (false, "none", true, true, CellWalk, "volume_cellwalk"),
        (false, "all", true, true, Plain, "volume_ao"),
        (true, "all_but_ao", true, true, Plain, "volume_mesh"),
        (true, "all", true, true, Plain, "volume_mesh_ao"),
    ] {
        let mut s = big_scene(n, mesh, a.quick);
        s.settings.width = w;
        s.settings.height = h;
        effects(&mut s.settings, e);
        s.settings.empty_space_skipping = ess;
        if !adaptive {
            s.settings.adaptive_step = 0.0;
        }
        let mut run = RunOptions::default();
        match variant {
            Plain => {}
            Haze => s.volume_instances[0].transfer = haze_transfer(),
            // Early ray termination off: rays march until they leave the volume.
            NoTermination => s.settings.early_termination = 1.0,
            CellWalk => {
                // The cell-by-cell skipping walk, compared with big{n}_volume's distance walk.
                s.settings.skip_walk = vrt_core::SkipWalk::Cells;
                run.own_skip_walk = true;
            }
        }
        out.push(Config { name: format!("big{n}_{label}_{w}x{h}"), scene: s, run });
    }
    // Pre-integrated transfer functions (docs/rendering-model.md, "Pre-integrated transfer functions"): the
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
        out.push(Config::new(format!("big{n}_{label}_{w}x{h}"), s));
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
    out.push(Config::new(format!("big{n}_volume_lit_{w}x{h}"), variant("none", &|d| d.lit = true)));
    // Coloured by a second volume (here itself, through the rainbow map): one more texture read
    // per sample.
    out.push(Config::new(format!("big{n}_volume_colored_{w}x{h}"), variant("none", &|d| d.color_by = Some(vrt_core::ColorByVolume::new(0)))));
    // Self-shadowed DVR: the light atlas (rebuilt when the light moves; its build time is
    // reported), and the per-sample shadow-ray reference at a quarter of the pixels (halved in
    // `run`, after the size flags: a shadow ray per sample is that slow).
    let s = variant("none", &|d| d.shadows = true);
    out.push(Config::new(format!("big{n}_volume_shadows_{w}x{h}"), s.clone()));
    out.push(Config { name: format!("big{n}_volume_shadow_rays_{w}x{h}"), scene: s, run: RunOptions { shadow_rays: true, ..Default::default() } });
    // Isosurface at half an atom's peak (opaque, DVR off), with shadow rays (through the
    // isosurface: it shadows itself).
    out.push(Config::new(format!("big{n}_iso_shadows_{w}x{h}"), variant("shadows", &|d| *d = vrt_core::VolumeDisplay::isosurfaces(&[0.5]))));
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
        out.push(Config::new(format!("{label}_{w}x{h}"), s));
    }
    path_configs(&mut out, n, (w, h), bucky, a.quick);
    out
}

/// The path integrator's rows: the big synthetic as a scattering medium (albedo 0.8, up to 4
/// bounces; a frame is one sample per pixel, so samples per pixel per second = 1000 / ms and
/// paths per second = width x height x that), denoised at 1 spp, and the thesis scene (bucky
/// ball and cow) under a constant environment light at 1024x768, one sample per pixel per frame.
fn path_configs(out: &mut Vec<Config>, n: u32, (w, h): (u32, u32), bucky: u32, quick: bool) {
    let path = |s: &mut RenderSettings| {
        s.integrator = vrt_core::Integrator::Path;
        s.path.spp = vrt_core::path_settings::MAX_SPP;
        s.path.samples_per_frame = 1;
        s.path.max_bounces = 4;
        s.path.albedo = 0.8;
    };
    let mut s = big_scene(n, false, quick);
    s.settings.width = w;
    s.settings.height = h;
    path(&mut s.settings);
    out.push(Config::new(format!("big{n}_path_scatter_{w}x{h}"), s.clone()));
    s.settings.path.denoise = true;
    out.push(Config::new(format!("big{n}_path_denoised_1spp_{w}x{h}"), s));
    let (tw, th) = if quick { (64, 48) } else { (1024, 768) };
    let mut s = vrt_core::default_scene::thesis_scene(bucky, 1, 1);
    s.settings.width = tw;
    s.settings.height = th;
    path(&mut s.settings);
    s.environment = Some(vrt_core::Environment::Constant { color: [0.8, 0.85, 0.9], intensity: 1.0 });
    out.push(Config::new(format!("thesis_small_path_{tw}x{th}"), s));
}

/// The large u8 maps (issue 13), built only when `--scene` names them (a 2048³ map is 8 GiB
/// of host memory): `big{n}u8_volume` dense where the adapter's 3D textures allow, and
/// `_bricked` in 64³ bricks (sparse residency) for n = 1024 and 2048; `big4096u8_sparse`
/// bricked and sparse (dense it would be 64 GiB). The atoms transfer function at the u8 scale.
pub(super) fn large_configs(filter: &str, quick: bool) -> Vec<Config> {
    let (w, h) = if quick { (64, 48) } else { (1920, 1080) };
    // (name, bricked)
    let names = |n: u32| -> Vec<(String, bool)> {
        if n == 4096 {
            vec![(format!("big{n}u8_sparse_{w}x{h}"), true)]
        } else {
            vec![(format!("big{n}u8_volume_{w}x{h}"), false), (format!("big{n}u8_volume_bricked_{w}x{h}"), true)]
        }
    };
    let mut out = Vec::new();
    for n in [1024u32, 2048, 4096] {
        let wanted: Vec<(String, bool)> = names(n).into_iter().filter(|(name, _)| name.contains(filter)).collect();
        if wanted.is_empty() || !filter.contains("u8") {
            continue;
        }
        let v = vrt_core::synthetic::gaussian_atoms_u8(if quick { 64 } else { n }, 4000, 7);
        let tf = TransferFunction::new(atoms_transfer().points.iter().map(|p| ControlPoint { value: p.value * 200.0, rgba: p.rgba, albedo: None }).collect());
        for (name, bricked) in wanted {
            let mut s = Scene::default();
            s.add_volume(v.clone(), Mat4::from_scale(Vec3::splat(2.0)), tf.clone());
            s.lights.push(Light::default_key());
            s.camera = Camera::look_at(Vec3::new(0.4, 0.6, 3.2), Vec3::ZERO, Vec3::Y, 40.0);
            s.settings.width = w;
            s.settings.height = h;
            effects(&mut s.settings, "none");
            out.push(Config { name, scene: s, run: RunOptions { bricked, ..Default::default() } });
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
