//! Issue 32 end to end: the coincident-stack molecule renders within 10 s (lavapipe), flags
//! that would do nothing are refused, a clamped `--color-by` says so, and `--downsample` picks
//! the first picture on the data as drawn.

mod common;

use std::path::{Path, PathBuf};
use std::process::Command;
use std::time::Instant;

use clap::Parser;
use common::*;
use glam::{Mat4, Vec3};
use vrt::{Camera, Scene};

fn dir() -> PathBuf {
    let d = std::env::temp_dir().join(format!("vrt-robust-cli-{}", std::process::id()));
    std::fs::create_dir_all(&d).unwrap();
    d
}

fn pdb_atom(serial: usize, p: Vec3) -> String {
    format!("ATOM  {:>5}  C   ALA A{:>4}    {:8.3}{:8.3}{:8.3}  1.00  0.00           C\n", serial % 100_000, 1 + serial % 9999, p.x, p.y, p.z)
}

fn stacks_pdb() -> PathBuf {
    let mut text = String::new();
    for s in 0..33 {
        for k in 0..366 {
            text.push_str(&pdb_atom(s * 366 + k + 1, Vec3::new(1.5 * s as f32, 0.0, 0.0)));
        }
    }
    let p = dir().join("stacks.pdb");
    std::fs::write(&p, text).unwrap();
    p
}

fn run_cli(args: &[&str]) -> anyhow::Result<()> {
    let mut all = vec!["vrt", "render"];
    all.extend_from_slice(args);
    vrt::cli::run(vrt::cli::Cli::try_parse_from(all)?)
}

/// The `vrt` binary's stderr and exit status.
fn vrt_stderr(args: &[&str]) -> (bool, String) {
    let out = Command::new(env!("CARGO_BIN_EXE_vrt")).arg("render").args(args).output().expect("runs vrt");
    (out.status.success(), String::from_utf8_lossy(&out.stderr).into_owned())
}

/// 33 stacks of 366 coincident atoms 1.5 Å apart (4.4 M bonds and a BVH build past 10 minutes
/// before): read, prepared and rendered at 64x48 within 10 s on lavapipe, pipelines compiled
/// beforehand; the picture shows the molecule (more than 2% of the pixels differ from the
/// background: the row of stacks is about 3 pixels high across the image).
#[test]
fn coincident_stack_molecule_renders_within_ten_seconds() {
    let r = shared_renderer();
    let mut warm = Scene::default();
    warm.settings.width = 16;
    warm.settings.height = 16;
    warm.add_molecule(vrt::Molecule::from_atoms("one", vec![vrt::molecule::Atom::new(Vec3::ZERO, vrt::molecule::Element::C)], vec![]), Mat4::IDENTITY, vec![]);
    warm.fit_camera();
    render_color(r, &warm);

    let path = stacks_pdb();
    let t = Instant::now();
    let m = vrt::molecule::load_molecule(&path).unwrap();
    let mut s = Scene::default();
    s.settings.width = 64;
    s.settings.height = 48;
    s.lights.push(vrt::Light::default_key());
    let mut rep = vrt::Representation::new(vrt::molecule::Style::BallAndStick);
    rep.selection = vrt::molecule::Selection::parse("all").unwrap();
    // Balls and sticks a few pixels wide at this size (the stacks span 48 Å).
    (rep.atom_scale, rep.bond_radius) = (0.6, 0.4);
    s.add_molecule(m, Mat4::IDENTITY, vec![rep]);
    s.camera = Camera::look_at(Vec3::new(24.0, 0.0, 35.0), Vec3::new(24.0, 0.0, 0.0), Vec3::Y, 50.0);
    let img = render_color(r, &s);
    let took = t.elapsed();
    assert!(took.as_secs_f64() < 10.0, "read, prepare and render took {took:?}");
    let bg = s.settings.background;
    let drawn = img.iter().filter(|p| (0..3).any(|k| (p[k] - bg[k]).abs() > 0.02)).count();
    eprintln!("33 stacks of 366 atoms: read, prepared and rendered at 64x48 in {took:?}; {drawn} of {} pixels drawn", img.len());
    assert!(drawn * 50 > img.len(), "{drawn} of {} pixels show the molecule", img.len());
}

