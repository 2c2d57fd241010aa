//! PDB and mmCIF readers, bonds and assemblies on the real files in `tests/data/` and on
//! hand-written snippets.
//!
//! Expected counts were established independently of the readers, with shell tools on the files:
//! - atoms: `grep -c '^ATOM\|^HETATM'` (PDB) or the `ATOM`/`HETATM` rows of `_atom_site` (mmCIF;
//!   every row of the four files is model 1, checked with `awk '{print $26}' | sort | uniq -c`),
//!   minus the records of the second alternate location (`awk 'substr($0,17,1)=="B"'` for PDB,
//!   `$5=="B"` on the `label_alt_id` column for mmCIF; every B has an A partner);
//! - residues: runs of equal (chain, residue number, insertion code, residue name), counted with
//!   `awk '{k=substr($0,22,1) "|" substr($0,23,4) "|" substr($0,27,1) "|" substr($0,18,3); if (k!=p) {n++; p=k}}'`
//!   on the PDB records and the same on the author columns (`$24 $22 $10 $23`) of the mmCIF rows;
//! - chains: `cut -c22 | sort -u` (PDB), the distinct `auth_asym_id` (mmCIF).
//!
//! | file | records | altloc B | atoms | residues | chains |
//! |---|---|---|---|---|---|
//! | 4UPY.pdb | 12072 | 0 | 12072 | 950 | A B C |
//! | 3pqr.pdb | 2904 | 23 | 2881 | 373 | A B |
//! | 1U19.cif | 5948 | 0 | 5948 | 801 | A B |
//! | 3ek3.cif | 1751 | 46 | 1705 | 397 | A |

use std::collections::HashSet;
use std::io::Write;
use std::path::{Path, PathBuf};

use glam::{Mat4, Vec3};
use vrt_core::molecule::{bonds, load_molecule, load_molecule_with, mmcif, AltLocPolicy, Atom, BondSource, Element, Molecule, MoleculeOptions};
use vrt_core::{LoadError, LoadErrorKind};

fn data(name: &str) -> PathBuf {
    PathBuf::from(concat!(env!("CARGO_MANIFEST_DIR"), "/../../tests/data/")).join(name)
}

fn tmp(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("vrt-molecule-io-{}", std::process::id()));
    std::fs::create_dir_all(&d).unwrap();
    d.join(name)
}

fn write(name: &str, bytes: &[u8]) -> PathBuf {
    let p = tmp(name);
    std::fs::write(&p, bytes).unwrap();
    p
}

fn load(name: &str) -> Molecule {
    load_molecule(&data(name)).unwrap_or_else(|e| panic!("{e}"))
}

fn err(r: Result<Molecule, LoadError>) -> LoadError {
    match r {
        Ok(m) => panic!("loaded {} ({} atoms) but expected an error", m.name, m.atoms.len()),
        Err(e) => e,
    }
}

fn no_distance() -> MoleculeOptions {
    MoleculeOptions { distance_bonds: false, ..Default::default() }
}

fn close(a: Vec3, b: Vec3) -> bool {
    (a - b).abs().max_element() < 1e-4
}

#[test]
fn counts_of_the_four_files() {
    // (file, atoms, residues, chains), see the table at the top.
    let want: [(&str, usize, usize, &[&str]); 4] = [
        ("4UPY.pdb", 12072, 950, &["A", "B", "C"]),
        ("3pqr.pdb", 2881, 373, &["A", "B"]),
        ("1U19.cif", 5948, 801, &["A", "B"]),
        ("3ek3.cif", 1705, 397, &["A"]),
    ];
    for (f, atoms, residues, chains) in want {
        let m = load(f);
        assert_eq!(m.atoms.len(), atoms, "{f} atoms");
        assert_eq!(m.residue_count(), residues, "{f} residues");
        assert_eq!(m.chains(), chains, "{f} chains");
        assert_eq!(m.model_count, 1, "{f} models");
        assert_eq!(m.bond_source, BondSource::Distance, "{f}");
        assert_eq!(m.name, f.split('.').next().unwrap());
        // Bonds: normalised, and about one per heavy atom (proteins and RNA have 1.0-1.1).
        assert!(m.bonds.windows(2).all(|w| w[0] < w[1]) && m.bonds.iter().all(|b| b[0] < b[1] && (b[1] as usize) < m.atoms.len()));
        let per_atom = m.bonds.len() as f64 / m.atoms.len() as f64;
        assert!((0.85..1.2).contains(&per_atom), "{f}: {per_atom} bonds per atom");
        // No unknown elements in these files.
        assert!(m.atoms.iter().all(|a| a.element != Element::UNKNOWN), "{f}");
    }
    // 3pqr/3ek3 with the altloc policy that keeps all atoms would be counted by the same table;
    // HighestOccupancy gives the same count (every altloc pair is complete).
    let m = load_molecule_with(&data("3ek3.cif"), &MoleculeOptions { altloc: AltLocPolicy::HighestOccupancy, ..Default::default() }).unwrap();
    assert_eq!(m.atoms.len(), 1705);
}

