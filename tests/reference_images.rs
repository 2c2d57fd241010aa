//! Images against checked-in references, with a stated metric and threshold per test.
//!
//! Metric: per-pixel absolute difference of 8-bit RGB. A test passes when the mean difference is
//! at most `mean_max` (in 1/255 units) and at most `outlier_frac` of the pixels differ by more than
//! 16/255 in some channel. On failure `target/reference-out/NAME-actual.png` and
//! `NAME-difference.png` are written. A missing reference FAILS; regenerate on purpose with
//! `VRT_UPDATE_REFERENCE=1 cargo test --release --test reference_images` and look at the images.

mod common;

use std::path::PathBuf;

use common::*;

fn reference_dir() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("tests/reference")
}

fn compare(name: &str, w: u32, h: u32, actual: Vec<u8>, mean_max: f64, outlier_frac: f64) {
    let path = reference_dir().join(format!("{name}.png"));
    if std::env::var_os("VRT_UPDATE_REFERENCE").is_some() {
        vrt::save_png(&path, w, h, actual).unwrap();
        eprintln!("updated {}", path.display());
        return;
    }
    let reference = image::open(&path)
        .unwrap_or_else(|e| panic!("reference {} is missing or unreadable ({e}); regenerate with VRT_UPDATE_REFERENCE=1 (see the module doc)", path.display()))
        .to_rgba8();
    assert_eq!((reference.width(), reference.height()), (w, h), "reference size");
    let mut sum = 0f64;
    let mut outliers = 0usize;
    let mut diff = vec![0u8; actual.len()];
    for (i, (a, b)) in actual.chunks(4).zip(reference.as_raw().chunks(4)).enumerate() {
        let d = (0..3).map(|k| (a[k] as i32 - b[k] as i32).unsigned_abs()).max().unwrap();
        sum += (0..3).map(|k| (a[k] as i32 - b[k] as i32).abs() as f64).sum::<f64>() / 3.0;
        outliers += usize::from(d > 16);
        let v = (d * 8).min(255) as u8;
        diff[i * 4..i * 4 + 4].copy_from_slice(&[v, v, v, 255]);
    }
    let n = (w * h) as f64;
    let mean = sum / n;
    let frac = outliers as f64 / n;
    if mean > mean_max || frac > outlier_frac {
        let out = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("target/reference-out");
        std::fs::create_dir_all(&out).unwrap();
        vrt::save_png(&out.join(format!("{name}-actual.png")), w, h, actual).unwrap();
        vrt::save_png(&out.join(format!("{name}-difference.png")), w, h, diff).unwrap();
        panic!(
            "{name}: mean difference {mean:.3}/255 (max {mean_max}), {:.3}% pixels over 16/255 (max {:.3}%); see {}",
            frac * 100.0,
            outlier_frac * 100.0,
            out.display()
        );
    }
}

#[test]
fn default_scene_matches_reference() {
    let r = shared_renderer();
    let g = gpu();
    let mut s = vrt::default_scene();
    s.settings.width = 160;
    s.settings.height = 120;
    let p = r.prepare(&s).unwrap();
    let mut t = r.create_target(160, 120).unwrap();
    r.render(&p, &mut t, &s.camera, &s.settings).unwrap();
    let px = t.read_rgba8(&g.device, &g.queue).unwrap();
    compare("default_scene_160x120", 160, 120, px, 1.0, 0.005);
}
