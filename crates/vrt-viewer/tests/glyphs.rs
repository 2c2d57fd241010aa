//! Every character outside ASCII that the viewer's source puts in a string literal (button
//! labels, suffixes such as σ and Å) exists in egui's bundled fonts, so no label shows a missing
//! glyph box (issue 29: the isosurface remove button showed one for "✖").

use std::path::Path;

/// Non-ASCII characters inside string literals of `text`, comments skipped.
fn literal_chars(text: &str) -> Vec<char> {
    let mut out = Vec::new();
    for line in text.lines() {
        let code = line.trim_start();
        if code.starts_with("//") {
            continue;
        }
        let mut in_str = false;
        let mut prev = ' ';
        for c in code.chars() {
            if c == '"' && prev != '\\' {
                in_str = !in_str;
            } else if !in_str && c == '/' && prev == '/' {
                break;
            } else if in_str && !c.is_ascii() {
                out.push(c);
            }
            prev = c;
        }
    }
    out
}

fn sources(dir: &Path, out: &mut Vec<std::path::PathBuf>) {
    for e in std::fs::read_dir(dir).unwrap() {
        let p = e.unwrap().path();
        if p.is_dir() {
            sources(&p, out);
        } else if p.extension().is_some_and(|x| x == "rs") {
            out.push(p);
        }
    }
}

#[test]
fn every_glyph_in_the_ui_strings_is_in_the_bundled_fonts() {
    let mut files = Vec::new();
    sources(&Path::new(env!("CARGO_MANIFEST_DIR")).join("src"), &mut files);
    assert!(files.len() > 10, "found only {} source files", files.len());
    let ctx = egui::Context::default();
    // Fonts are loaded at the first pass.
    let _ = ctx.run_ui(egui::RawInput::default(), |_| {});
    let mut checked = 0;
    let mut missing = Vec::new();
    for f in &files {
        let text = std::fs::read_to_string(f).unwrap();
        for c in literal_chars(&text) {
            checked += 1;
            let ok = ctx.fonts_mut(|fonts| fonts.has_glyph(&egui::FontId::proportional(14.0), c));
            if !ok {
                missing.push(format!("{c:?} (U+{:04X}) in {}", c as u32, f.display()));
            }
        }
    }
    eprintln!("checked {checked} non-ASCII characters in string literals of {} files", files.len());
    assert!(checked > 5, "too few characters checked ({checked}): the scan is broken");
    assert!(missing.is_empty(), "glyphs missing from the bundled fonts: {missing:#?}");
}

#[test]
fn the_scan_finds_literals_and_skips_comments() {
    let chars = literal_chars("// \"✖\" in a comment\nlet a = \"σ\"; // \"Å\"\nlet b = '✖';");
    assert_eq!(chars, vec!['σ']);
}
