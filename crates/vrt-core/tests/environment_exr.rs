//! OpenEXR environment maps (crates/vrt-core/src/io/exr.rs through EnvironmentMap::load): tiny
//! files written here by a minimal scanline writer of the test's own (so the reader is checked
//! against bytes laid out from the OpenEXR file-layout document, not against the crate's own
//! writer), NONE, ZIPS and ZIP compression, HALF and FLOAT samples, RGB(A) and Y; every pixel
//! compared exactly (all test values are exact in half precision). Bad files give errors naming
//! the file.

use std::io::Write;
use std::path::{Path, PathBuf};

use vrt_core::environment::EnvironmentMap;
use vrt_core::Environment;

fn tmp(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("vrt-exr-test-{}", std::process::id()));
    std::fs::create_dir_all(&d).unwrap();
    d.join(name)
}

#[derive(Clone, Copy, PartialEq)]
enum Ty {
    Uint = 0,
    Half = 1,
    Float = 2,
}

#[derive(Clone, Copy, PartialEq)]
enum Comp {
    None = 0,
    Zips = 2,
    Zip = 3,
    Piz = 4,
}

impl Comp {
    fn lines(self) -> usize {
        match self {
            Comp::None | Comp::Zips => 1,
            Comp::Zip => 16,
            Comp::Piz => 32,
        }
    }
}

/// f32 to IEEE half for values exact in half (normal numbers with at most 11 significant bits,
/// or 0): the test's values are chosen so.
fn half_bits(x: f32) -> u16 {
    if x == 0.0 {
        return 0;
    }
    let b = x.to_bits();
    let sign = ((b >> 31) as u16) << 15;
    let exp = ((b >> 23) & 0xff) as i32 - 127 + 15;
    assert!((1..31).contains(&exp) && b & 0x1fff == 0, "{x} is not exact in half");
    sign | ((exp as u16) << 10) | ((b >> 13) & 0x3ff) as u16
}

fn attr(h: &mut Vec<u8>, name: &str, ty: &str, value: &[u8]) {
    h.extend_from_slice(name.as_bytes());
    h.push(0);
    h.extend_from_slice(ty.as_bytes());
    h.push(0);
    h.extend_from_slice(&(value.len() as i32).to_le_bytes());
    h.extend_from_slice(value);
}

/// OpenEXR's ZIP preprocessing (file-layout document, "ZIP compression"): bytes split into
/// the even-indexed then the odd-indexed ones, then each byte replaced by its difference to the
/// previous one plus 128 (mod 256); then zlib.
fn zip_block(raw: &[u8]) -> Vec<u8> {
    let mut split: Vec<u8> = raw.iter().step_by(2).copied().collect();
    split.extend(raw.iter().skip(1).step_by(2));
    let mut prev = split[0];
    for b in split.iter_mut().skip(1) {
        let cur = *b;
        *b = cur.wrapping_sub(prev).wrapping_add(128);
        prev = cur;
    }
    let mut z = flate2::write::ZlibEncoder::new(Vec::new(), flate2::Compression::best());
    z.write_all(&split).unwrap();
    z.finish().unwrap()
}

