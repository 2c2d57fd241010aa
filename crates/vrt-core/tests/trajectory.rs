//! Trajectories (issue 26 item 6): XTC and DCD files written here with known coordinates read
//! back (XTC within its precision, DCD exactly), multi-model PDB and mmCIF files and multi-frame
//! GRO files are frames of one molecule, and every mismatch is refused naming the files.

use std::path::{Path, PathBuf};

use glam::Vec3;
use vrt_core::molecule::trajectory::{dcd, xtc, Frame, PeriodicBox, Trajectory, TrajectoryError};
use vrt_core::molecule::{load_molecule, Atom, Element, Molecule};

fn tmp(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("vrt-trajectory-{}", std::process::id()));
    std::fs::create_dir_all(&d).unwrap();
    d.join(name)
}

/// Atom `i` of frame `f`: a known position (Å) that moves with the frame.
fn known(i: usize, f: usize) -> Vec3 {
    let t = i as f32 * 0.37 + f as f32 * 0.11;
    Vec3::new(10.0 * t.sin() + i as f32 * 0.05, 8.0 * (1.3 * t).cos() - 3.0, 0.5 * i as f32 - 0.25 * f as f32)
}

fn frames(atoms: usize, count: usize, with_box: bool) -> Vec<Frame> {
    (0..count)
        .map(|f| Frame {
            positions: (0..atoms).map(|i| known(i, f)).collect(),
            periodic_box: with_box.then(|| PeriodicBox::orthorhombic(Vec3::new(40.0 + f as f32, 45.0, 50.0))),
            time_ps: Some(2.0 * f as f32),
        })
        .collect()
}

fn topology(atoms: usize, file: &str) -> Molecule {
    let mut m = Molecule::from_atoms("top", (0..atoms).map(|i| Atom::new(known(i, 0) + Vec3::splat(100.0), Element::C)).collect(), Vec::new());
    m.source = Some(PathBuf::from(file));
    m
}

#[test]
fn xtc_reads_back_within_its_precision() {
    // 5 atoms are stored uncompressed (<= 9), 300 compressed at precision 1000 (0.001 nm).
    for (atoms, tol) in [(5usize, 1e-5f32), (300, 0.5 * 0.01 + 1e-4)] {
        let path = tmp(&format!("known-{atoms}.xtc"));
        let written = frames(atoms, 4, true);
        xtc::write_xtc(&path, &written, 1000.0).unwrap();
        let mut m = topology(atoms, "top.pdb");
        m.attach_trajectory(&path).unwrap();
        assert_eq!(m.frame_count(), 4);
        for (f, w) in written.iter().enumerate() {
            m.set_frame(f).unwrap();
            let worst = m.atoms.iter().zip(&w.positions).map(|(a, p)| (a.position - *p).abs().max_element()).fold(0.0, f32::max);
            assert!(worst <= tol, "{atoms} atoms, frame {f}: worst error {worst} Å > {tol} Å");
            let b = m.periodic_box.expect("the XTC box is read");
            assert!((b.lengths() - w.periodic_box.unwrap().lengths()).abs().max_element() < 1e-3, "frame {f} box {:?}", b.lengths());
        }
        let t = m.trajectory.as_ref().unwrap();
        assert_eq!(t.frame(3).unwrap().time_ps, Some(6.0));
    }
}

#[test]
fn trajectory_atom_count_mismatch_is_refused_naming_both_files() {
    let path = tmp("count.xtc");
    xtc::write_xtc(&path, &frames(20, 2, false), 1000.0).unwrap();
    let mut m = topology(19, "topology-19.pdb");
    let e = m.attach_trajectory(&path).unwrap_err();
    assert!(matches!(e, TrajectoryError::AtomCount { trajectory_atoms: 20, topology_atoms: 19, .. }), "{e:?}");
    let msg = e.to_string();
    assert!(msg.contains("count.xtc") && msg.contains("topology-19.pdb") && msg.contains("20") && msg.contains("19"), "{msg}");
    // The molecule is left as it was.
    assert!(m.trajectory.is_none() && m.atoms[0].position == known(0, 0) + Vec3::splat(100.0));

    let dpath = tmp("count.dcd");
    dcd::write_dcd(&dpath, &frames(20, 2, false), false, false).unwrap();
    let e = m.attach_trajectory(&dpath).unwrap_err().to_string();
    assert!(e.contains("count.dcd") && e.contains("topology-19.pdb"), "{e}");
}