#[allow(clippy::too_many_arguments)]
fn check_atom(a: &Atom, pos: [f32; 3], el: &str, name: &str, res: &str, seq: i32, chain: &str, occ: f32, b: f32, het: bool, serial: i64) {
    assert!(close(a.position, Vec3::from(pos)), "{a:?}");
    assert_eq!(a.element.symbol(), el, "{a:?}");
    assert_eq!(a.name, name);
    assert_eq!(a.residue_name, res);
    assert_eq!(a.residue_seq, seq);
    assert_eq!(a.insertion_code, ' ');
    assert_eq!(a.chain, chain);
    assert_eq!(a.occupancy, occ);
    assert_eq!(a.b_factor, b);
    assert_eq!(a.hetero, het);
    assert_eq!(a.serial, serial);
}

#[test]
fn first_and_last_atoms_field_by_field() {
    // Values read off the first (and last) record of each file by eye.
    let m = load("4UPY.pdb");
    check_atom(&m.atoms[0], [-16.340, -26.718, -20.551], "O", "O5'", "G", 1, "A", 1.0, 165.85, false, 1);
    let m = load("3pqr.pdb");
    check_atom(&m.atoms[0], [-68.369, -25.337, 40.428], "N", "N", "MET", 1, "A", 1.0, 94.93, false, 1);
    // The first retinal atom: HETATM  2707  C1  RET A 401  -43.073 -16.462  33.951  1.00 80.74  C
    let ret = m.atoms.iter().find(|a| a.serial == 2707).unwrap();
    check_atom(ret, [-43.073, -16.462, 33.951], "C", "C1", "RET", 401, "A", 1.0, 80.74, true, 2707);
    // 1U19: ATOM 1 C C . ACE A 1 1 ? 53.553 -7.050 35.606 1.00 47.40 ... 0 ACE A C 1 (auth_seq_id 0)
    let m = load("1U19.cif");
    check_atom(&m.atoms[0], [53.553, -7.050, 35.606], "C", "C", "ACE", 0, "A", 1.0, 47.40, false, 1);
    // Last row: HETATM 5948 O O . HOH HA 11 . ? 58.943 3.863 -30.455 1.00 37.47 ... 2069 HOH B O 1
    check_atom(m.atoms.last().unwrap(), [58.943, 3.863, -30.455], "O", "O", "HOH", 2069, "B", 1.0, 37.47, true, 5948);
    // 3ek3: ATOM 1 N N . THR A 1 4 ? -9.018 48.276 35.730 1.00 23.32 ... 3 THR A N 1
    let m = load("3ek3.cif");
    check_atom(&m.atoms[0], [-9.018, 48.276, 35.730], "N", "N", "THR", 3, "A", 1.0, 23.32, false, 1);
    // Its first altloc atom: ATOM 41 C CA A GLU A 1 9 ? -7.439 44.726 28.527 0.50 14.15 (B is row 42)
    let ca = m.atoms.iter().find(|a| a.residue_seq == 8 && a.name == "CA").unwrap();
    check_atom(ca, [-7.439, 44.726, 28.527], "C", "CA", "GLU", 8, "A", 0.5, 14.15, false, 41);
}

#[test]
fn assemblies_of_the_real_files() {
    // 4UPY: REMARK 350 BIOMOLECULE 1, chains A, B, C, identity.
    let m = load("4UPY.pdb");
    assert_eq!(m.assemblies.len(), 1);
    assert_eq!(m.assemblies[0].operators, vec![Mat4::IDENTITY]);
    assert_eq!(m.assemblies[0].parts[0].chains, ["A", "B", "C"]);
    // 3pqr: biomolecule 1 = identity on A, B; biomolecule 2 = identity and diag(1,-1,-1) + (0,0,109.87).
    let m = load("3pqr.pdb");
    assert_eq!(m.assemblies.iter().map(|a| a.id.as_str()).collect::<Vec<_>>(), ["1", "2"]);
    assert_eq!(m.assemblies[1].operators.len(), 2);
    let op = m.assemblies[1].operators[1];
    assert!(close(op.transform_point3(Vec3::new(1.0, 2.0, 3.0)), Vec3::new(1.0, -2.0, 109.87 - 3.0)));
    assert_eq!(m.assemblies[1].parts[0].chains, ["A", "B"]);
    // 1U19: two assemblies of operator 1, on the label asyms of author chain A and of B.
    let m = load("1U19.cif");
    assert_eq!(m.assemblies.len(), 2);
    for (a, chain) in m.assemblies.iter().zip(["A", "B"]) {
        assert_eq!(a.operators, vec![Mat4::IDENTITY]);
        assert_eq!(a.parts.len(), 1);
        assert_eq!(a.parts[0].chains, [chain]);
    }
    // 3ek3: assembly 1 = operators 1,2 where 2 is -x, y, -z + 58.255 (3_555, -x,y,-z+1/2).
    let m = load("3ek3.cif");
    assert_eq!(m.assemblies.len(), 1);
    let ops = &m.assemblies[0].operators;
    assert_eq!(ops.len(), 2);
    assert_eq!(ops[0], Mat4::IDENTITY);
    assert!(close(ops[1].transform_point3(Vec3::new(1.0, 2.0, 3.0)), Vec3::new(-1.0, 2.0, 58.255 - 3.0)));
}