/// A single-part scanline file: `channels` (name, type) in any order (written sorted, as the
/// format requires), `value(channel name, x, y)` per sample; returns the bytes and how many
/// chunks came out smaller than raw (ZIP actually compressing).
fn write_exr(w: usize, h: usize, channels: &[(&str, Ty)], comp: Comp, value: impl Fn(&str, usize, usize) -> f32) -> (Vec<u8>, usize) {
    let mut chans = channels.to_vec();
    chans.sort_by_key(|c| c.0);
    let mut out = vec![0x76, 0x2f, 0x31, 0x01, 2, 0, 0, 0];
    let mut list = Vec::new();
    for (name, ty) in &chans {
        list.extend_from_slice(name.as_bytes());
        list.push(0);
        list.extend_from_slice(&(*ty as i32).to_le_bytes());
        list.extend_from_slice(&[0, 0, 0, 0]);
        list.extend_from_slice(&1i32.to_le_bytes());
        list.extend_from_slice(&1i32.to_le_bytes());
    }
    list.push(0);
    attr(&mut out, "channels", "chlist", &list);
    attr(&mut out, "compression", "compression", &[comp as u8]);
    let window: Vec<u8> = [0i32, 0, w as i32 - 1, h as i32 - 1].iter().flat_map(|v| v.to_le_bytes()).collect();
    attr(&mut out, "dataWindow", "box2i", &window);
    attr(&mut out, "displayWindow", "box2i", &window);
    attr(&mut out, "lineOrder", "lineOrder", &[0]);
    attr(&mut out, "pixelAspectRatio", "float", &1f32.to_le_bytes());
    attr(&mut out, "screenWindowCenter", "v2f", &[0u8; 8]);
    attr(&mut out, "screenWindowWidth", "float", &1f32.to_le_bytes());
    out.push(0);
    let lines = comp.lines();
    let n_chunks = h.div_ceil(lines);
    let table_at = out.len();
    out.resize(table_at + 8 * n_chunks, 0);
    let mut smaller = 0;
    for c in 0..n_chunks {
        let mut raw = Vec::new();
        for y in c * lines..((c + 1) * lines).min(h) {
            for (name, ty) in &chans {
                for x in 0..w {
                    let v = value(name, x, y);
                    match ty {
                        Ty::Half => raw.extend_from_slice(&half_bits(v).to_le_bytes()),
                        Ty::Float => raw.extend_from_slice(&v.to_le_bytes()),
                        Ty::Uint => raw.extend_from_slice(&(v as u32).to_le_bytes()),
                    }
                }
            }
        }
        let data = match comp {
            Comp::Zip | Comp::Zips => {
                let z = zip_block(&raw);
                // The format stores a block raw when compressing does not make it smaller.
                if z.len() < raw.len() {
                    smaller += 1;
                    z
                } else {
                    raw
                }
            }
            _ => raw,
        };
        let at = out.len() as u64;
        out[table_at + 8 * c..table_at + 8 * c + 8].copy_from_slice(&at.to_le_bytes());
        out.extend_from_slice(&((c * lines) as i32).to_le_bytes());
        out.extend_from_slice(&(data.len() as i32).to_le_bytes());
        out.extend_from_slice(&data);
    }
    (out, smaller)
}

/// A smooth ramp (compresses) with a bright spot, values exact in half.
fn rgb_value(name: &str, x: usize, y: usize) -> f32 {
    let base = (x + 2 * y) as f32 / 8.0;
    match name {
        "R" => base + if (x, y) == (3, 5) { 64.0 } else { 0.0 },
        "G" => 0.5 * base,
        "B" => 0.25 + base / 4.0,
        _ => 1.0,
    }
}

fn save(name: &str, bytes: &[u8]) -> PathBuf {
    let p = tmp(name);
    std::fs::write(&p, bytes).unwrap();
    p
}

fn check_rgb(map: &EnvironmentMap, w: usize, h: usize, what: &str) {
    assert_eq!((map.width as usize, map.height as usize), (w, h), "{what}: size");
    for y in 0..h {
        for x in 0..w {
            let want = [rgb_value("R", x, y), rgb_value("G", x, y), rgb_value("B", x, y)];
            assert_eq!(map.texels[y * w + x], want, "{what}: pixel ({x}, {y})");
        }
    }
}

#[test]
fn exr_maps_load_every_pixel() {
    let (w, h) = (8, 20);
    // NONE, FLOAT, with an alpha channel that is ignored.
    let (bytes, _) = write_exr(w, h, &[("R", Ty::Float), ("G", Ty::Float), ("B", Ty::Float), ("A", Ty::Float)], Comp::None, rgb_value);
    check_rgb(&EnvironmentMap::load(&save("none_float.exr", &bytes)).unwrap(), w, h, "NONE float RGBA");
    // NONE, HALF.
    let (bytes, _) = write_exr(w, h, &[("R", Ty::Half), ("G", Ty::Half), ("B", Ty::Half)], Comp::None, rgb_value);
    check_rgb(&EnvironmentMap::load(&save("none_half.exr", &bytes)).unwrap(), w, h, "NONE half");
    // ZIP (16 lines a chunk: a full chunk and a short last one), HALF and FLOAT.
    for (ty, name) in [(Ty::Half, "zip_half.exr"), (Ty::Float, "zip_float.exr")] {
        let (bytes, smaller) = write_exr(w, h, &[("R", ty), ("G", ty), ("B", ty)], Comp::Zip, rgb_value);
        assert!(smaller >= 1, "{name}: no chunk compressed: the zlib path would go untested");
        check_rgb(&EnvironmentMap::load(&save(name, &bytes)).unwrap(), w, h, name);
    }
    // ZIPS (one line a chunk), HALF.
    let (bytes, smaller) = write_exr(w, h, &[("R", Ty::Half), ("G", Ty::Half), ("B", Ty::Half)], Comp::Zips, rgb_value);
    assert!(smaller >= 1, "ZIPS: no chunk compressed");
    check_rgb(&EnvironmentMap::load(&save("zips_half.exr", &bytes)).unwrap(), w, h, "ZIPS half");
    // Y alone: grey.
    let (bytes, _) = write_exr(4, 3, &[("Y", Ty::Half)], Comp::Zip, |_, x, y| (x + 4 * y) as f32 * 0.5);
    let grey = EnvironmentMap::load(&save("grey.exr", &bytes)).unwrap();
    for (k, t) in grey.texels.iter().enumerate() {
        assert_eq!(*t, [k as f32 * 0.5; 3], "Y-only texel {k}");
    }
    // Through the scene's [environment] as the renderer resolves it (and the CLI's argument).
    let p = save("sky.exr", &write_exr(w, h, &[("R", Ty::Half), ("G", Ty::Half), ("B", Ty::Half)], Comp::Zip, rgb_value).0);
    let env = Environment::parse_arg(p.to_str().unwrap()).unwrap();
    assert!(matches!(env, Environment::Map { .. }));
    env.resolve().expect("an .exr environment resolves");
}

