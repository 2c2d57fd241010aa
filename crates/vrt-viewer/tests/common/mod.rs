//! Helpers of the Xvfb tests: run the viewer in scripted mode and read its screenshots.
#![allow(dead_code)]

use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

use glam::Vec3;

/// The whole run takes about 30 s with lavapipe on an idle 2-core machine; busy machines are
/// several times slower.
// 600 s: on lavapipe the first isosurface frame of betaGal compiles the iso megakernel variant
// (about 200 s of one core cold) while eframe also draws on llvmpipe; the framing test's viewer
// did not finish that frame within the earlier 240 s in a cold rehearsal (2026-12-21).
pub const TIMEOUT: Duration = Duration::from_secs(600);

pub struct Image {
    pub w: u32,
    pub h: u32,
    pub px: Vec<[u8; 4]>,
}

impl Image {
    pub fn load(p: &Path) -> Image {
        let img = image::open(p).unwrap_or_else(|e| panic!("cannot read {}: {e}", p.display())).to_rgba8();
        let (w, h) = img.dimensions();
        Image { w, h, px: img.pixels().map(|p| p.0).collect() }
    }
    pub fn at(&self, x: u32, y: u32) -> [u8; 4] {
        self.px[(y * self.w + x) as usize]
    }
    /// Mean RGB over a square window around (x, y).
    pub fn mean(&self, x: f32, y: f32, r: i32) -> [f32; 3] {
        let (mut s, mut n) = ([0f32; 3], 0f32);
        for dy in -r..=r {
            for dx in -r..=r {
                let (px, py) = (x.round() as i32 + dx, y.round() as i32 + dy);
                if px >= 0 && py >= 0 && (px as u32) < self.w && (py as u32) < self.h {
                    let c = self.at(px as u32, py as u32);
                    for k in 0..3 {
                        s[k] += c[k] as f32;
                    }
                    n += 1.0;
                }
            }
        }
        s.map(|v| v / n.max(1.0))
    }
}

pub fn dist(a: [f32; 3], b: [f32; 3]) -> f32 {
    (0..3).map(|k| (a[k] - b[k]).abs()).sum::<f32>() / 3.0
}

/// Mean absolute difference of the RGB channels (0..255).
pub fn mean_abs_diff(a: &Image, b: &Image) -> f64 {
    assert_eq!((a.w, a.h), (b.w, b.h), "screenshots differ in size");
    let s: u64 = a.px.iter().zip(&b.px).map(|(p, q)| (0..3).map(|k| (p[k] as i32 - q[k] as i32).unsigned_abs() as u64).sum::<u64>()).sum();
    s as f64 / (a.px.len() as f64 * 3.0)
}

/// Pixel position of a world point for the camera (same ray basis as the renderer).
pub fn project(cam: &vrt_core::Camera, p: Vec3, w: u32, h: u32) -> (f32, f32) {
    let b = cam.basis(w as f32 / h as f32);
    let d = p - b.eye;
    let t = d.dot(b.w);
    assert!(t > 0.0, "point behind the camera");
    let sx = d.dot(b.u) / (t * b.u.length_squared());
    let sy = d.dot(b.v) / (t * b.v.length_squared());
    ((sx + 1.0) * 0.5 * w as f32 - 0.5, (1.0 - sy) * 0.5 * h as f32 - 0.5)
}

/// Screen-space box of world bounds.
pub fn project_box(cam: &vrt_core::Camera, lo: Vec3, hi: Vec3, w: u32, h: u32) -> (f32, f32, f32, f32) {
    let mut r = (f32::MAX, f32::MAX, f32::MIN, f32::MIN);
    for i in 0..8 {
        let c = Vec3::new(if i & 1 == 0 { lo.x } else { hi.x }, if i & 2 == 0 { lo.y } else { hi.y }, if i & 4 == 0 { lo.z } else { hi.z });
        let (x, y) = project(cam, c, w, h);
        r = (r.0.min(x), r.1.min(y), r.2.max(x), r.3.max(y));
    }
    r
}