/// CONECT pairs of a PDB file as index pairs (the file's records alone).
fn conect_pairs(f: &str) -> (Molecule, HashSet<[u32; 2]>) {
    let m = load_molecule_with(&data(f), &no_distance()).unwrap();
    assert_eq!(m.bond_source, BondSource::File, "{f}");
    let set = m.bonds.iter().copied().collect();
    (m, set)
}

#[test]
fn distance_bonds_agree_with_conect() {
    // Both PDB files have CONECT records: 4UPY 218 lines, 3pqr 183 (grep -c '^CONECT').
    for f in ["4UPY.pdb", "3pqr.pdb"] {
        let (m, conect) = conect_pairs(f);
        assert!(!conect.is_empty(), "{f}");
        let dist: HashSet<[u32; 2]> = bonds::distance_bonds(&m.atoms).into_iter().collect();
        let same_res = |[a, b]: [u32; 2]| {
            let (a, b) = (&m.atoms[a as usize], &m.atoms[b as usize]);
            a.hetero && b.hetero && a.chain == b.chain && a.residue_seq == b.residue_seq && a.residue_name == b.residue_name
        };
        let d = |[a, b]: [u32; 2]| m.atoms[a as usize].position.distance(m.atoms[b as usize].position);
        // 1. Every CONECT pair inside one HETATM residue is a distance bond.
        let intra: Vec<[u32; 2]> = conect.iter().copied().filter(|&p| same_res(p)).collect();
        let found = intra.iter().filter(|p| dist.contains(*p)).count();
        println!("{f}: {} CONECT pairs, {} inside one HETATM residue, {found} of those found by distance", conect.len(), intra.len());
        assert!(!intra.is_empty());
        assert_eq!(found, intra.len(), "{f}: CONECT pairs inside a ligand that distance bonding misses");
        // 2. Inside HETATM residues that have CONECT records, every distance bond is a CONECT pair
        //    (the distance bonder invents no bond inside a ligand).
        let covered: HashSet<(String, i32)> = intra.iter().map(|&[a, _]| (m.atoms[a as usize].chain.clone(), m.atoms[a as usize].residue_seq)).collect();
        let extra: Vec<[u32; 2]> = dist
            .iter()
            .copied()
            .filter(|&p| same_res(p) && covered.contains(&(m.atoms[p[0] as usize].chain.clone(), m.atoms[p[0] as usize].residue_seq)))
            .filter(|p| !conect.contains(p))
            .collect();
        assert!(extra.is_empty(), "{f}: distance bonds inside ligands that CONECT does not list: {extra:?}");
        // 3. CONECT pairs between residues (links to ligands, disulfides, metal contacts) are
        //    real contacts: none longer than 3.2 Å (the longest metal contact expected).
        let longest = conect.iter().map(|&p| d(p)).fold(0.0f32, f32::max);
        println!("{f}: longest CONECT pair {longest:.2} Å, distance bonds {}", dist.len());
        assert!(longest < 3.2, "{f}: {longest}");
        // 4. The default policy is the union: distance bonds plus every CONECT pair.
        let all: HashSet<[u32; 2]> = load(f).bonds.into_iter().collect();
        assert!(conect.is_subset(&all) && dist.is_subset(&all));
        assert_eq!(all.len(), dist.union(&conect).count());
    }
}

/// Residues LEU 40 (C only), ALA 41, ALA 42 and TYR 43 (N only) of 3pqr.pdb, cut after the B
/// factor (no element columns: the elements come from the atom names).
const ALA_ALA: &str = "\
ATOM    320  C   LEU A  40     -51.927  -3.645  50.318  1.00 44.13
ATOM    326  N   ALA A  41     -52.700  -2.619  50.662  1.00 43.26
ATOM    327  CA  ALA A  41     -52.240  -1.245  50.482  1.00 42.68
ATOM    328  C   ALA A  41     -51.008  -0.974  51.345  1.00 43.99
ATOM    329  O   ALA A  41     -50.085  -0.290  50.914  1.00 46.13
ATOM    330  CB  ALA A  41     -53.348  -0.254  50.797  1.00 41.57
ATOM    331  N   ALA A  42     -50.995  -1.513  52.563  1.00 40.83
ATOM    332  CA  ALA A  42     -49.833  -1.392  53.410  1.00 38.19
ATOM    333  C   ALA A  42     -48.598  -1.942  52.666  1.00 41.95
ATOM    334  O   ALA A  42     -47.547  -1.298  52.600  1.00 44.96
ATOM    335  CB  ALA A  42     -50.060  -2.113  54.719  1.00 34.20
ATOM    336  N   TYR A  43     -48.727  -3.122  52.078  1.00 43.48
";

