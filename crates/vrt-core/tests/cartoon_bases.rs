//! Base slabs of nucleic-acid cartoons: a generated nucleotide gives the slab its geometry
//! predicts (plane, length, width), every base of 4UPY's RNA gets a slab that holds its ring
//! atoms, and the slabs add exactly 12 triangles each to the cartoon mesh.

use std::path::PathBuf;

use glam::Vec3;
use vrt_core::molecule::backbone;
use vrt_core::molecule::cartoon::bases::{slab, SLAB_HALF_THICKNESS, SLAB_MARGIN};
use vrt_core::molecule::cartoon::{build_cartoon, CartoonParams};
use vrt_core::molecule::{load_molecule, Atom, Element, Molecule, Representation, Selection, Style};

fn data(name: &str) -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../tests/data").join(name)
}

fn atom(name: &str, p: Vec3, seq: i32) -> Atom {
    let el = match name.chars().next() {
        Some('N') => Element::N,
        Some('O') => Element::O,
        Some('P') => Element::from_symbol("P").unwrap(),
        _ => Element::C,
    };
    let mut a = Atom::new(p, el);
    a.name = name.into();
    a.residue_name = "C".into();
    a.residue_seq = seq;
    a.chain = "A".into();
    a
}

#[test]
fn a_generated_pyrimidine_gets_the_predicted_slab() {
    // A flat hexagon of side 1.4 Å in z = 0, N1 bonded to C1' at the origin along +x.
    let ring: Vec<(&str, Vec3)> = ["N1", "C2", "N3", "C4", "C5", "C6"]
        .iter()
        .enumerate()
        .map(|(k, n)| {
            let a = std::f32::consts::PI + k as f32 * std::f32::consts::TAU / 6.0;
            (*n, Vec3::new(1.5 + 1.4 + 1.4 * a.cos(), 1.4 * a.sin(), 0.0))
        })
        .collect();
    let mut atoms = vec![atom("P", Vec3::new(-3.0, 0.0, 1.0), 1), atom("C4'", Vec3::new(-1.5, 0.0, 0.5), 1), atom("C1'", Vec3::ZERO, 1)];
    atoms.extend(ring.iter().map(|(n, p)| atom(n, *p, 1)));
    let m = Molecule::from_atoms("nucleotide", atoms, Vec::new());
    let res = backbone::residues(&m);
    assert_eq!(res.len(), 1);
    let s = slab(&m, &res, 0).expect("a slab");
    assert!(s.normal.z.abs() > 0.9999, "normal {:?}", s.normal);
    // From C1' to the far ring atom (x = 1.5 + 2.8) plus the margin.
    assert!((s.length() - (4.3 + SLAB_MARGIN)).abs() < 1e-4, "length {}", s.length());
    // Across: the hexagon spans 2 x 1.4 sin(60°) in y.
    let w = 2.0 * 1.4 * (std::f32::consts::PI / 3.0).sin() + 2.0 * SLAB_MARGIN;
    assert!((s.width() - w).abs() < 1e-4, "width {} vs {w}", s.width());
    assert!(s.start.length() < 1e-4, "the slab starts at C1': {:?}", s.start);
}

#[test]
fn every_rna_base_of_4upy_gets_a_slab_holding_its_ring() {
    let m = load_molecule(&data("4UPY.pdb")).unwrap();
    let res = backbone::residues(&m);
    let nucleic: Vec<usize> = (0..res.len()).filter(|&k| res[k].kind == backbone::Polymer::Nucleic).collect();
    assert!(nucleic.len() > 50, "{} nucleotides", nucleic.len());
    let mut slabs = 0;
    for &k in &nucleic {
        let Some(s) = slab(&m, &res, k) else { continue };
        slabs += 1;
        let (u, v) = (s.along.normalize(), s.across.normalize());
        for a in &m.atoms[res[k].first as usize..res[k].end as usize] {
            if !["N1", "C2", "N3", "C4", "C5", "C6", "N7", "C8", "N9"].contains(&a.name.as_str()) {
                continue;
            }
            let d = a.position - s.start;
            assert!(d.dot(s.normal).abs() < SLAB_HALF_THICKNESS, "residue {k} atom {}: {:.3} Å off the slab's plane", a.name, d.dot(s.normal));
            assert!((0.0..=s.length()).contains(&d.dot(u)), "residue {k} atom {} beyond the slab's length", a.name);
            assert!(d.dot(v).abs() <= 0.5 * s.width(), "residue {k} atom {} beyond the slab's width", a.name);
        }
    }
    assert!(slabs as f64 >= 0.95 * nucleic.len() as f64, "{slabs} slabs for {} nucleotides", nucleic.len());

    // The cartoon of the nucleic acid: 12 triangles more per slab than without slabs.
    let mut r = Representation::new(Style::Cartoon);
    r.selection = Selection::parse("nucleic").unwrap();
    let with = build_cartoon(&m, &r, &[], &CartoonParams::default()).unwrap();
    let without = build_cartoon(&m, &r, &[], &CartoonParams { base_slabs: false, ..Default::default() }).unwrap();
    let drawn = nucleic.iter().filter(|&&k| slab(&m, &res, k).is_some()).count();
    assert_eq!(with.indices.len() - without.indices.len(), 12 * drawn);
    assert_eq!(with.indices.len(), with.material_ids.len());
}