/// A fresh output folder for one test (tests run in parallel in one process).
pub fn out_dir(test: &str) -> PathBuf {
    let d = PathBuf::from(env!("CARGO_TARGET_TMPDIR")).join(format!("vrt-viewer-xvfb-{}-{test}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

/// The viewer runs one at a time (one window on the Xvfb display at a time; also less load on a
/// software rasteriser). While the default-scene test's wheel step failed (picture unchanged),
/// runs were side by side; the cause was not pinned down, see the viewer's commit log.
pub static SERIAL: std::sync::Mutex<()> = std::sync::Mutex::new(());

/// Skips (with a note on stderr) when there is no X display.
pub fn have_display(test: &str) -> bool {
    if std::env::var_os("DISPLAY").is_none_or(|d| d.is_empty()) {
        let _ = std::io::Write::write_all(
            &mut std::io::stderr(),
            format!("SKIPPED {test}: DISPLAY is unset (run it under `xvfb-run -a cargo test -p vrt-viewer`)\n").as_bytes(),
        );
        return false;
    }
    true
}

/// Runs the viewer with `args` to completion (it must exit by itself); returns its log, after
/// asserting a zero exit status.
pub fn run_viewer(dir: &Path, name: &str, args: &[&str]) -> String {
    let log_path = dir.join(format!("{name}.log"));
    let log = std::fs::File::create(&log_path).unwrap();
    let mut cmd = Command::new(env!("CARGO_BIN_EXE_vrt-viewer"));
    cmd.args(args).stdin(Stdio::null()).stdout(log.try_clone().unwrap()).stderr(log);
    if std::env::var_os("XDG_RUNTIME_DIR").is_none() {
        let xdg = dir.join("xdg");
        std::fs::create_dir_all(&xdg).unwrap();
        cmd.env("XDG_RUNTIME_DIR", &xdg);
    }
    let t0 = Instant::now();
    let mut child = cmd.spawn().expect("start vrt-viewer");
    let status = loop {
        if let Some(s) = child.try_wait().unwrap() {
            break s;
        }
        if t0.elapsed() > TIMEOUT {
            let _ = child.kill();
            let _ = child.wait();
            panic!("vrt-viewer ({name}) did not exit within {TIMEOUT:?}; log:\n{}", std::fs::read_to_string(&log_path).unwrap_or_default());
        }
        std::thread::sleep(Duration::from_millis(100));
    };
    let text = std::fs::read_to_string(&log_path).unwrap_or_default();
    eprintln!("vrt-viewer ({name}) exited with {status} after {:.1} s; log:\n{text}", t0.elapsed().as_secs_f64());
    assert!(status.success(), "vrt-viewer ({name}) failed ({status}); log:\n{text}");
    text
}

pub fn data(name: &str) -> String {
    format!("{}/../../tests/data/{name}", env!("CARGO_MANIFEST_DIR"))
}

/// Share of pixels that differ from the background colour `bg` (0..255 RGB) by more than 8.
pub fn foreground_share(im: &Image, bg: [f32; 3]) -> f64 {
    let n = im.px.iter().filter(|p| dist([p[0] as f32, p[1] as f32, p[2] as f32], bg) > 8.0).count();
    n as f64 / im.px.len() as f64
}

/// Bounding box (x0, y0, x1, y1) of the pixels that differ from the background.
pub fn foreground_box(im: &Image, bg: [f32; 3]) -> Option<(u32, u32, u32, u32)> {
    let mut r: Option<(u32, u32, u32, u32)> = None;
    for y in 0..im.h {
        for x in 0..im.w {
            let p = im.at(x, y);
            if dist([p[0] as f32, p[1] as f32, p[2] as f32], bg) > 8.0 {
                r = Some(match r {
                    None => (x, y, x, y),
                    Some((a, b, c, d)) => (a.min(x), b.min(y), c.max(x), d.max(y)),
                });
            }
        }
    }
    r
}

pub fn background() -> [f32; 3] {
    let bg = vrt_core::RenderSettings::default().background.map(|x| x * 255.0);
    [bg[0], bg[1], bg[2]]
}