#[test]
fn dcd_round_trip_both_byte_orders_with_unit_cell() {
    for (big, cell) in [(false, true), (true, true), (false, false), (true, false)] {
        let path = tmp(&format!("rt-{big}-{cell}.dcd"));
        let written = frames(57, 5, true);
        dcd::write_dcd(&path, &written, big, cell).unwrap();
        let t = Trajectory::open(&path, Path::new("top.pdb"), 57).unwrap();
        assert_eq!((t.frame_count(), t.atom_count()), (5, 57));
        for (f, w) in written.iter().enumerate() {
            let r = t.frame(f).unwrap();
            assert_eq!(r.positions, w.positions, "big endian {big}, unit cell {cell}, frame {f}: DCD stores f32 exactly");
            match (cell, r.periodic_box) {
                (true, Some(b)) => assert!((b.lengths() - w.periodic_box.unwrap().lengths()).abs().max_element() < 1e-4),
                (false, None) => {}
                other => panic!("box {other:?}"),
            }
        }
    }
}

#[test]
fn truncated_and_out_of_range_frames_are_errors_naming_file_and_frame() {
    let written = frames(40, 3, true);
    for ext in ["dcd", "xtc"] {
        let path = tmp(&format!("cut.{ext}"));
        if ext == "dcd" {
            dcd::write_dcd(&path, &written, false, true).unwrap();
        } else {
            xtc::write_xtc(&path, &written, 1000.0).unwrap();
        }
        let len = std::fs::metadata(&path).unwrap().len();
        let bytes = std::fs::read(&path).unwrap();
        std::fs::write(&path, &bytes[..len as usize - 30]).unwrap();
        let t = Trajectory::open(&path, Path::new("top.pdb"), 40).unwrap();
        assert_eq!(t.frame_count(), 3, "{ext}: the cut frame is counted");
        assert!(t.frame(1).is_ok(), "{ext}: frames before the cut read");
        let e = t.frame(2).unwrap_err();
        assert!(matches!(e, TrajectoryError::Truncated { frame: 2, .. }), "{ext}: {e:?}");
        assert!(e.to_string().contains(&format!("cut.{ext}")) && e.to_string().contains("frame 2"), "{e}");
        let e = t.frame(3).unwrap_err();
        assert!(matches!(e, TrajectoryError::OutOfRange { frame: 3, count: 3, .. }), "{e:?}");
        assert!(e.to_string().contains(&format!("cut.{ext}")), "{e}");
    }
    let mut m = topology(3, "static.pdb");
    assert!(m.set_frame(0).is_ok());
    assert!(m.set_frame(1).unwrap_err().to_string().contains("static.pdb"));
}

#[test]
fn cache_stays_bounded() {
    let path = tmp("cache.dcd");
    dcd::write_dcd(&path, &frames(100, 12, false), false, false).unwrap();
    let t = Trajectory::open(&path, Path::new("top.pdb"), 100).unwrap().with_cache_bytes(3 * 100 * 12);
    assert_eq!(t.cache_capacity(), 3);
    for f in (0..12).chain((0..12).rev()) {
        assert_eq!(t.frame(f).unwrap().positions[7], known(7, f));
        assert!(t.cached_frames() <= 3);
    }
}

fn pdb_atom(serial: usize, name: &str, res: &str, seq: usize, p: Vec3) -> String {
    format!("ATOM  {serial:5} {name:<4} {res:3} A{seq:4}    {:8.3}{:8.3}{:8.3}  1.00  0.00           {}\n", p.x, p.y, p.z, &name[..1])
}

fn multi_model_pdb(models: usize, atoms: usize, last_atoms: usize, rename_last: bool) -> String {
    let mut s = String::from("HEADER    TEST\n");
    for m in 0..models {
        s += &format!("MODEL     {:4}\n", m + 1);
        let n = if m + 1 == models { last_atoms } else { atoms };
        for i in 0..n {
            let name = if rename_last && m + 1 == models && i == 2 { "OXT" } else { ["N", "CA", "C", "O"][i % 4] };
            s += &pdb_atom(i + 1, name, "ALA", i / 4 + 1, known(i, m));
        }
        s += "ENDMDL\n";
    }
    s + "END\n"
}