fn load_err(p: &Path) -> String {
    EnvironmentMap::load(p).expect_err("a bad file loaded").to_string()
}

#[test]
fn bad_exr_files_are_named() {
    let (w, h) = (8, 20);
    let rgb = [("R", Ty::Half), ("G", Ty::Half), ("B", Ty::Half)];
    // Truncated in the middle of the pixel data (NONE and ZIP).
    for comp in [Comp::None, Comp::Zip] {
        let (bytes, _) = write_exr(w, h, &rgb, comp, rgb_value);
        let p = save("cut.exr", &bytes[..bytes.len() - 40]);
        let e = load_err(&p);
        eprintln!("{e}");
        assert!(e.contains("cut.exr") && e.contains("not a readable OpenEXR"), "{e}");
    }
    // Cut inside the header.
    let (bytes, _) = write_exr(w, h, &rgb, Comp::None, rgb_value);
    let e = load_err(&save("header_only.exr", &bytes[..60]));
    assert!(e.contains("header_only.exr"), "{e}");
    // A PIZ header over data that is not PIZ-coded (shorter than raw, so it must be decoded).
    let (mut bytes, _) = write_exr(w, h, &rgb, Comp::Zip, rgb_value);
    let at = bytes.windows(12).position(|b| b == b"compression\0").unwrap() + 12 + 12 + 4;
    assert_eq!(bytes[at], Comp::Zip as u8);
    bytes[at] = Comp::Piz as u8;
    let e = load_err(&save("piz.exr", &bytes));
    eprintln!("{e}");
    assert!(e.contains("piz.exr"), "{e}");
    // No colour channels; a UINT colour channel.
    let (bytes, _) = write_exr(4, 2, &[("Z", Ty::Float)], Comp::None, |_, _, _| 1.0);
    let e = load_err(&save("depth.exr", &bytes));
    assert!(e.contains("depth.exr") && e.contains("no R, G, B") && e.contains("\"Z\""), "{e}");
    let (bytes, _) = write_exr(4, 2, &[("R", Ty::Uint), ("G", Ty::Half), ("B", Ty::Half)], Comp::None, |_, _, _| 1.0);
    let e = load_err(&save("uint.exr", &bytes));
    assert!(e.contains("uint.exr") && e.contains("channel R holds UINT"), "{e}");
    // NaN and negative radiance name the texel.
    let (bytes, _) = write_exr(4, 2, &rgb, Comp::None, |n, x, y| if (n, x, y) == ("G", 2, 1) { -2.0 } else { 1.0 });
    let e = load_err(&save("negative.exr", &bytes));
    assert!(e.contains("negative.exr") && e.contains("texel (2, 1)") && e.contains("-2"), "{e}");
    let (bytes, _) =
        write_exr(4, 2, &[("R", Ty::Float), ("G", Ty::Float), ("B", Ty::Float)], Comp::None, |n, x, y| if (n, x, y) == ("B", 0, 1) { f32::NAN } else { 1.0 });
    let e = load_err(&save("nan.exr", &bytes));
    assert!(e.contains("nan.exr") && e.contains("texel (0, 1)") && e.contains("NaN"), "{e}");
    // Not an EXR at all, named .exr.
    let e = load_err(&save("text.exr", b"hello, not an image"));
    assert!(e.contains("text.exr") && e.contains("not a readable OpenEXR"), "{e}");
}
