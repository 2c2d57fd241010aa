//! `within D of SEL` (a spatial grid, `Selection::mask`): against a brute-force distance test
//! on real models, a closed-form count on a generated chain, inside a representation, and
//! clear errors for malformed forms.

use std::path::PathBuf;

use glam::Vec3;
use vrt_core::molecule::{build_geometry, load_molecule, Atom, Element, Molecule, Representation, Selection, Style};

fn data(name: &str) -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../tests/data").join(name)
}

/// Atoms within `d` of any atom `inner` selects, by testing every pair.
fn brute(m: &Molecule, d: f32, inner: &str) -> Vec<bool> {
    let inner = Selection::parse(inner).unwrap();
    let ps: Vec<Vec3> = m.atoms.iter().filter(|a| inner.matches(a)).map(|a| a.position).collect();
    m.atoms.iter().map(|a| ps.iter().any(|p| p.distance(a.position) <= d)).collect()
}

#[test]
fn within_agrees_with_the_brute_force_distance_test() {
    for (file, inner) in [("3pqr.pdb", "ligand"), ("1U19.cif", "resname RET"), ("4UPY.pdb", "resid 30")] {
        let m = load_molecule(&data(file)).unwrap();
        for d in [0.0, 3.5, 5.0, 12.0] {
            let sel = Selection::parse(&format!("within {d} of {inner}")).unwrap();
            assert!(sel.needs_molecule());
            let got = sel.mask(&m);
            let want = brute(&m, d, inner);
            let n = want.iter().filter(|&&x| x).count();
            assert_eq!(got, want, "{file}: within {d} of {inner} ({n} atoms by brute force)");
            if d > 0.0 {
                assert!(n > 0, "{file}: {inner} selects nothing");
            }
        }
        // Negated and joined with per-atom terms.
        let got = Selection::parse(&format!("protein and not within 5 of {inner}")).unwrap().mask(&m);
        let protein = Selection::parse("protein").unwrap();
        let near = brute(&m, 5.0, inner);
        let want: Vec<bool> = m.atoms.iter().zip(&near).map(|(a, &w)| protein.matches(a) && !w).collect();
        assert_eq!(got, want, "{file}");
    }
}

#[test]
fn within_in_parentheses_takes_a_whole_selection() {
    let m = load_molecule(&data("1U19.cif")).unwrap();
    let chain = m.chains()[0].to_string();
    let inner = format!("resname RET and chain {chain}");
    let got = Selection::parse(&format!("within 4 of ({inner}) and not water")).unwrap().mask(&m);
    let water = Selection::parse("water").unwrap();
    let want: Vec<bool> = brute(&m, 4.0, &inner).into_iter().zip(&m.atoms).map(|(w, a)| w && !water.matches(a)).collect();
    assert!(want.iter().any(|&x| x));
    assert_eq!(got, want);
}

#[test]
fn within_on_a_generated_chain_selects_the_closed_form_count() {
    // Atoms 1 Å apart on a line, one residue each: within 2.5 of resid 50 = resids 48..=52.
    let atoms: Vec<Atom> = (0..100)
        .map(|i| {
            let mut a = Atom::new(Vec3::new(i as f32, 0.0, 0.0), Element::C);
            a.residue_seq = i;
            a
        })
        .collect();
    let m = Molecule::from_atoms("line", atoms, Vec::new());
    let mask = Selection::parse("within 2.5 of resid 50").unwrap().mask(&m);
    let picked: Vec<i32> = m.atoms.iter().zip(&mask).filter(|(_, &s)| s).map(|(a, _)| a.residue_seq).collect();
    assert_eq!(picked, vec![48, 49, 50, 51, 52]);
    // A large distance (cells of 40 Å) and nothing inner.
    assert_eq!(Selection::parse("within 40 of resid 0").unwrap().mask(&m).iter().filter(|&&s| s).count(), 41);
    assert!(!Selection::parse("within 5 of resid 500").unwrap().mask(&m).contains(&true));
    // A representation draws exactly the selected atoms.
    let mut r = Representation::new(Style::SpaceFilling);
    r.selection = Selection::parse("within 2.5 of resid 50").unwrap();
    assert_eq!(build_geometry(&m, &[r]).spheres.len(), 5);
}

#[test]
fn malformed_within_and_ranges_are_refused_with_a_reason() {
    for (bad, why) in [
        ("within", "within D of"),
        ("within 5", "within D of"),
        ("within 5 ligand", "within D of"),
        ("within x of ligand", "not a distance"),
        ("within -1 of ligand", ">= 0"),
        ("within inf of ligand", ">= 0"),
        ("within 5 of", "within D of"),
        ("within 5 of (ligand", "without its"),
        ("within 5 of ligand)", "without its"),
        ("within 5 of bogus", "unknown term"),
        ("(protein)", "parentheses"),
        ("resid 20-10", "resid wants"),
        ("resid 1-x", "resid wants"),
    ] {
        let e = Selection::parse(bad).err().unwrap_or_else(|| panic!("{bad:?} parses"));
        assert!(e.to_string().contains(why), "{bad:?}: {e}");
    }
}