#[test]
fn hand_checked_bonds_of_two_alanines() {
    let m = load_molecule(&write("ala.pdb", ALA_ALA.as_bytes())).unwrap();
    let el: String = m.atoms.iter().map(|a| a.element.symbol()).collect();
    assert_eq!(el, "CNCCOCNCCOCN");
    // Indices: 0 C40, 1 N41, 2 CA41, 3 C41, 4 O41, 5 CB41, 6 N42, 7 CA42, 8 C42, 9 O42, 10 CB42, 11 N43.
    // The peptide bonds C40-N41, C41-N42, C42-N43; N-CA, CA-C, C=O, CA-CB in each alanine.
    let want: Vec<[u32; 2]> = vec![[0, 1], [1, 2], [2, 3], [2, 5], [3, 4], [3, 6], [6, 7], [7, 8], [7, 10], [8, 9], [8, 11]];
    assert_eq!(m.bonds, want);
    assert_eq!(m.residue_count(), 4);
    // The same with CRLF line ends, and with a TER record and a blank line in between.
    let crlf = ALA_ALA.replace("ATOM    331", "TER\n\nATOM    331").replace('\n', "\r\n");
    let m2 = load_molecule(&write("ala-crlf.pdb", crlf.as_bytes())).unwrap();
    assert_eq!(m2.bonds, want);
    assert_eq!(m2.atoms, m.atoms);
}

#[test]
fn conect_only_bonds() {
    // Three atoms: CONECT 1-2 and 1-3; 1-3 is 3 Å apart (no distance bond), 1-2 is 1.5 Å.
    let pdb = "\
HETATM    1  C1  LIG A   1       0.000   0.000   0.000  1.00  0.00           C
HETATM    2  C2  LIG A   1       1.500   0.000   0.000  1.00  0.00           C
HETATM    3  C3  LIG A   1       0.000   3.000   0.000  1.00  0.00           C
HETATM    4  C4  LIG A   1       0.000  -1.500   0.000  1.00  0.00           C
CONECT    1    2    3
CONECT    2    1
CONECT    3    1
CONECT    9    1
END
";
    let p = write("conect.pdb", pdb.as_bytes());
    let m = load_molecule_with(&p, &no_distance()).unwrap();
    assert_eq!(m.bond_source, BondSource::File);
    assert_eq!(m.bonds, vec![[0, 1], [0, 2]]); // serial 9 does not exist: dropped
    let m = load_molecule(&p).unwrap();
    assert_eq!(m.bond_source, BondSource::Distance);
    assert_eq!(m.bonds, vec![[0, 1], [0, 2], [0, 3]]); // distance 0-1, 0-3 plus CONECT 0-2
                                                       // No records and no distance bonding: no bonds.
    let m = load_molecule_with(&write("noconect.pdb", pdb.replace("CONECT", "REMARK").as_bytes()), &no_distance()).unwrap();
    assert_eq!(m.bond_source, BondSource::None);
    assert!(m.bonds.is_empty());
}

#[test]
fn struct_conn_bonds_of_1u19() {
    // covale7: A ASN 3 ND2 (auth 2) - E NAG . C1 (auth A NAG 705), 1.440 Å; disulf1: CYS 110 SG -
    // CYS 187 SG (auth), 2.024 Å. metalc rows (Zn, Hg) are not taken.
    let m = load_molecule_with(&data("1U19.cif"), &no_distance()).unwrap();
    assert_eq!(m.bond_source, BondSource::File);
    let find = |seq: i32, res: &str, name: &str| {
        m.atoms.iter().position(|a| a.chain == "A" && a.residue_seq == seq && a.residue_name == res && a.name == name).unwrap() as u32
    };
    let has = |a: u32, b: u32| m.bonds.contains(&[a.min(b), a.max(b)]);
    assert!(has(find(2, "ASN", "ND2"), find(705, "NAG", "C1")));
    assert!(has(find(110, "CYS", "SG"), find(187, "CYS", "SG")));
    assert!(has(find(0, "ACE", "C"), find(1, "MET", "N")));
    // 19 covale + 2 disulf rows; each resolves (none of their atoms has an altloc here).
    assert_eq!(m.bonds.len(), 21);
    for &[a, b] in &m.bonds {
        let d = m.atoms[a as usize].position.distance(m.atoms[b as usize].position);
        assert!(d < 2.1, "{d}");
    }
}

