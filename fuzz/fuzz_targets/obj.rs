#![no_main]
//! Any bytes as a Wavefront OBJ, through the same checks as `load_obj` (line cap, then tobj).
use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    if let Ok(m) = vrt_core::io::parse_obj_bytes("fuzz", data) {
        m.validate().expect("a mesh that loads is valid");
        let nv = m.positions.len() as u32;
        assert!(m.indices.iter().all(|t| t.iter().all(|&i| i < nv)));
    }
});
