//! The path tracer's scene inputs on the CPU: environment maps (.hdr loading, bad files and
//! keys named in errors), the `[environment]` table, area lights and PBR material keys in
//! scene files (defaults keep old files, round trips keep new ones, bad values are named).

use std::path::{Path, PathBuf};

use glam::Vec3;
use vrt_core::environment::{EnvironmentMap, EnvironmentSampler};
use vrt_core::scene_file::{load_scene_str, scene_to_string};
use vrt_core::{Environment, Light, Material};

fn tmp(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("vrt-env-test-{}", std::process::id()));
    std::fs::create_dir_all(&d).unwrap();
    d.join(name)
}

fn write_hdr(path: &Path, w: usize, h: usize, f: impl Fn(usize, usize) -> [f32; 3]) {
    let px: Vec<image::Rgb<f32>> = (0..h).flat_map(|y| (0..w).map(move |x| (x, y))).map(|(x, y)| image::Rgb(f(x, y))).collect();
    let file = std::fs::File::create(path).unwrap();
    image::codecs::hdr::HdrEncoder::new(std::io::BufWriter::new(file)).encode(&px, w, h).unwrap();
}

#[test]
fn an_hdr_file_loads_with_its_radiance() {
    let p = tmp("ramp.hdr");
    let f = |x: usize, y: usize| [0.01 + x as f32 * 3.0, 0.5 + y as f32, 100.0];
    write_hdr(&p, 8, 4, f);
    let m = EnvironmentMap::load(&p).unwrap();
    assert_eq!((m.width, m.height), (8, 4));
    for y in 0..4 {
        for x in 0..8 {
            let (got, want) = (m.texels[y * 8 + x], f(x, y));
            for c in 0..3 {
                // RGBE keeps 8 bits of mantissa per channel relative to the largest: 1% of it.
                let tol = 0.01 * want.iter().cloned().fold(0.0, f32::max);
                assert!((got[c] - want[c]).abs() <= tol, "texel ({x}, {y}) channel {c}: {} vs {}", got[c], want[c]);
            }
        }
    }
    // Through the scene file, relative to the file, and resolved for rendering.
    let text = "[environment]\ntype = \"map\"\npath = \"ramp.hdr\"\nintensity = 2.0\nrotation_deg = 90\n";
    let s = load_scene_str(text, p.parent().unwrap(), Path::new("env.toml")).unwrap();
    assert_eq!(s.environment, Some(Environment::Map { path: p.clone(), intensity: 2.0, rotation_deg: 90.0 }));
    assert!(s.environment.as_ref().unwrap().resolve().is_ok());
}

#[test]
fn bad_environment_files_and_keys_are_named() {
    let err = |r: Result<EnvironmentMap, vrt_core::EnvironmentError>| r.expect_err("must fail").to_string();
    // A PNG, whatever its extension says.
    let png = tmp("not_hdr.hdr");
    image::RgbImage::from_pixel(2, 2, image::Rgb([1, 2, 3])).save_with_format(&png, image::ImageFormat::Png).unwrap();
    let e = err(EnvironmentMap::load(&png));
    assert!(e.contains("not_hdr.hdr") && e.contains("Png") && e.contains("not a Radiance .hdr"), "{e}");
    let e = err(EnvironmentMap::load(Path::new("sky.png")));
    assert!(e.contains("sky.png") && e.contains("must be a Radiance .hdr"), "{e}");
    // Truncated: a header and half the pixels.
    let good = tmp("full.hdr");
    write_hdr(&good, 16, 8, |x, y| [x as f32, y as f32, 1.0]);
    let bytes = std::fs::read(&good).unwrap();
    let cut = tmp("truncated.hdr");
    std::fs::write(&cut, &bytes[..bytes.len() / 2]).unwrap();
    let e = err(EnvironmentMap::load(&cut));
    assert!(e.contains("truncated.hdr") && e.contains("cannot decode"), "{e}");
    let e = err(EnvironmentMap::load(&tmp("missing.hdr")));
    assert!(e.contains("missing.hdr") && e.contains("cannot read"), "{e}");
    // A NaN or negative texel (RGBE cannot hold one; maps built from texels can).
    let e = err(EnvironmentMap::from_texels(Path::new("made.hdr"), 2, 1, vec![[1.0; 3], [0.0, f32::NAN, 0.0]]));
    assert!(e.contains("made.hdr") && e.contains("texel (1, 0)") && e.contains("NaN"), "{e}");
    let e = err(EnvironmentMap::from_texels(Path::new("made.hdr"), 1, 2, vec![[1.0; 3], [0.0, -1.0, 0.0]]));
    assert!(e.contains("texel (0, 1)"), "{e}");
    // Keys, through the scene file: negative intensity, bad colour, unknown key.
    let load = |t: &str| load_scene_str(t, Path::new("."), Path::new("bad.toml")).expect_err("must fail").to_string();
    let e = load("[environment]\ntype = \"constant\"\ncolor = [1, 1, 1]\nintensity = -1\n");
    assert!(e.contains("environment.intensity -1"), "{e}");
    let e = load("[environment]\ntype = \"constant\"\ncolor = [1, -0.5, 1]\n");
    assert!(e.contains("environment.color"), "{e}");
    let e = load("[environment]\ntype = \"map\"\npath = \"a.hdr\"\nintensty = 2\n");
    assert!(e.contains("intensty"), "{e}");
    // The CLI's form.
    assert_eq!(Environment::parse_arg("0.5, 0.6,0.7").unwrap(), Environment::Constant { color: [0.5, 0.6, 0.7], intensity: 1.0 });
    assert!(matches!(Environment::parse_arg("sky.hdr").unwrap(), Environment::Map { .. }));
    assert!(Environment::parse_arg("1,-1,1").unwrap_err().to_string().contains("environment.color"));
}