#[test]
fn multi_model_pdb_models_are_frames() {
    let path = tmp("models.pdb");
    std::fs::write(&path, multi_model_pdb(3, 8, 8, false)).unwrap();
    let mut m = load_molecule(&path).unwrap();
    assert_eq!((m.frame_count(), m.atoms.len(), m.model_count), (3, 8, 3));
    let bonds = m.bonds.clone();
    for f in [2usize, 0, 1] {
        m.set_frame(f).unwrap();
        for (i, a) in m.atoms.iter().enumerate() {
            assert!((a.position - known(i, f)).abs().max_element() <= 0.0005 + 1e-5, "frame {f} atom {i}");
        }
    }
    assert_eq!(m.bonds, bonds, "bonds are the topology's");
    // Asking for a model keeps the old behaviour: that model, no frames.
    let one = vrt_core::molecule::load_molecule_with(&path, &vrt_core::molecule::MoleculeOptions { model: Some(2), ..Default::default() }).unwrap();
    assert_eq!(one.frame_count(), 1);
    assert!((one.atoms[3].position - known(3, 1)).length() < 1e-3);

    std::fs::write(&path, multi_model_pdb(3, 8, 7, false)).unwrap();
    let e = load_molecule(&path).unwrap_err().to_string();
    assert!(e.contains("models.pdb") && e.contains("line 22") && e.contains("7 atoms") && e.contains("8"), "{e}");
    std::fs::write(&path, multi_model_pdb(2, 8, 8, true)).unwrap();
    let e = load_molecule(&path).unwrap_err().to_string();
    assert!(e.contains("models.pdb") && e.contains("line 15") && e.contains("OXT"), "{e}");
}

#[test]
fn multi_model_mmcif_models_are_frames() {
    let mut s = String::from("data_test\nloop_\n_atom_site.group_PDB\n_atom_site.id\n_atom_site.type_symbol\n_atom_site.label_atom_id\n_atom_site.label_comp_id\n_atom_site.label_asym_id\n_atom_site.label_seq_id\n_atom_site.Cartn_x\n_atom_site.Cartn_y\n_atom_site.Cartn_z\n_atom_site.pdbx_PDB_model_num\n");
    for m in 0..2 {
        for i in 0..6 {
            let p = known(i, m);
            s += &format!("ATOM {} C {} GLY A {} {:.3} {:.3} {:.3} {}\n", m * 6 + i + 1, ["N", "CA", "C"][i % 3], i / 3 + 1, p.x, p.y, p.z, m + 1);
        }
    }
    let path = tmp("models.cif");
    std::fs::write(&path, &s).unwrap();
    let mut m = load_molecule(&path).unwrap();
    assert_eq!((m.frame_count(), m.atoms.len()), (2, 6));
    m.set_frame(1).unwrap();
    assert!((m.atoms[4].position - known(4, 1)).abs().max_element() < 1e-3);
    // One atom fewer in model 2: refused naming the row.
    let cut: String = s.lines().filter(|l| !l.starts_with("ATOM 12 ")).map(|l| format!("{l}\n")).collect();
    std::fs::write(&path, cut).unwrap();
    let e = load_molecule(&path).unwrap_err().to_string();
    assert!(e.contains("models.cif") && e.contains("_atom_site row") && e.contains("5 atoms"), "{e}");
}

fn gro_frame(atoms: usize, f: usize, title: &str) -> String {
    let mut s = format!("{title}\n{atoms:5}\n");
    for i in 0..atoms {
        let p = known(i, f) / 10.0;
        let (res, name) = if i == atoms - 1 { ("NA", "NA") } else { ("SOL", ["OW", "HW1", "HW2"][i % 3]) };
        s += &format!("{:5}{:<5}{:>5}{:5}{:8.3}{:8.3}{:8.3}\n", i / 3 + 1, res, name, i + 1, p.x, p.y, p.z);
    }
    s + "   4.00000   4.50000   5.00000\n"
}

