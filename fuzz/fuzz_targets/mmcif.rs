#![no_main]
//! Any bytes as mmCIF text: a molecule or an error, never a panic.
use libfuzzer_sys::fuzz_target;
use vrt_core::molecule::{mmcif::parse_mmcif, MoleculeOptions};

fuzz_target!(|data: &[u8]| {
    if let Ok(m) = parse_mmcif(data, "fuzz", &MoleculeOptions::default()) {
        assert!(m.atoms.iter().all(|a| a.position.is_finite()), "atom positions are finite");
    }
});
