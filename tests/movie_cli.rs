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

/// With an ffmpeg on PATH (CI installs Debian's): `vrt movie` encodes an MP4 (H.264) and a WebM
/// (VP9) with every frame, at the render size, and the MP4's first frame decodes to the PNG frame
/// it was made from within the loss of 4:2:0 H.264 at CRF 18 (mean absolute difference under 6
/// levels of 255 over RGB; a wrong frame or a colour-swapped one is off by tens).
#[test]
fn an_mp4_and_a_webm_are_encoded_with_every_frame() {
    let Some(ffmpeg) = vrt::gpu::movie::find_ffmpeg() else {
        let _ = std::io::Write::write_all(
            &mut std::io::stderr(),
            b"SKIPPED an_mp4_and_a_webm_are_encoded_with_every_frame: no ffmpeg on PATH (apt-get install ffmpeg)\n",
        );
        return;
    };
    let dir = std::env::temp_dir().join(format!("vrt-movie-cli-enc-{}", std::process::id()));
    std::fs::remove_dir_all(&dir).ok();
    std::fs::create_dir_all(&dir).unwrap();
    let probe = ffmpeg.with_file_name("ffprobe");
    for (name, codec) in [("m.mp4", "h264"), ("m.webm", "vp9")] {
        let out = dir.join(name);
        vrt(&["movie", "--frames", "5", "--width", "32", "--height", "24", "--keep-frames", "-o", out.to_str().unwrap()]).unwrap();
        let meta = std::process::Command::new(&probe)
            .args([
                "-v",
                "error",
                "-count_frames",
                "-select_streams",
                "v:0",
                "-show_entries",
                "stream=codec_name,width,height,nb_read_frames",
                "-of",
                "csv=p=0",
            ])
            .arg(&out)
            .output()
            .expect("ffprobe runs");
        let text = String::from_utf8_lossy(&meta.stdout).trim().to_string();
        assert_eq!(text, format!("{codec},32,24,5"), "{name}: ffprobe says {text:?} ({})", String::from_utf8_lossy(&meta.stderr));
    }
    // The MP4's first frame against the PNG it was encoded from.
    let first = dir.join("first.png");
    let st = std::process::Command::new(&ffmpeg)
        .args(["-y", "-loglevel", "error", "-i"])
        .arg(dir.join("m.mp4"))
        .args(["-frames:v", "1"])
        .arg(&first)
        .status()
        .unwrap();
    assert!(st.success(), "ffmpeg decodes the first frame");
    let frames = dir.join("m.mp4.frames");
    let a = image::open(vrt::gpu::movie::frame_path(&frames, 0)).unwrap().into_rgb8();
    let b = image::open(&first).unwrap().into_rgb8();
    assert_eq!(a.dimensions(), b.dimensions());
    let mad = a.as_raw().iter().zip(b.as_raw()).map(|(&x, &y)| (x as f64 - y as f64).abs()).sum::<f64>() / a.as_raw().len() as f64;
    eprintln!("first frame: mean absolute difference {mad:.2} levels");
    assert!(mad < 6.0, "the MP4's first frame differs from its PNG by {mad:.2} levels on average");
    std::fs::remove_dir_all(&dir).ok();
}