#[test]
fn gro_reads_atoms_box_and_frames() {
    let path = tmp("water.gro");
    std::fs::write(&path, gro_frame(7, 0, "water t= 0.0") + &gro_frame(7, 1, "water t= 1.0")).unwrap();
    let mut m = load_molecule(&path).unwrap();
    assert_eq!((m.atoms.len(), m.frame_count()), (7, 2));
    assert_eq!(m.atoms[0].element, Element::O);
    assert_eq!(m.atoms[1].element, Element::H);
    assert_eq!(m.atoms[6].element.symbol(), "Na");
    assert_eq!(m.atoms[0].residue_name, "SOL");
    let b = m.periodic_box.unwrap();
    assert!((b.lengths() - Vec3::new(40.0, 45.0, 50.0)).abs().max_element() < 1e-4);
    for (i, a) in m.atoms.iter().enumerate() {
        assert!((a.position - known(i, 0)).abs().max_element() <= 0.005 + 1e-4, "atom {i}");
    }
    m.set_frame(1).unwrap();
    assert!((m.atoms[5].position - known(5, 1)).abs().max_element() <= 0.005 + 1e-4);
    // GRO as the topology of a DCD.
    let d = tmp("water.dcd");
    dcd::write_dcd(&d, &frames(7, 3, true), false, true).unwrap();
    m.attach_trajectory(&d).unwrap();
    assert_eq!(m.frame_count(), 3);
    m.set_frame(2).unwrap();
    assert_eq!(m.atoms[3].position, known(3, 2));
    // A frame with fewer atoms and a cut file are refused with the line.
    std::fs::write(&path, gro_frame(7, 0, "a") + &gro_frame(6, 1, "b")).unwrap();
    let e = load_molecule(&path).unwrap_err().to_string();
    assert!(e.contains("water.gro") && e.contains("line 12") && e.contains("6 atoms"), "{e}");
    let cut = gro_frame(7, 0, "a");
    std::fs::write(&path, &cut[..cut.len() - 60]).unwrap();
    let e = load_molecule(&path).unwrap_err().to_string();
    assert!(e.contains("water.gro") && e.contains("line 2"), "{e}");
}

#[test]
fn scene_file_keys_attach_the_trajectory_pick_the_frame_and_draw_the_box() {
    let d = tmp("scene");
    std::fs::create_dir_all(&d).unwrap();
    std::fs::write(d.join("top.gro"), gro_frame(7, 0, "top")).unwrap();
    dcd::write_dcd(&d.join("traj.dcd"), &frames(7, 4, true), false, true).unwrap();
    let toml = "[[molecules]]\nfile = \"top.gro\"\ntrajectory = \"traj.dcd\"\nframe = 3\nperiodic_box = true\n";
    std::fs::write(d.join("scene.toml"), toml).unwrap();
    let s = vrt_core::scene_file::load_scene(&d.join("scene.toml")).unwrap();
    let m = &s.molecules[0];
    assert_eq!((m.frame, m.frame_count()), (3, 4));
    assert_eq!(m.atoms[2].position, known(2, 3));
    assert!((m.periodic_box.unwrap().lengths().x - 43.0).abs() < 1e-3, "frame 3's box");
    assert_eq!(s.meshes.len(), 1, "the box mesh");
    assert_eq!(s.meshes[0].triangle_count(), 96);
    let (lo, hi) = s.meshes[0].bounds().unwrap();
    assert!(lo.min_element() < 0.0 && (hi - Vec3::new(43.0, 45.0, 50.0)).abs().max_element() < 0.2, "{lo} {hi}");
    // Saved and read back: the same keys, no mesh entry for the box.
    let text = vrt_core::scene_file::scene_to_string(&s, &d, &d.join("scene.toml")).unwrap();
    assert!(text.contains("trajectory = \"traj.dcd\"") && text.contains("frame = 3") && text.contains("periodic_box = true"), "{text}");
    assert!(!text.contains("[[meshes]]"), "{text}");
    std::fs::write(d.join("again.toml"), &text).unwrap();
    let again = vrt_core::scene_file::load_scene(&d.join("again.toml")).unwrap();
    assert_eq!((again.molecules[0].frame, again.meshes.len()), (3, 1));
    // A frame out of range names the molecule entry and the trajectory.
    std::fs::write(d.join("bad.toml"), toml.replace("frame = 3", "frame = 4")).unwrap();
    let e = vrt_core::scene_file::load_scene(&d.join("bad.toml")).unwrap_err().to_string();
    assert!(e.contains("traj.dcd") && e.contains("frame 4") && e.contains("molecule 0"), "{e}");
    let info = vrt_core::molecule::trajectory::describe_trajectory(&d.join("traj.dcd")).unwrap();
    assert!(info.contains("DCD") && info.contains("frames: 4, atoms: 7") && info.contains("40.00 x 45.00 x 50.00"), "{info}");
}