const ALT_PDB: &str = "\
ATOM      1  N   SER A   5      10.000  10.000  10.000  1.00 10.00           N
ATOM      2  CA ASER A   5      11.000  10.000  10.000  0.30 10.00           C
ATOM      3  CA BSER A   5      11.100  10.000  10.000  0.70 10.00           C
ATOM      4  OG ASER A   5      12.000  10.000  10.000  0.30 10.00           O
ATOM      5  OG BSER A   5      12.100  10.000  10.000  0.70 10.00           O
ATOM      6  C   SER A   5      13.000  10.000  10.000  1.00 10.00           C
";

#[test]
fn altloc_policies() {
    let p = write("alt.pdb", ALT_PDB.as_bytes());
    let first = load_molecule(&p).unwrap();
    assert_eq!(first.atoms.iter().map(|a| a.serial).collect::<Vec<_>>(), [1, 2, 4, 6]);
    let best = load_molecule_with(&p, &MoleculeOptions { altloc: AltLocPolicy::HighestOccupancy, ..Default::default() }).unwrap();
    assert_eq!(best.atoms.iter().map(|a| a.serial).collect::<Vec<_>>(), [1, 3, 5, 6]);
    // The same in mmCIF.
    let cif = cif_atoms(&[
        "ATOM 1 N N . SER A 5 10.0 10.0 10.0 1.00 1",
        "ATOM 2 C CA A SER A 5 11.0 10.0 10.0 0.30 1",
        "ATOM 3 C CA B SER A 5 11.1 10.0 10.0 0.70 1",
        "ATOM 4 O OG A SER A 5 12.0 10.0 10.0 0.30 1",
        "ATOM 5 O OG B SER A 5 12.1 10.0 10.0 0.70 1",
    ]);
    let p = write("alt.cif", cif.as_bytes());
    assert_eq!(load_molecule(&p).unwrap().atoms.iter().map(|a| a.serial).collect::<Vec<_>>(), [1, 2, 4]);
    let best = load_molecule_with(&p, &MoleculeOptions { altloc: AltLocPolicy::HighestOccupancy, ..Default::default() }).unwrap();
    assert_eq!(best.atoms.iter().map(|a| a.serial).collect::<Vec<_>>(), [1, 3, 5]);
    // 3pqr: the 23 altloc pairs are 0.50/0.50, so HighestOccupancy keeps the first (A) of each.
    let a = load("3pqr.pdb");
    let b = load_molecule_with(&data("3pqr.pdb"), &MoleculeOptions { altloc: AltLocPolicy::HighestOccupancy, ..Default::default() }).unwrap();
    assert_eq!(a.atoms, b.atoms);
}

/// A minimal mmCIF with `_atom_site` rows of the columns
/// group_PDB id type_symbol label_atom_id label_alt_id label_comp_id auth_asym_id auth_seq_id Cartn_x Cartn_y Cartn_z occupancy pdbx_PDB_model_num.
fn cif_atoms(rows: &[&str]) -> String {
    let mut s = String::from("data_TEST\n#\nloop_\n");
    for c in [
        "group_PDB",
        "id",
        "type_symbol",
        "label_atom_id",
        "label_alt_id",
        "label_comp_id",
        "auth_asym_id",
        "auth_seq_id",
        "Cartn_x",
        "Cartn_y",
        "Cartn_z",
        "occupancy",
        "pdbx_PDB_model_num",
    ] {
        s += &format!("_atom_site.{c}\n");
    }
    for r in rows {
        s += r;
        s.push('\n');
    }
    s + "#\n"
}

#[test]
fn model_selection() {
    let pdb = "\
MODEL        1
ATOM      1  CA  GLY A   1       1.000   0.000   0.000  1.00  0.00           C
ENDMDL
MODEL        2
ATOM      1  CA  GLY A   1       2.000   0.000   0.000  1.00  0.00           C
ATOM      2  O   HOH A   2       9.000   0.000   0.000  1.00  0.00           O
ENDMDL
END
";
    let p = write("models.pdb", pdb.as_bytes());
    // Later models are frames of the first (issue 26): models of other atoms are refused by
    // default, naming the line; asking for one model reads that model alone.
    let e = err(load_molecule(&p));
    assert!(e.to_string().contains("models.pdb") && e.to_string().contains("line 6"), "{e}");
    let m = load_molecule_with(&p, &MoleculeOptions { model: Some(1), ..Default::default() }).unwrap();
    assert_eq!((m.model_count, m.atoms.len(), m.atoms[0].position.x), (2, 1, 1.0));
    let m = load_molecule_with(&p, &MoleculeOptions { model: Some(2), ..Default::default() }).unwrap();
    assert_eq!((m.atoms.len(), m.atoms[0].position.x), (2, 2.0));
    let e = err(load_molecule_with(&p, &MoleculeOptions { model: Some(3), ..Default::default() }));
    assert!(e.to_string().contains("model 3") && e.to_string().contains("models.pdb"), "{e}");

    let cif = cif_atoms(&["ATOM 1 C CA . GLY A 1 1.0 0 0 1 1", "ATOM 2 C CA . GLY A 1 2.0 0 0 1 2", "HETATM 3 O O . HOH A 2 9.0 0 0 1 2"]);
    let p = write("models.cif", cif.as_bytes());
    let e = err(load_molecule(&p));
    assert!(e.to_string().contains("models.cif") && e.to_string().contains("_atom_site row 3"), "{e}");
    let m = load_molecule_with(&p, &MoleculeOptions { model: Some(1), ..Default::default() }).unwrap();
    assert_eq!((m.model_count, m.atoms.len(), m.atoms[0].position.x), (2, 1, 1.0));
    let m = load_molecule_with(&p, &MoleculeOptions { model: Some(2), ..Default::default() }).unwrap();
    assert_eq!((m.atoms.len(), m.atoms[0].position.x, m.atoms[1].hetero), (2, 2.0, true));
    let e = err(load_molecule_with(&p, &MoleculeOptions { model: Some(7), ..Default::default() }));
    assert!(e.to_string().contains("model 7") && e.to_string().contains("models.cif"), "{e}");
    // A file without MODEL records is model 1.
    assert!(load_molecule_with(&data("3pqr.pdb"), &MoleculeOptions { model: Some(1), ..Default::default() }).is_ok());
}