#[test]
fn environment_sampler_cdfs_are_normalised_and_follow_the_weights() {
    let map = EnvironmentMap::from_texels(Path::new("t"), 4, 3, (0..12).map(|k| [k as f32, 1.0, 0.0]).collect()).unwrap();
    let s = EnvironmentSampler::new(map, 1.0, 0.0);
    assert_eq!((s.marginal[0], s.marginal[3]), (0.0, 1.0));
    for j in 0..3 {
        let row = &s.conditional[j * 5..j * 5 + 5];
        assert_eq!((row[0], row[4]), (0.0, 1.0));
        assert!(row.windows(2).all(|w| w[1] >= w[0]));
    }
    // Row probabilities: the rows' luminance sums times sin(theta) of their centres.
    let w: Vec<f64> = (0..3)
        .map(|j| {
            let lum: f64 = (0..4).map(|i| vrt_core::environment::luminance([(j * 4 + i) as f32, 1.0, 0.0]) as f64).sum();
            lum * (std::f64::consts::PI * (j as f64 + 0.5) / 3.0).sin()
        })
        .collect();
    let total: f64 = w.iter().sum();
    for (j, wj) in w.iter().enumerate() {
        let p = (s.marginal[j + 1] - s.marginal[j]) as f64;
        assert!((p - wj / total).abs() < 1e-6, "row {j}: {p} vs {}", wj / total);
    }
    // A black map still samples (by solid angle), with a finite pdf.
    let black = EnvironmentSampler::new(EnvironmentMap::from_texels(Path::new("b"), 2, 2, vec![[0.0; 3]; 4]).unwrap(), 1.0, 0.0);
    let smp = black.sample([0.3, 0.6]);
    assert!(smp.pdf.is_finite() && smp.pdf > 0.0 && smp.radiance == [0.0; 3]);
}

#[test]
fn area_lights_and_pbr_materials_in_scene_files() {
    let text = r#"
[[lights]]
type = "sphere"
position = [1.0, 2.0, 3.0]
radius = 0.5
color = [1.0, 0.9, 0.8]
intensity = 4.0

[[lights]]
type = "rect"
corner = [0.0, 2.0, 0.0]
edge_u = [1.0, 0.0, 0.0]
edge_v = [0.0, 0.0, 2.0]
color = [1.0, 1.0, 1.0]
intensity = 3.0

[environment]
type = "constant"
color = [0.2, 0.3, 0.4]

[[meshes]]
builtin = "spot"
material = { diffuse = [0.8, 0.3, 0.2], roughness = 0.2, metalness = 1.0 }

[[meshes]]
builtin = "spot"
material = { diffuse = [0.9, 0.9, 0.9], opacity = 0.4, ior = 1.33, thin = false, transmission = 0.9 }

[[meshes]]
builtin = "spot"
material = { diffuse = [0.5, 0.5, 0.5], shininess = 32, opacity = 0.75 }
"#;
    let s = load_scene_str(text, Path::new("."), Path::new("pt.toml")).unwrap();
    assert!(matches!(s.lights[0], Light::Sphere { radius, .. } if radius == 0.5));
    assert!(matches!(s.lights[1], Light::Rect { .. }));
    assert_eq!(s.environment, Some(Environment::Constant { color: [0.2, 0.3, 0.4], intensity: 1.0 }));
    let mat = |k: usize| s.meshes[k].materials[0];
    let m = |k: usize| s.mesh_instances.iter().find(|mi| mi.mesh == k).and_then(|mi| mi.material_override).unwrap_or_else(|| mat(k));
    let (metal, glass, old) = (m(0).pbr(), m(1).pbr(), m(2).pbr());
    assert_eq!((metal.roughness, metal.metalness, metal.transmission, metal.thin), (0.2, 1.0, 0.0, true));
    assert_eq!((glass.ior, glass.transmission, glass.thin), (1.33, 0.9, false));
    // Defaults from the Phong keys: roughness sqrt(sqrt(2 / (32 + 2))), transmission 1 - opacity.
    assert!((old.roughness - (2.0f32 / 34.0).sqrt().sqrt()).abs() < 1e-6 && (old.transmission - 0.25).abs() < 1e-6);
    assert_eq!((old.ior, old.metalness, old.thin), (1.5, 0.0, true));
    // The round trip keeps everything; an old material writes no new keys.
    let text2 = scene_to_string(&s, Path::new("."), Path::new("pt.toml")).unwrap();
    let s2 = load_scene_str(&text2, Path::new("."), Path::new("pt2.toml")).unwrap();
    assert_eq!(s2.lights, s.lights);
    assert_eq!(s2.environment, s.environment);
    assert_eq!(
        (0..3).map(|k| s2.mesh_instances[k].material_override.unwrap_or(s2.meshes[s2.mesh_instances[k].mesh].materials[0])).collect::<Vec<_>>(),
        (0..3).map(|k| s.mesh_instances[k].material_override.unwrap_or(s.meshes[s.mesh_instances[k].mesh].materials[0])).collect::<Vec<_>>()
    );
    let old_only = toml::to_string(&Material { diffuse: [0.5; 3], ..Default::default() }).unwrap();
    for key in ["roughness", "metalness", "ior", "transmission", "thin"] {
        assert!(!old_only.contains(key), "a default material writes {key}: {old_only}");
    }
}

