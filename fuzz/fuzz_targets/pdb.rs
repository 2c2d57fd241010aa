#![no_main]
//! Any bytes as PDB text: a molecule or an error, never a panic.
use libfuzzer_sys::fuzz_target;
use vrt_core::molecule::{pdb::parse_pdb, MoleculeOptions};

fuzz_target!(|data: &[u8]| {
    if let Ok(m) = parse_pdb(data, "fuzz", &MoleculeOptions::default()) {
        assert!(m.atoms.iter().all(|a| a.position.is_finite()), "atom positions are finite");
    }
});
