//! `vrt render TOPOLOGY --trajectory FILE --frame N --periodic-box` (issue 26): the picture of
//! frame N of a DCD equals, pixel for pixel, the picture of a GRO file holding frame N's
//! coordinates (same box); a frame out of range and a trajectory of another atom count are
//! refused naming the files. lavapipe, 64x48.

use std::path::PathBuf;

use clap::Parser;
use glam::Vec3;
use vrt::molecule::trajectory::{dcd, Frame, PeriodicBox};

fn dir() -> PathBuf {
    let d = std::env::temp_dir().join(format!("vrt-trajectory-cli-{}", std::process::id()));
    std::fs::create_dir_all(&d).unwrap();
    d
}

fn position(i: usize, f: usize) -> Vec3 {
    let t = i as f32 * 0.5;
    Vec3::new(6.0 * t.cos() + 12.0 + 2.0 * f as f32, 6.0 * t.sin() + 12.0, 1.2 * i as f32)
}

/// A GRO file of 12 atoms (a chain of `C` atoms of residue `UNK`) at frame `f`'s positions.
fn gro(path: &PathBuf, f: usize) {
    let mut s = String::from("chain\n   12\n");
    for i in 0..12 {
        let p = position(i, f) / 10.0;
        s += &format!("{:5}{:<5}{:>5}{:5}{:8.3}{:8.3}{:8.3}\n", i + 1, "UNK", "C", i + 1, p.x, p.y, p.z);
    }
    s += "   3.00000   3.00000   4.00000\n";
    std::fs::write(path, s).unwrap();
}

fn render(args: &[&str]) -> anyhow::Result<()> {
    let mut all = vec!["vrt", "render", "--width", "64", "--height", "48"];
    all.extend_from_slice(args);
    vrt::cli::run(vrt::cli::Cli::try_parse_from(all)?)
}

#[test]
fn frame_n_of_a_trajectory_renders_as_a_file_of_frame_n() {
    let d = dir();
    let (top, frame2, traj) = (d.join("top.gro"), d.join("frame2.gro"), d.join("traj.dcd"));
    gro(&top, 0);
    gro(&frame2, 2);
    // The DCD stores what the GRO files store (3-decimal nm), so both pictures see equal atoms.
    let frames: Vec<Frame> = (0..3)
        .map(|f| Frame {
            positions: (0..12).map(|i| ((position(i, f) / 10.0 * 1000.0).round() / 1000.0) * 10.0).collect(),
            periodic_box: Some(PeriodicBox::orthorhombic(Vec3::new(30.0, 30.0, 40.0))),
            time_ps: None,
        })
        .collect();
    dcd::write_dcd(&traj, &frames, false, true).unwrap();
    let (a, b) = (d.join("a.png"), d.join("b.png"));
    let s = |p: &PathBuf| p.to_str().unwrap().to_string();
    render(&[&s(&top), "--trajectory", &s(&traj), "--frame", "2", "--periodic-box", "--style", "space-filling", "-o", &s(&a)]).unwrap();
    render(&[&s(&frame2), "--periodic-box", "--style", "space-filling", "-o", &s(&b)]).unwrap();
    let (ia, ib) = (image::open(&a).unwrap().to_rgba8(), image::open(&b).unwrap().to_rgba8());
    let differ = ia.pixels().zip(ib.pixels()).filter(|(p, q)| p.0.iter().zip(q.0).any(|(x, y)| x.abs_diff(y) > 1)).count();
    assert_eq!(differ, 0, "{differ} pixels differ by more than 1/255");
    let bg = ia.get_pixel(0, 0).0;
    let drawn = ia.pixels().filter(|p| p.0 != bg).count();
    assert!(drawn > 64 * 48 / 50, "the molecule and box cover {drawn} pixels");
    // Frame 0 (the topology) is another picture.
    render(&[&s(&top), "--periodic-box", "--style", "space-filling", "-o", &s(&b)]).unwrap();
    let i0 = image::open(&b).unwrap().to_rgba8();
    assert!(ia.pixels().zip(i0.pixels()).filter(|(p, q)| p.0 != q.0).count() > 20, "frame 2 differs from frame 0");

    let e = render(&[&s(&top), "--trajectory", &s(&traj), "--frame", "3", "-o", &s(&a)]).unwrap_err().to_string();
    assert!(e.contains("traj.dcd") && e.contains("frame 3") && e.contains("out of range"), "{e}");
    let small = d.join("small.gro");
    std::fs::write(&small, "x\n    1\n    1UNK      C    1   0.100   0.100   0.100\n   1 1 1\n").unwrap();
    let e = render(&[&s(&small), "--trajectory", &s(&traj), "-o", &s(&a)]).unwrap_err().to_string();
    assert!(e.contains("traj.dcd") && e.contains("small.gro") && e.contains("12") && e.contains("1"), "{e}");
}