#[test]
fn mmcif_tokenizer_edge_cases_in_a_file() {
    // Quotes inside values (O5' unquoted, "O5'" in double quotes, 'a'b' closed only before a
    // space), a ';' text field, '.' and '?' as missing values, columns in an unusual order,
    // CRLF line ends and comments.
    let cif = "data_EDGE\r\n\
_struct.title\r\n\
;A title with 'quotes' and\r\n\
\x20# not a comment\r\n\
;\r\n\
_struct.pdbx_descriptor 'it's fine'\r\n\
loop_\r\n\
_atom_site.Cartn_z\r\n\
_atom_site.Cartn_y\r\n\
_atom_site.Cartn_x\r\n\
_atom_site.label_atom_id\r\n\
_atom_site.label_comp_id\r\n\
_atom_site.label_asym_id\r\n\
_atom_site.label_seq_id\r\n\
_atom_site.type_symbol\r\n\
_atom_site.B_iso_or_equiv\r\n\
_atom_site.occupancy\r\n\
_atom_site.pdbx_PDB_ins_code\r\n\
3.0 2.0 1.0 O5' A B 7 O ? . ? # a comment after a row\r\n\
3.5 2.0 1.0 \"O5'\" A B 7 O 12.5 0.5 A\r\n\
4.5 2.0 1.0 'a'b' A B 7 . . . .\r\n\
";
    let m = load_molecule(&write("edge.cif", cif.as_bytes())).unwrap();
    assert_eq!(m.atoms.len(), 3);
    let a = &m.atoms[0];
    assert_eq!((a.name.as_str(), a.residue_name.as_str(), a.chain.as_str(), a.residue_seq), ("O5'", "A", "B", 7));
    assert!(close(a.position, Vec3::new(1.0, 2.0, 3.0)));
    assert_eq!((a.b_factor, a.occupancy, a.insertion_code, a.hetero), (0.0, 1.0, ' ', false)); // defaults for ? and .
    assert_eq!((m.atoms[1].name.as_str(), m.atoms[1].b_factor, m.atoms[1].occupancy, m.atoms[1].insertion_code), ("O5'", 12.5, 0.5, 'A'));
    // 'a'b' is the value a'b.
    assert_eq!(m.atoms[2].name, "a'b");
    // Label ids are used when author ids are missing; the serial is the row number without `id`.
    assert_eq!(m.atoms[2].serial, 3);

    let block = mmcif::parse_first_block(cif.as_bytes()).unwrap();
    let s = block.category("struct").unwrap();
    assert_eq!(s.str(0, s.column("title")), Some(&b"A title with 'quotes' and\r\n # not a comment"[..]));
    assert_eq!(s.str(0, s.column("pdbx_descriptor")), Some(&b"it's fine"[..]));
}