/// Volume flags with no volume and molecule flags with no molecule are refused, naming the
/// flags, before a GPU is opened.
#[test]
fn flags_that_do_nothing_are_refused() {
    let d = dir();
    let pdb = d.join("one.pdb");
    std::fs::write(&pdb, pdb_atom(1, Vec3::ZERO)).unwrap();
    let p = pdb.to_str().unwrap();
    let e = format!("{:#}", run_cli(&[p, "--iso", "0.5", "--downsample", "2"]).expect_err("no volume"));
    assert!(e.contains("--iso, --downsample do nothing: the scene has no volume"), "{e}");
    let scene = d.join("s.toml");
    std::fs::write(&scene, "[[molecules]]\nfile = \"one.pdb\"\n").unwrap();
    let e = format!("{:#}", run_cli(&[scene.to_str().unwrap(), "--style", "licorice"]).expect_err("scene file"));
    assert!(e.contains("--style apply to molecule files given on the command line"), "{e}");
    let raw = d.join("v.raw");
    std::fs::write(&raw, [0u8; 8]).unwrap();
    let e = format!("{:#}", run_cli(&[raw.to_str().unwrap(), "--raw-dims", "2x2x2", "--selection", "protein"]).expect_err("no molecule"));
    assert!(e.contains("--selection do nothing: the scene has no molecule"), "{e}");
}

/// `--color-by 7,-1,0` is clamped with a warning on stderr (the run then stops at `--iso`
/// without a volume, before any GPU work).
#[test]
fn clamped_color_by_is_warned() {
    let pdb = dir().join("two.pdb");
    std::fs::write(&pdb, pdb_atom(1, Vec3::ZERO) + &pdb_atom(2, Vec3::new(1.5, 0.0, 0.0))).unwrap();
    let (ok, err) = vrt_stderr(&[pdb.to_str().unwrap(), "--color-by", "7,-1,0", "--iso", "1"]);
    assert!(!ok, "{err}");
    assert!(err.contains("warning: --color-by 7,-1,0: components outside [0, 1] clamped to 1,0,0"), "{err}");
}

/// A small sparse map downsampled by 2: the first picture is chosen again on the downsampled
/// data (said on stderr) and the picture is not blank. Before: the level of the full-resolution
/// map, above every downsampled value, and a blank picture.
#[test]
fn downsample_picks_the_first_picture_on_the_data_as_drawn() {
    let d = dir();
    let n = 32usize;
    let mut v = vec![0u8; n * n * n];
    // A few bright 1-voxel points: averaging 2^3 blocks divides them by 8.
    for (x, y, z) in [(8, 8, 8), (9, 8, 8), (20, 20, 20), (16, 10, 22), (11, 21, 9)] {
        v[(z * n + y) * n + x] = 255;
    }
    let raw = d.join("sparse.raw");
    std::fs::write(&raw, &v).unwrap();
    let png = d.join("sparse.png");
    let (ok, err) =
        vrt_stderr(&[raw.to_str().unwrap(), "--raw-dims", "32x32x32", "--downsample", "2", "--width", "48", "--height", "48", "-o", png.to_str().unwrap()]);
    assert!(ok, "{err}");
    assert!(err.contains("as drawn:"), "the first picture is chosen again: {err}");
    let img = image::open(Path::new(&png)).unwrap().to_rgba8();
    let bg = img.get_pixel(0, 0).0;
    let drawn = img.pixels().filter(|p| (0..3).any(|k| (p.0[k] as i32 - bg[k] as i32).abs() > 4)).count();
    assert!(drawn > 0, "the downsampled map shows something");
}
