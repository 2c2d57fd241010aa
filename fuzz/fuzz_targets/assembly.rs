#![no_main]
//! Any bytes as an mmCIF (and as a PDB), then every assembly it names asked for: operators or
//! one short error line naming the molecule, never a panic, never more than the caps.
use libfuzzer_sys::fuzz_target;
use vrt_core::molecule::mmcif::{self, MAX_ASSEMBLY_OPERATORS};
use vrt_core::molecule::{pdb, MoleculeOptions};

fuzz_target!(|data: &[u8]| {
    let opts = MoleculeOptions { distance_bonds: false, ..Default::default() };
    for m in [mmcif::parse_mmcif(data, "fuzz", &opts), pdb::parse_pdb(data, "fuzz", &opts)].into_iter().flatten() {
        let ids: Vec<String> = m.assemblies.iter().map(|a| a.id.clone()).chain(m.assembly_errors.iter().map(|(a, _)| a.clone())).collect();
        for id in ids {
            match m.assembly_parts(Some(&id)) {
                Ok(parts) => assert!(parts.iter().map(|p| p.1.len()).sum::<usize>() <= MAX_ASSEMBLY_OPERATORS),
                Err(e) => assert!(!e.contains('\n') && e.contains("fuzz"), "{e}"),
            }
        }
    }
    if let Ok(text) = std::str::from_utf8(data) {
        let _ = mmcif::parse_oper_expression(text);
    }
});
