//! `vrt movie` and the figure flags of `vrt render` from the command line: bad settings get
//! clear errors (0 frames, an unknown codec or container, keyframes out of order, a tile above
//! the adapter's limit, ffmpeg missing), and a PNG sequence and a figure PNG are written.

use clap::Parser;

fn vrt(args: &[&str]) -> anyhow::Result<()> {
    let mut all = vec!["vrt"];
    all.extend_from_slice(args);
    vrt::cli::run(vrt::cli::Cli::try_parse_from(all)?)
}

fn err(args: &[&str]) -> String {
    format!("{:#}", vrt(args).expect_err("an error"))
}

#[test]
fn bad_movie_settings_are_refused_with_what_is_wrong() {
    let dir = std::env::temp_dir().join(format!("vrt-movie-cli-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let out = dir.join("frames");
    let o = out.to_str().unwrap();
    let e = err(&["movie", "--frames", "0", "-o", o]);
    assert!(e.contains("at least one frame"), "{e}");
    let avi = dir.join("m.avi");
    let e = err(&["movie", "--frames", "3", "-o", avi.to_str().unwrap()]);
    assert!(e.contains("unknown movie container .avi"), "{e}");
    let e = err(&["movie", "--frames", "3", "--codec", "mpeg9", "-o", dir.join("m.mp4").to_str().unwrap()]);
    assert!(e.contains("unknown codec \"mpeg9\""), "{e}");
    // Keyframes out of order in a scene file: named with the file.
    let scene = dir.join("bad.toml");
    std::fs::write(&scene, "[movie]\npath = \"still\"\n[[movie.keyframes]]\nframe = 4\nopacity = 1\n[[movie.keyframes]]\nframe = 2\nopacity = 0.5\n").unwrap();
    let e = err(&["movie", scene.to_str().unwrap(), "-o", o]);
    assert!(e.contains("bad.toml") && e.contains("out of order"), "{e}");
    let e = err(&["movie", "--frames", "2", "--tile", "1000000", "--width", "16", "--height", "16", "-o", o]);
    assert!(e.contains("tile size 1000000") && e.contains("limit"), "{e}");
    // No ffmpeg: the message says what to install. (VRT_FFMPEG unset, PATH without ffmpeg.)
    if vrt::gpu::movie::find_ffmpeg().is_none() {
        let e = err(&["movie", "--frames", "2", "-o", dir.join("m.mp4").to_str().unwrap()]);
        assert!(e.contains("apt-get install ffmpeg"), "{e}");
    }
    std::fs::remove_dir_all(&dir).ok();
}

#[test]
fn a_png_sequence_and_a_figure_png_are_written() {
    let dir = std::env::temp_dir().join(format!("vrt-movie-cli-ok-{}", std::process::id()));
    std::fs::remove_dir_all(&dir).ok();
    let out = dir.join("frames");
    vrt(&["movie", "--frames", "3", "--width", "24", "--height", "16", "--path", "rock", "-o", out.to_str().unwrap()]).unwrap();
    for i in 0..3 {
        let f = vrt::gpu::movie::frame_path(&out, i);
        assert_eq!(image::open(&f).unwrap().into_rgba8().dimensions(), (24, 16), "{}", f.display());
    }
    let e = err(&["movie", "--frames", "3", "--width", "24", "--height", "16", "-o", out.to_str().unwrap()]);
    assert!(e.contains("--resume"), "{e}");
    vrt(&["movie", "--frames", "3", "--width", "24", "--height", "16", "--resume", "-o", out.to_str().unwrap()]).unwrap();
    let png = dir.join("fig.png");
    vrt(&["render", "--width", "24", "--height", "16", "--outline-width", "1", "--transparent", "--png16", "-o", png.to_str().unwrap()]).unwrap();
    let img = image::open(&png).unwrap();
    assert_eq!(img.color(), image::ColorType::Rgba16);
    assert_eq!(img.into_rgba16().get_pixel(0, 0).0[3], 0, "a transparent corner");
    std::fs::remove_dir_all(&dir).ok();
}
