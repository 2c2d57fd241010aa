//! Selection keywords added for cartoons and first pictures: polymer, ion, sidechain, chain
//! lists and residue-range lists, on a real model (counts against direct filters of its atoms).

use std::path::PathBuf;

use vrt_core::molecule::{load_molecule, Selection};

#[test]
fn keywords_select_what_they_name() {
    let m = load_molecule(&PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../tests/data/4UPY.pdb")).unwrap();
    let count = |s: &str| {
        let sel = Selection::parse(s).unwrap_or_else(|e| panic!("{e}"));
        m.atoms.iter().filter(|a| sel.matches(a)).count()
    };
    let protein = count("protein");
    let nucleic = count("nucleic");
    assert!(protein > 0 && nucleic > 0);
    assert_eq!(count("polymer"), protein + nucleic);
    assert_eq!(count("protein and sidechain") + count("protein and backbone"), protein);
    assert_eq!(count("sidechain and not protein"), 0);
    let chains = m.chains();
    assert!(chains.len() >= 2);
    let (a, b) = (chains[0], chains[1]);
    assert_eq!(count(&format!("chain {a},{b}")), count(&format!("chain {a}")) + count(&format!("chain {b}")));
    assert_eq!(count(&format!("chain {a} {b}")), count(&format!("chain {a},{b}")));
    let direct = m.atoms.iter().filter(|x| (1..=10).contains(&x.residue_seq) || x.residue_seq == 20).count();
    assert_eq!(count("resid 1-10,20"), direct);
    let ions = m.atoms.iter().filter(|x| matches!(x.residue_name.as_str(), "MG" | "ZN" | "NA" | "K" | "CL")).count();
    assert!(count("ion") >= ions);
    assert!(count("ion and protein") == 0);
    for bad in ["chain", "resid", "resid 5-1", "resid x", "ion A"] {
        assert!(Selection::parse(bad).is_err(), "{bad:?} parses");
    }
    let mut x = vrt_core::molecule::Atom::new(glam::Vec3::ZERO, vrt_core::molecule::Element::C);
    x.residue_seq = -2;
    assert!(Selection::parse("resid -3--1").unwrap().matches(&x));
}