/// A hand-written mmCIF with five operators (1-3 rotations about z by 90°, 180°, 270°, 4-5
/// translations along x by 10 and 20) and the assemblies `(1-3)(4-5)`, `1,2` and `(5)` on label
/// asyms mapped to author chains.
const ASSEMBLY_CIF: &str = "data_ASM
loop_
_atom_site.group_PDB
_atom_site.id
_atom_site.type_symbol
_atom_site.label_atom_id
_atom_site.label_comp_id
_atom_site.label_asym_id
_atom_site.auth_asym_id
_atom_site.label_seq_id
_atom_site.auth_seq_id
_atom_site.Cartn_x
_atom_site.Cartn_y
_atom_site.Cartn_z
ATOM 1 C CA GLY A X 1 1 1.0 0.0 0.0
HETATM 2 ZN ZN ZN B X . 101 0.0 5.0 0.0
HETATM 3 O O HOH C Y . 201 0.0 9.0 0.0
#
loop_
_pdbx_struct_assembly_gen.assembly_id
_pdbx_struct_assembly_gen.oper_expression
_pdbx_struct_assembly_gen.asym_id_list
1 '(1-3)(4-5)' A,B
2 1,2 A,B,C
2 '(5)' C
#
loop_
_pdbx_struct_oper_list.id
_pdbx_struct_oper_list.type
_pdbx_struct_oper_list.matrix[1][1]
_pdbx_struct_oper_list.matrix[1][2]
_pdbx_struct_oper_list.matrix[1][3]
_pdbx_struct_oper_list.vector[1]
_pdbx_struct_oper_list.matrix[2][1]
_pdbx_struct_oper_list.matrix[2][2]
_pdbx_struct_oper_list.matrix[2][3]
_pdbx_struct_oper_list.vector[2]
_pdbx_struct_oper_list.matrix[3][1]
_pdbx_struct_oper_list.matrix[3][2]
_pdbx_struct_oper_list.matrix[3][3]
_pdbx_struct_oper_list.vector[3]
1 'point symmetry operation' 0 -1 0 0 1 0 0 0 0 0 1 0
2 'point symmetry operation' -1 0 0 0 0 -1 0 0 0 0 1 0
3 'point symmetry operation' 0 1 0 0 -1 0 0 0 0 0 1 0
4 'transform to point frame' 1 0 0 10 0 1 0 0 0 0 1 0
5 'transform to point frame' 1 0 0 20 0 1 0 0 0 0 1 0
";

#[test]
fn assembly_operator_products() {
    let m = load_molecule(&write("asm.cif", ASSEMBLY_CIF.as_bytes())).unwrap();
    assert_eq!(m.assemblies.len(), 2);
    let a = &m.assemblies[0];
    assert_eq!(a.id, "1");
    assert_eq!(a.parts.len(), 1);
    assert_eq!(a.parts[0].chains, ["X"]); // label asyms A, B are both author chain X
                                          // (1-3)(4-5): M1·M4, M1·M5, M2·M4, M2·M5, M3·M4, M3·M5 (the right factor applies first): the
                                          // origin goes to R_i (t_j, 0, 0). R1 (90°) maps x to y, R2 (180°) x to -x, R3 (270°) x to -y.
    let want = [(0.0, 10.0), (0.0, 20.0), (-10.0, 0.0), (-20.0, 0.0), (0.0, -10.0), (0.0, -20.0)];
    assert_eq!(a.operators.len(), 6);
    for (op, (x, y)) in a.operators.iter().zip(want) {
        assert!(close(op.transform_point3(Vec3::ZERO), Vec3::new(x, y, 0.0)), "{op:?} should move the origin to ({x}, {y}, 0)");
    }
    // Assembly 2: two rows, one part each, the operators of both in order.
    let b = &m.assemblies[1];
    assert_eq!(b.parts.len(), 2);
    assert_eq!(b.parts[0].chains, ["X", "Y"]);
    assert_eq!(b.parts[1].chains, ["Y"]);
    assert_eq!(b.parts[0].operators.len(), 2);
    assert_eq!(b.operators.len(), 3);
    assert!(close(b.operators[2].transform_point3(Vec3::ZERO), Vec3::new(20.0, 0.0, 0.0)));
    // Zinc: "ZN" type symbol, HETATM, label_seq_id '.', author number 101.
    assert_eq!((m.atoms[1].element.symbol(), m.atoms[1].hetero, m.atoms[1].residue_seq), ("Zn", true, 101));

    // An operator that is not in the list, and a range that is too long: the file loads (issue
    // 32: only the assembly that uses the expression is refused, when it is asked for), assembly
    // 2 still builds, and asking for assembly 1 is an error naming the file and the operator.
    for (bad, what) in [("'(1-3)(4-6)'", "operator \"6\""), ("'(1-100000000)'", "longer than 100000")] {
        let p = write("asm-bad.cif", ASSEMBLY_CIF.replace("'(1-3)(4-5)'", bad).as_bytes());
        let m = load_molecule(&p).unwrap_or_else(|e| panic!("{bad}: {e}"));
        assert_eq!(m.assembly_operators(Some("2")).map(|o| o.len()), Ok(3), "{bad}");
        let e = m.assembly_operators(Some("1")).expect_err(bad);
        assert!(e.contains(what) && e.contains("asm-bad.cif") && e.contains("assembly \"1\""), "{e}");
        assert!(!e.contains('\n') && e.len() < 300, "{e}");
    }
}

