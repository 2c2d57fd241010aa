#![no_main]
//! Any text as a molecule selection: a selection or one short error line, never a panic.
use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    let Ok(text) = std::str::from_utf8(data) else { return };
    match vrt_core::molecule::Selection::parse(text) {
        Ok(s) => {
            let a = vrt_core::molecule::Atom::new(Default::default(), vrt_core::molecule::Element::C);
            let _ = s.matches(&a);
        }
        Err(e) => {
            let m = e.to_string();
            assert!(!m.contains('\n') && m.chars().count() <= 400, "{} characters", m.chars().count());
        }
    }
});
