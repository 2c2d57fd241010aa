//! The browser test's check (`cargo xtask compare RESULT.json KEY=REF.png ... [--expect-error
//! TEXT] [--native ADAPTER=MS]`): each image the test page sent (`images.KEY`: width, height,
//! RGBA8 as hex) against the native render of the same scene and camera (`vrt render ... -o
//! REF.png`, lavapipe).
//!
//! Metric and tolerance: the mean absolute difference over all pixels and channels at most
//! [`MAX_MEAN_LEVELS`] 8-bit levels, and at most [`MAX_OUTLIER_FRACTION`] of the pixels with a
//! channel more than [`OUTLIER_LEVELS`] levels off. Needed because the two are different
//! compilers and executors of the same WGSL: Chromium's Tint to SwiftShader (its own LLVM JIT,
//! 4-wide, its own texture filtering) against naga to SPIR-V to llvmpipe; float rounding
//! (fused multiply-adds, transcendental precision) moves a channel across an 8-bit rounding
//! boundary here and there. Measured (128x96, the default scene, SwiftShader in Chromium 156
//! against llvmpipe, Mesa 22.3.6): mean 0.015 levels, 626 of 12288 pixels with a channel 1
//! level off, none more than 1. The bounds sit well above that and far below what a real
//! fault makes: a wrong camera, a missing effect, a wrong level or colour moves the mean by
//! tens of levels and puts tens of percent of the pixels off by more than 4.
//!
//! `--native ADAPTER=MS` (repeatable) gives the native frame time of the same view on an adapter;
//! the page's frame time is printed as a multiple of each (a report, not a check).
//!
//! The rest of the result: `error` (the message a truncated file gave) must contain every
//! `--expect-error` text, and `kept` (the previous scene still shown after it) must be true.

use std::path::Path;

pub const MAX_MEAN_LEVELS: f64 = 0.1;
pub const OUTLIER_LEVELS: u8 = 4;
pub const MAX_OUTLIER_FRACTION: f64 = 0.005;

fn read_png(p: &Path) -> Result<(u32, u32, Vec<u8>), String> {
    let f = std::fs::File::open(p).map_err(|e| format!("{}: {e}", p.display()))?;
    let mut d = png::Decoder::new(std::io::BufReader::new(f));
    d.set_transformations(png::Transformations::EXPAND);
    let mut r = d.read_info().map_err(|e| format!("{}: {e}", p.display()))?;
    let mut buf = vec![0; r.output_buffer_size().ok_or("PNG too large")?];
    let info = r.next_frame(&mut buf).map_err(|e| format!("{}: {e}", p.display()))?;
    if info.color_type != png::ColorType::Rgba || info.bit_depth != png::BitDepth::Eight {
        return Err(format!("{}: expected 8-bit RGBA, found {:?} {:?}", p.display(), info.color_type, info.bit_depth));
    }
    buf.truncate(info.buffer_size());
    Ok((info.width, info.height, buf))
}

fn hex(s: &str) -> Result<Vec<u8>, String> {
    let b = s.as_bytes();
    if !b.len().is_multiple_of(2) {
        return Err("odd hex length".into());
    }
    let d = |c: u8| (c as char).to_digit(16).map(|v| v as u8).ok_or("not hex");
    b.chunks(2).map(|p| Ok(d(p[0])? << 4 | d(p[1])?)).collect()
}

/// Mean absolute difference in levels and the fraction of outlier pixels.
pub fn difference(a: &[u8], b: &[u8]) -> (f64, f64) {
    let sum: u64 = a.iter().zip(b).map(|(x, y)| x.abs_diff(*y) as u64).sum();
    let px = a.len() / 4;
    let out = a.chunks(4).zip(b.chunks(4)).filter(|(p, q)| p.iter().zip(q.iter()).any(|(x, y)| x.abs_diff(*y) > OUTLIER_LEVELS)).count();
    (sum as f64 / a.len().max(1) as f64, out as f64 / px.max(1) as f64)
}