#[test]
fn bad_input_is_an_error_naming_the_file() {
    let line = "ATOM      1  N   MET A   1     -68.369 -25.337  40.428  1.00 94.93           N\n";
    let cases: Vec<(&str, Vec<u8>, &str)> = vec![
        ("truncated.pdb", line.as_bytes()[..40].to_vec(), "truncated"),
        ("nan.pdb", line.replace("-25.337", "  abc  ").into_bytes(), "not a number"),
        ("empty.pdb", b"HEADER    NOTHING\nEND\n".to_vec(), "no atoms"),
        ("empty.cif", b"data_x\n_entry.id x\n".to_vec(), "no atoms"),
        ("noatoms.cif", cif_atoms(&[]).into_bytes(), "no atoms"),
        ("badnum.cif", cif_atoms(&["ATOM 1 C CA . GLY A 1 1.0 x 0 1 1"]).into_bytes(), "not a number"),
        ("cut.cif", cif_atoms(&["ATOM 1 C CA . GLY A 1 1.0 0 0 1"]).into_bytes(), "not a whole number of rows"),
        ("text.cif", b"data_x\n_a.b\n;never closed\n".to_vec(), "never closed"),
        ("quote.cif", b"data_x\n_a.b 'open\n".to_vec(), "not closed"),
        ("nodata.cif", b"_a.b c\n".to_vec(), "data_"),
        ("binary.pdb", vec![0u8, 159, 146, 150, b'\n', 255, 254], "no atoms"),
    ];
    for (name, bytes, what) in cases {
        let p = write(name, &bytes);
        let e = err(load_molecule(&p));
        assert_eq!(e.path, p);
        assert!(e.to_string().contains(name) && e.to_string().contains(what), "{name}: {e}");
    }
    assert!(matches!(err(load_molecule(&write("t.pdb", &line.as_bytes()[..40]))).kind, LoadErrorKind::Truncated(_)));
    // Not a regular file, a directory, a missing file, an unknown format.
    let e = err(load_molecule(Path::new("/dev/zero")));
    assert!(e.to_string().contains("/dev/zero") && e.to_string().contains("regular file"), "{e}");
    let e = err(load_molecule(&std::env::temp_dir()));
    assert!(e.to_string().contains("regular file"), "{e}");
    let missing = tmp("missing.pdb");
    let e = err(load_molecule(&missing));
    assert!(matches!(e.kind, LoadErrorKind::Io(_)) && e.path == missing, "{e}");
    let e = err(load_molecule(&write("notes.txt", b"hello\nworld\n")));
    assert!(e.to_string().contains("notes.txt") && e.to_string().contains("not a molecule file"), "{e}");
}

#[test]
fn gzip_and_content_sniffing() {
    let raw = std::fs::read(data("3pqr.pdb")).unwrap();
    let mut gz = flate2::write::GzEncoder::new(Vec::new(), flate2::Compression::fast());
    gz.write_all(&raw).unwrap();
    let p = write("3pqr.pdb.gz", &gz.finish().unwrap());
    let m = load_molecule(&p).unwrap();
    assert_eq!(m.name, "3pqr");
    assert_eq!(m.atoms, load("3pqr.pdb").atoms);
    // No known extension: the content decides.
    let cif = write("1u19.txt", &std::fs::read(data("1U19.cif")).unwrap());
    assert_eq!(load_molecule(&cif).unwrap().atoms.len(), 5948);
    let pdb = write("3pqr.dat", &raw);
    assert_eq!(load_molecule(&pdb).unwrap().atoms.len(), 2881);
}

#[test]
fn mutated_inputs_never_panic() {
    // Cut and corrupt the real files at pseudo-random places: every result is Ok or a LoadError.
    let files: Vec<(&str, Vec<u8>)> = ["3pqr.pdb", "3ek3.cif"].iter().map(|f| (*f, std::fs::read(data(f)).unwrap())).collect();
    let mut s = 0x9E3779B97F4A7C15u64;
    let mut rnd = |n: usize| {
        s ^= s << 13;
        s ^= s >> 7;
        s ^= s << 17;
        (s % n as u64) as usize
    };
    let noise = [b'\'', b'"', b';', b'\n', b'(', b')', b'-', b'.', b'?', b'#', b' ', b'1', b'A', 0xff];
    for (name, bytes) in &files {
        let ext = name.rsplit('.').next().unwrap();
        for i in 0..60 {
            let mut b = bytes.clone();
            match i % 3 {
                0 => b.truncate(rnd(b.len())),
                1 => {
                    for _ in 0..20 {
                        let k = rnd(b.len());
                        b[k] = noise[rnd(noise.len())];
                    }
                }
                _ => {
                    let k = rnd(b.len());
                    b.drain(k..(k + rnd(2000)).min(b.len()));
                }
            }
            let opts = MoleculeOptions { model: if i % 5 == 0 { Some(2) } else { None }, ..Default::default() };
            let r = match ext {
                "pdb" => vrt_core::molecule::pdb::parse_pdb(&b, "m", &opts),
                _ => mmcif::parse_mmcif(&b, "m", &opts),
            };
            if let Ok(m) = r {
                assert!(!m.atoms.is_empty());
                assert!(m.bonds.iter().all(|p| p[0] < p[1] && (p[1] as usize) < m.atoms.len()));
            }
        }
    }
}
