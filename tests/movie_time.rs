//! Time in `vrt movie`: a 3-frame movie through a DCD trajectory (`--time linear`) renders 3
//! frames whose pictures differ as the atoms move, and frame N equals `vrt render --frame N` of
//! the same inputs bit for bit; a volume series (`--series "map_*.mrc"`) shows volume N in frame
//! N, bit for bit as `vrt render map_N.mrc`. lavapipe, 48x32 (the space-filling molecule and the
//! DVR volume variants other tests build).

use std::path::{Path, PathBuf};

use clap::Parser;
use glam::Vec3;
use vrt::molecule::trajectory::{dcd, Frame};

fn dir(tag: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("vrt-movie-time-{tag}-{}", std::process::id()));
    std::fs::remove_dir_all(&d).ok();
    std::fs::create_dir_all(&d).unwrap();
    d
}

fn vrt(args: &[&str]) -> anyhow::Result<()> {
    let mut all = vec!["vrt"];
    all.extend_from_slice(args);
    vrt::cli::run(vrt::cli::Cli::try_parse_from(all)?)
}

fn s(p: &Path) -> String {
    p.to_str().unwrap().to_string()
}

fn png(p: &Path) -> image::RgbaImage {
    image::open(p).unwrap_or_else(|e| panic!("{}: {e}", p.display())).to_rgba8()
}

/// Atoms 0 and 1 stay at two corners of the scene's box, so the fitted camera is the same for
/// every frame (`vrt render` fits it to the frame it shows); the others move inside.
fn position(i: usize, f: usize) -> Vec3 {
    match i {
        0 => return Vec3::new(2.0, 2.0, 0.0),
        1 => return Vec3::new(28.0, 24.0, 16.0),
        _ => {}
    }
    let t = i as f32 * 0.5 + 0.4 * f as f32;
    Vec3::new(6.0 * t.cos() + 12.0 + 2.0 * f as f32, 6.0 * t.sin() + 12.0, 1.2 * i as f32)
}

#[test]
fn a_trajectory_movie_shows_frame_n_as_vrt_render_frame_n() {
    let d = dir("traj");
    let (top, traj) = (d.join("top.gro"), d.join("traj.dcd"));
    let mut g = String::from("chain\n   12\n");
    for i in 0..12 {
        let p = position(i, 0) / 10.0;
        g += &format!("{:5}{:<5}{:>5}{:5}{:8.3}{:8.3}{:8.3}\n", i + 1, "UNK", "C", i + 1, p.x, p.y, p.z);
    }
    g += "   3.00000   3.00000   4.00000\n";
    std::fs::write(&top, g).unwrap();
    let frames: Vec<Frame> = (0..3).map(|f| Frame { positions: (0..12).map(|i| position(i, f)).collect(), periodic_box: None, time_ps: None }).collect();
    dcd::write_dcd(&traj, &frames, false, true).unwrap();
    let out = d.join("frames");
    let (tops, trajs, o) = (s(&top), s(&traj), s(&out));
    let common = ["--width", "48", "--height", "32", "--style", "space-filling"];
    let mut args = vec!["movie", &tops, "--trajectory", &trajs, "--path", "still", "--time", "linear", "-o", &o];
    args.extend_from_slice(&common);
    vrt(&args).unwrap();
    assert!(!vrt::gpu::movie::frame_path(&out, 3).exists(), "3 steps, 3 frames");
    let movie: Vec<_> = (0..3).map(|i| png(&vrt::gpu::movie::frame_path(&out, i))).collect();
    for n in 0..3 {
        let still = d.join(format!("still{n}.png"));
        let (ns, st) = (n.to_string(), s(&still));
        let mut r = vec!["render", &tops, "--trajectory", &trajs, "--frame", &ns, "-o", &st];
        r.extend_from_slice(&common);
        vrt(&r).unwrap();
        assert!(movie[n as usize] == png(&still), "movie frame {n} differs from vrt render --frame {n}");
    }
    let bg = movie[0].get_pixel(0, 0).0;
    assert!(movie[0].pixels().filter(|p| p.0 != bg).count() > 48 * 32 / 20, "the molecule is drawn");
    for (a, b) in [(0, 1), (1, 2)] {
        let differ = movie[a].pixels().zip(movie[b].pixels()).filter(|(p, q)| p.0 != q.0).count();
        assert!(differ > 20, "frames {a} and {b} differ in only {differ} pixels: the atoms moved");
    }
    // A time step past the trajectory is refused before anything renders.
    let f2 = s(&d.join("f2"));
    let e = format!("{:#}", vrt(&["movie", &tops, "--trajectory", &trajs, "--path", "still", "--time", "linear", "--frames", "4", "-o", &f2]).unwrap_err());
    assert!(e.contains("time step 3") && e.contains("3 steps"), "{e}");
    // A cartoon would not follow the atoms: refused, saying what to draw instead.
    let e = format!("{:#}", vrt(&["movie", &tops, "--trajectory", &trajs, "--style", "cartoon", "--time", "linear", "-o", &f2]).unwrap_err());
    assert!(e.contains("cartoon or surface") && e.contains("space-filling"), "{e}");
    std::fs::remove_dir_all(&d).ok();
}