#[test]
fn bad_lights_and_materials_are_named() {
    let load = |t: &str| load_scene_str(t, Path::new("."), Path::new("bad.toml")).expect_err("must fail").to_string();
    let e = load("[[lights]]\ntype = \"sphere\"\nposition = [0, 0, 0]\nradius = 1\ncolor = [1, 1, 1]\nintensity = -2\n");
    assert!(e.contains("light 0") && e.contains("intensity -2") && e.contains("negative power"), "{e}");
    let e = load("[[lights]]\ntype = \"point\"\nposition = [0, 0, 0]\ncolor = [1, 1, 1]\nintensity = -1\n");
    assert!(e.contains("negative power"), "{e}");
    let e = load("[[lights]]\ntype = \"sphere\"\nposition = [0, 0, 0]\nradius = 0\ncolor = [1, 1, 1]\nintensity = 1\n");
    assert!(e.contains("radius 0"), "{e}");
    let e = load("[[lights]]\ntype = \"rect\"\ncorner = [0, 0, 0]\nedge_u = [1, 0, 0]\nedge_v = [2, 0, 0]\ncolor = [1, 1, 1]\nintensity = 1\n");
    assert!(e.contains("span no area"), "{e}");
    for (key, value, range) in [("roughness", "1.5", "[0, 1]"), ("metalness", "-0.1", "[0, 1]"), ("transmission", "2", "[0, 1]"), ("ior", "0.5", "[1, 4]")] {
        let e = load(&format!("[[meshes]]\nbuiltin = \"spot\"\nmaterial = {{ diffuse = [1, 1, 1], {key} = {value} }}\n"));
        assert!(e.contains(&format!("material {key} {}", value.parse::<f32>().unwrap())) && e.contains(range), "{key}: {e}");
    }
}

#[test]
fn area_lights_light_the_direct_integrator_as_points_of_the_same_power() {
    let pi = std::f32::consts::PI;
    let s = Light::Sphere { position: Vec3::new(1.0, 2.0, 3.0), radius: 0.5, color: [1.0, 0.5, 0.25], intensity: 2.0 };
    // A sphere of radiance L: power L pi 4 pi r^2, point intensity pi r^2 L.
    let p = s.power().unwrap();
    assert!((p[0] - 2.0 * 4.0 * pi * pi * 0.25).abs() < 1e-4);
    let i = s.point_equivalent();
    assert!((i[0] - pi * 0.25 * 2.0).abs() < 1e-5 && (i[2] - pi * 0.25 * 0.5).abs() < 1e-5);
    assert_eq!(s.centre(), Some(Vec3::new(1.0, 2.0, 3.0)));
    let r = Light::Rect { corner: Vec3::ZERO, edge_u: Vec3::new(2.0, 0.0, 0.0), edge_v: Vec3::new(0.0, 0.0, 3.0), color: [1.0; 3], intensity: 1.0 };
    // One-sided rectangle: power pi L A = 6 pi; point intensity 6 pi / 4 pi = 1.5.
    assert!((r.point_equivalent()[0] - 1.5).abs() < 1e-5);
    assert_eq!(r.centre(), Some(Vec3::new(1.0, 0.0, 1.5)));
    // Point and directional lights keep their colour times intensity.
    let pt = Light::Point { position: Vec3::ZERO, color: [0.5; 3], intensity: 3.0 };
    assert_eq!(pt.point_equivalent(), [1.5; 3]);
}
