//! `vrt render`'s map flags end to end: planes drawn from the command line, and bad or misplaced
//! flags refused with a message naming the flag (before any GPU work).

use std::process::Command;

fn data(name: &str) -> String {
    format!("{}/tests/data/{name}", env!("CARGO_MANIFEST_DIR"))
}

/// Success and stderr of `vrt render ARGS`.
fn vrt_render(args: &[&str]) -> (bool, String) {
    let out = Command::new(env!("CARGO_BIN_EXE_vrt")).arg("render").args(args).output().expect("runs vrt");
    (out.status.success(), String::from_utf8_lossy(&out.stderr).into_owned())
}

#[test]
fn planes_only_from_the_command_line() {
    let dir = std::env::temp_dir().join(format!("vrt_cli_maps_{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let png = dir.join("planes.png");
    let (ok, err) = vrt_render(&[
        &data("betaGal.mrc"),
        "--planes",
        "z",
        "--planes-only",
        "--plane-colors",
        "viridis",
        "--width",
        "48",
        "--height",
        "48",
        "-o",
        png.to_str().unwrap(),
    ]);
    assert!(ok, "{err}");
    let img = image::open(&png).expect("the picture").to_rgba8();
    // The plane fills most of the view (pixels other than the corner background).
    let drawn: Vec<_> = img.pixels().filter(|p| p.0[3] == 255 && p.0[..3] != img.get_pixel(0, 0).0[..3]).collect();
    assert!(drawn.len() > 48 * 48 / 10, "only {} pixels drawn", drawn.len());
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn misplaced_and_bad_map_flags_are_refused() {
    let map = data("betaGal.mrc");
    for (args, want) in [
        (vec!["--slab", "3"], "--slab applies to planes"),
        (vec!["--planes", "xq"], "axes"),
        (vec!["--planes", "z", "--slab", "0"], "slab 0"),
        (vec!["--planes", "z", "--plane-range", "5,1"], "range"),
        (vec!["--plane", "0,0,0,0,0,0"], "normal"),
        (vec!["--iso-style", "dots"], "--iso-style"),
        (vec!["--line-width", "0"], "--line-width"),
        (vec!["--zone", "3"], "no molecule"),
        (vec!["--zone=-1", &data("3pqr.pdb")], "distance"),
    ] {
        let mut all = vec![map.as_str()];
        all.extend(args.iter().copied());
        all.extend(["-o", "/dev/null"]);
        let (ok, err) = vrt_render(&all);
        assert!(!ok, "{args:?} was accepted");
        assert!(err.contains(want), "{args:?}: {err}");
    }
}