pub fn run(args: &[String]) -> Result<(), String> {
    let (result, rest) = args.split_first().ok_or("compare: RESULT.json KEY=REF.png ...")?;
    let text = std::fs::read_to_string(result).map_err(|e| format!("{result}: {e}"))?;
    let v: serde_json::Value = serde_json::from_str(&text).map_err(|e| format!("{result}: {e}"))?;
    println!("browser adapter: {}", v["adapter"].as_str().unwrap_or("?"));
    let mut failed = Vec::new();
    // What the page got before it failed is still checked and shown.
    if let Some(f) = v.get("failure").and_then(|f| f.as_str()) {
        failed.push(format!("the test page failed: {f}"));
    }
    let mut native = Vec::new();
    let mut expect_error = false;
    let mut it = rest.iter();
    while let Some(a) = it.next() {
        if a == "--native" {
            let spec = it.next().ok_or("--native needs ADAPTER=MS")?;
            let (name, ms) = spec.split_once('=').ok_or_else(|| format!("--native {spec}: expected ADAPTER=MS"))?;
            let ms: f64 = ms.parse().map_err(|_| format!("--native {spec}: {ms:?} is not a time in ms"))?;
            native.push((name.to_string(), ms));
            continue;
        }
        if a == "--expect-error" {
            let want = it.next().ok_or("--expect-error needs a text")?;
            let got = v["error"].as_str().unwrap_or("");
            if !got.contains(want.as_str()) {
                failed.push(format!("the error {got:?} does not contain {want:?}"));
            }
            expect_error = true;
            continue;
        }
        let (key, reference) = a.split_once('=').ok_or_else(|| format!("{a}: expected KEY=REF.png"))?;
        let img = &v["images"][key];
        if img.is_null() {
            failed.push(format!("{key}: the page sent no image"));
            continue;
        }
        let (w, h) = (img["width"].as_u64().unwrap_or(0) as u32, img["height"].as_u64().unwrap_or(0) as u32);
        let px = hex(img["hex"].as_str().ok_or_else(|| format!("the result has no image {key:?}"))?)?;
        let (rw, rh, rpx) = read_png(Path::new(reference))?;
        if (w, h) != (rw, rh) || px.len() != rpx.len() {
            failed.push(format!("{key}: {w}x{h} ({} bytes) in the browser, {rw}x{rh} in {reference}", px.len()));
            continue;
        }
        let (mean, outliers) = difference(&px, &rpx);
        println!(
            "{key}: {w}x{h}, mean |difference| {mean:.3} levels (max {MAX_MEAN_LEVELS}), {:.2}% of pixels off by more than {OUTLIER_LEVELS} (max {:.1}%)",
            outliers * 100.0,
            MAX_OUTLIER_FRACTION * 100.0
        );
        if mean > MAX_MEAN_LEVELS || outliers > MAX_OUTLIER_FRACTION {
            failed.push(format!("{key}: the browser's picture differs from {reference}"));
            // Named by key: two keys may share one reference (the read-back and the canvas).
            let out = Path::new(reference).with_extension(format!("{key}.browser.png"));
            if let Ok(f) = std::fs::File::create(&out) {
                let mut e = png::Encoder::new(std::io::BufWriter::new(f), w, h);
                e.set_color(png::ColorType::Rgba);
                e.set_depth(png::BitDepth::Eight);
                if let Ok(mut wr) = e.write_header() {
                    let _ = wr.write_image_data(&px);
                    println!("  wrote the browser's picture to {}", out.display());
                }
            }
        }
    }
    if expect_error {
        println!("truncated file: {:?}; previous scene kept: {}", v["error"].as_str().unwrap_or(""), v["kept"]);
        if v["kept"] != serde_json::Value::Bool(true) {
            failed.push("the previous scene was not kept after the bad file".into());
        }
    }
    if let Some(ms) = v.get("frame_ms").and_then(|m| m.as_f64()) {
        println!("browser frame time (default scene, {}): median {ms:.1} ms", v["frame_size"].as_str().unwrap_or("?"));
        // Reported, not asserted (timings on a shared CI machine are not a test): the page
        // against native code on each adapter named (docs/web.md, Speed).
        for (name, n) in &native {
            println!("  native on {name}: median {n:.1} ms; the page takes {:.2}x", ms / n.max(1e-9));
        }
    }
    if failed.is_empty() {
        Ok(())
    } else {
        Err(failed.join("; "))
    }
}

#[cfg(test)]
mod tests {
    #[test]
    fn metric() {
        let a = [10u8, 20, 30, 255, 0, 0, 0, 255];
        let b = [12u8, 20, 30, 255, 0, 100, 0, 255];
        let (m, o) = super::difference(&a, &b);
        assert!((m - 102.0 / 8.0).abs() < 1e-9);
        assert_eq!(o, 0.5);
        assert_eq!(super::hex("0aff").unwrap(), vec![10, 255]);
    }
}
