//! Regression tests of issue 32: inputs that describe big work (generated here: small files,
//! or scenes made in memory, never big files in the repository) are refused from their counts
//! within 2 s with the stated message, or load with the stated warning; messages are one short
//! line naming the file, key or operator. Memory: every test asserts that the peak resident
//! size of the whole test process (`VmHWM`, all tests of this file running together) stays
//! under 500 MB, which bounds each of them.

use std::io::Write;
use std::path::PathBuf;
use std::time::{Duration, Instant};

use glam::{Mat4, Vec3};
use vrt_core::accel::budget::{check_scene_budget, BudgetError, BufferLimits};
use vrt_core::accel::{AccelError, SceneAccel};
use vrt_core::molecule::bonds::MAX_BONDS_PER_ATOM;
use vrt_core::molecule::{load_molecule, ColorBy, Representation, Selection, Style};
use vrt_core::scene_warnings::scene_warnings;
use vrt_core::{LoadErrorKind, Scene};

fn tmp(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("vrt-robust-molecules-{}", std::process::id()));
    std::fs::create_dir_all(&d).unwrap();
    d.join(name)
}

fn write(name: &str, bytes: &[u8]) -> PathBuf {
    let p = tmp(name);
    std::fs::write(&p, bytes).unwrap();
    p
}

/// Peak resident set of this process in bytes (Linux; 0 elsewhere).
fn peak_rss() -> u64 {
    let s = std::fs::read_to_string("/proc/self/status").unwrap_or_default();
    s.lines().find_map(|l| l.strip_prefix("VmHWM:")).and_then(|v| v.trim().trim_end_matches("kB").trim().parse::<u64>().ok()).map_or(0, |kb| kb * 1024)
}

/// Runs `f`, asserting it takes under `limit` and that the process peak stays under 500 MB.
fn bounded<T>(what: &str, limit: Duration, f: impl FnOnce() -> T) -> T {
    let t = Instant::now();
    let out = f();
    let took = t.elapsed();
    assert!(took < limit, "{what}: took {took:?}, more than {limit:?}");
    let rss = peak_rss();
    assert!(rss < 500 << 20, "{what}: peak RSS {} MB", rss >> 20);
    out
}

const TWO_S: Duration = Duration::from_secs(2);

/// One line of at most about 300 characters.
fn short_line(msg: &str) {
    assert!(!msg.contains('\n') && msg.chars().count() <= 320, "{} characters: {}", msg.chars().count(), &msg[..msg.len().min(600)]);
}

fn pdb_atom(serial: usize, p: Vec3) -> String {
    format!("ATOM  {:>5}  C   ALA A{:>4}    {:8.3}{:8.3}{:8.3}  1.00  0.00           C\n", serial % 100_000, 1 + serial % 9999, p.x, p.y, p.z)
}

/// An mmCIF with three atoms, `n_ops` identity operators and the given assembly rows.
fn assembly_cif(n_ops: usize, rows: &[(String, &str)]) -> String {
    let mut s = String::from("data_t\nloop_\n_atom_site.group_PDB\n_atom_site.id\n_atom_site.type_symbol\n_atom_site.label_atom_id\n_atom_site.label_comp_id\n_atom_site.label_asym_id\n_atom_site.auth_asym_id\n_atom_site.label_seq_id\n_atom_site.Cartn_x\n_atom_site.Cartn_y\n_atom_site.Cartn_z\n");
    for k in 0..3 {
        s.push_str(&format!("ATOM {} C CA ALA A A 1 {}.0 0.0 0.0\n", k + 1, k * 3));
    }
    s.push_str("loop_\n_pdbx_struct_oper_list.id\n");
    for i in 1..=3 {
        for j in 1..=3 {
            s.push_str(&format!("_pdbx_struct_oper_list.matrix[{i}][{j}]\n"));
        }
        s.push_str(&format!("_pdbx_struct_oper_list.vector[{i}]\n"));
    }
    for k in 1..=n_ops {
        s.push_str(&format!("{k} 1 0 0 0 0 1 0 0 0 0 1 0\n"));
    }
    s.push_str("loop_\n_pdbx_struct_assembly_gen.assembly_id\n_pdbx_struct_assembly_gen.oper_expression\n_pdbx_struct_assembly_gen.asym_id_list\n");
    for (id, e) in rows {
        s.push_str(&format!("{id} '{e}' A\n"));
    }
    s
}

/// 1,000 `pdbx_struct_assembly_gen` rows of `(1-100000)`, each under the per-row cap: counted
/// before expanding. Before: 1e8 matrices, 6.5 GB and an abort.
#[test]
fn assembly_totals_are_capped_before_expanding() {
    // One assembly of 1,000 rows: its first row builds, the second passes the per-assembly cap.
    let rows: Vec<(String, &str)> = (0..1000).map(|_| ("1".to_string(), "(1-100000)")).collect();
    let p = write("asm_one.cif", assembly_cif(100_000, &rows).as_bytes());
    let m = bounded("one assembly", TWO_S, || load_molecule(&p).unwrap());
    let e = m.assembly_operators(Some("1")).expect_err("too many");
    assert!(e.contains("asm_one.cif") && e.contains("more than 100000") && e.contains("row 2"), "{e}");
    short_line(&e);
    // 1,000 assemblies of one row each: the file-wide cap keeps the first five.
    let rows: Vec<(String, &str)> = (1..=1000).map(|k| (k.to_string(), "(1-100000)")).collect();
    let p = write("asm_many.cif", assembly_cif(100_000, &rows).as_bytes());
    let m = bounded("1000 assemblies", TWO_S, || load_molecule(&p).unwrap());
    assert_eq!(m.assemblies.len(), 5);
    assert_eq!(m.assembly_operators(Some("5")).unwrap().len(), 100_000);
    let e = m.assembly_operators(Some("6")).expect_err("past the file's cap");
    assert!(e.contains("asm_many.cif") && e.contains("more than 500000") && e.contains("assembly \"6\""), "{e}");
    short_line(&e);
    // Unknown ids still list the known ones, briefly.
    let e = m.assembly_operators(Some("nope")).expect_err("unknown");
    short_line(&e);
}

/// A singular BIOMT matrix and a singular `pdbx_struct_oper_list` operator: the files load, and
/// asking for the assembly names the file and the operator. Before: "transform is singular"
/// from the BVH build, naming neither.
#[test]
fn singular_operators_name_file_and_operator() {
    let mut pdb = String::from(
        "REMARK 350 BIOMOLECULE: 1\nREMARK 350 APPLY THE FOLLOWING TO CHAINS: A\n\
         REMARK 350   BIOMT1   1  1.000000  0.000000  0.000000        0.00000\n\
         REMARK 350   BIOMT2   1  0.000000  1.000000  0.000000        0.00000\n\
         REMARK 350   BIOMT3   1  0.000000  0.000000  1.000000        0.00000\n\
         REMARK 350   BIOMT1   2  1.000000  0.000000  0.000000        0.00000\n\
         REMARK 350   BIOMT2   2  1.000000  0.000000  0.000000        0.00000\n\
         REMARK 350   BIOMT3   2  0.000000  0.000000  1.000000        0.00000\n",
    );
    pdb.push_str(&pdb_atom(1, Vec3::ZERO));
    let p = write("singular.pdb", pdb.as_bytes());
    let m = load_molecule(&p).expect("loads: no assembly is asked for");
    let e = m.assembly_operators(Some("1")).expect_err("singular");
    assert!(e.contains("singular.pdb") && e.contains("BIOMT operator \"2\"") && e.contains("singular"), "{e}");
    short_line(&e);

    let cif = assembly_cif(2, &[("1".into(), "1"), ("2".into(), "(1,2)")]).replace("\n2 1 0 0 0 0 1 0 0 0 0 1 0\n", "\n2 1 0 0 0 1 0 0 0 0 0 1 0\n");
    let p = write("singular.cif", cif.as_bytes());
    let m = load_molecule(&p).expect("loads");
    assert_eq!(m.assembly_operators(Some("1")).unwrap().len(), 1, "assembly 1 does not use operator 2");
    let e = m.assembly_operators(Some("2")).expect_err("singular");
    assert!(e.contains("singular.cif") && e.contains("operator \"2\"") && e.contains("singular"), "{e}");
    short_line(&e);
}

/// 33 stacks of 366 coincident atoms 1.5 Å apart: the bonds are capped per atom with a
/// warning, and the tree builds at once. Before: 4.4 M bonds and a BVH build past 10 minutes.
#[test]
fn coincident_stacks_bond_and_build_in_bounded_time() {
    let mut text = String::new();
    for s in 0..33 {
        for k in 0..366 {
            text.push_str(&pdb_atom(s * 366 + k + 1, Vec3::new(1.5 * s as f32, 0.0, 0.0)));
        }
    }
    let p = write("stacks.pdb", text.as_bytes());
    let m = bounded("read", TWO_S, || load_molecule(&p).unwrap());
    let mut degree = vec![0usize; m.atoms.len()];
    for &[a, b] in &m.bonds {
        degree[a as usize] += 1;
        degree[b as usize] += 1;
    }
    assert!(degree.iter().all(|&d| d <= MAX_BONDS_PER_ATOM) && !m.bonds.is_empty(), "{} bonds", m.bonds.len());
    assert!(m.warnings.iter().any(|w| w.contains("more than 12 bonds")), "{:?}", m.warnings);
    let mut scene = Scene::default();
    let mut rep = Representation::new(Style::BallAndStick);
    rep.selection = Selection::parse("all").unwrap();
    scene.add_molecule(m, Mat4::IDENTITY, vec![rep]);
    let acc = bounded("BVH", Duration::from_secs(5), || SceneAccel::build(&scene).unwrap());
    acc.check_layout().unwrap();
    assert_eq!(acc.spheres.len(), 33 * 366);
    // A pile of 100,000 identical spheres goes to the bounded builder directly.
    let atoms: Vec<_> = (0..100_000).map(|_| vrt_core::molecule::Atom::new(Vec3::ZERO, vrt_core::molecule::Element::C)).collect();
    let mut scene = Scene::default();
    let mut rep = Representation::new(Style::SpaceFilling);
    rep.selection = Selection::parse("all").unwrap();
    scene.add_molecule(vrt_core::Molecule::from_atoms("pile", atoms, Vec::new()), Mat4::IDENTITY, vec![rep]);
    let acc = bounded("pile BVH", Duration::from_secs(5), || SceneAccel::build(&scene).unwrap());
    acc.check_layout().unwrap();
    assert!(acc.stats.max_molecule_blas_depth <= 17, "depth {}", acc.stats.max_molecule_blas_depth);
}

/// A CONECT storm (1,000 bonds listed per atom): capped per atom with a warning. Before: 151 s
/// and 4.1 GiB, then a refusal of the cylinder buffer.
#[test]
fn conect_storm_is_capped() {
    let n = 1200usize;
    let mut text = String::new();
    for i in 0..n {
        // 5 Å apart on a grid: no distance bonds, only the file's.
        text.push_str(&pdb_atom(i + 1, Vec3::new((i % 40) as f32 * 5.0, (i / 40) as f32 * 5.0, 0.0)));
    }
    for i in 0..n {
        for chunk in 0..250 {
            let mut l = format!("CONECT{:>5}", i + 1);
            for k in 0..4 {
                l.push_str(&format!("{:>5}", 1 + (i + 1 + chunk * 4 + k) % n));
            }
            text.push_str(&l);
            text.push('\n');
        }
    }
    let p = write("storm.pdb", text.as_bytes());
    let m = bounded("CONECT storm", TWO_S, || load_molecule(&p).unwrap());
    let mut degree = vec![0usize; m.atoms.len()];
    for &[a, b] in &m.bonds {
        degree[a as usize] += 1;
        degree[b as usize] += 1;
    }
    assert!(degree.iter().all(|&d| d <= MAX_BONDS_PER_ATOM), "max degree {:?}", degree.iter().max());
    assert!(m.bonds.len() >= n * MAX_BONDS_PER_ATOM / 2 - n, "{} bonds", m.bonds.len());
    assert!(m.warnings.iter().any(|w| w.contains("CONECT")), "{:?}", m.warnings);
}

fn protein_scene(atoms: u32, instances: usize, reps: usize) -> Scene {
    let mut scene = Scene::default();
    let m = vrt_core::synthetic::protein_like_molecule(atoms, 7);
    let mut rep = Representation::new(Style::SpaceFilling);
    rep.selection = Selection::parse("all").unwrap();
    scene.add_molecule(m, Mat4::IDENTITY, vec![rep; reps]);
    let first = scene.molecule_instances[0].clone();
    for k in 1..instances {
        let mut mi = first.clone();
        mi.transform = Mat4::from_translation(Vec3::new(100.0 * k as f32, 0.0, 0.0));
        scene.molecule_instances.push(mi);
    }
    scene
}

/// 10,000 instances of a 12k-atom molecule. Before: one BLAS each, 3.2 GB and an abort. Equal
/// representations now share one tree (built at once); 10,000 instances that each differ (their
/// opacity) are refused from the counts: by the CLI's check against the GPU's binding, and
/// (20,000 of them) by the BVH build's host budget.
#[test]
fn ten_thousand_instances_share_a_tree_or_are_refused_from_counts() {
    let scene = protein_scene(12_000, 10_000, 1);
    let acc = bounded("10,000 equal instances", Duration::from_secs(4), || SceneAccel::build(&scene).unwrap());
    acc.check_layout().unwrap();
    assert_eq!((acc.molecule_blas.len(), acc.spheres.len(), acc.molecule_instances.len()), (1, 12_000, 10_000));
    check_scene_budget(&scene, &BufferLimits::default()).expect("fits");

    let distinct = |n: usize| {
        let mut s = protein_scene(12_000, n, 1);
        for (k, mi) in s.molecule_instances.iter_mut().enumerate() {
            mi.representations[0].material.opacity = 1.0 - k as f32 / (2 * n) as f32;
        }
        s
    };
    let scene = distinct(10_000);
    let e = bounded("budget", TWO_S, || check_scene_budget(&scene, &BufferLimits::default()).expect_err("too big"));
    let msg = e.to_string();
    assert!(matches!(e, BudgetError::Binding { what: "the molecule spheres", .. }) && msg.contains("120000000 spheres"), "{msg}");
    short_line(&msg);
    let scene = distinct(20_000);
    let e = bounded("build", TWO_S, || SceneAccel::build(&scene).expect_err("too big"));
    assert!(matches!(e, AccelError::Budget(BudgetError::Host { .. })), "{e}");
    short_line(&e.to_string());
}

/// 1,000 representations of a 12k-atom molecule: 12 M spheres over a 128 MiB binding. Before:
/// 350 s of building, then the refusal.
#[test]
fn thousand_representations_are_refused_from_counts() {
    let scene = protein_scene(12_000, 1, 1000);
    let e = bounded("budget", TWO_S, || check_scene_budget(&scene, &BufferLimits::default()).expect_err("too big"));
    assert!(e.to_string().contains("12000000 spheres") && e.to_string().contains("128.0 MiB"), "{e}");
    short_line(&e.to_string());
}

/// Millions of atoms over the binding (here 600k atoms against a 16 MiB binding, the same ratio
/// as 5 M atoms against lavapipe's 128 MiB): known from the counts. Before: 40 to 53 s at 4 GiB.
#[test]
fn atoms_over_the_binding_are_refused_from_counts() {
    let scene = protein_scene(600_000, 1, 1);
    let limits = BufferLimits { max_storage_buffer_binding_size: 16 << 20, max_buffer_size: 1 << 30 };
    let e = bounded("budget", TWO_S, || check_scene_budget(&scene, &limits).expect_err("too big"));
    assert!(matches!(e, BudgetError::Binding { what: "the molecule spheres", .. }), "{e}");
    // The same scene fits the default limits: the check is no blanket refusal.
    let b = check_scene_budget(&scene, &BufferLimits::default()).unwrap();
    assert_eq!((b.spheres, b.copies), (600_000, 1));
}

/// A gzip file that inflates 500-fold to 10 GiB: stopped after 64 MiB. Before: 2 GiB of memory
/// before the limit tripped.
#[test]
fn gzip_bomb_stops_early() {
    let line = pdb_atom(1, Vec3::ZERO);
    let block: String = line.repeat((4 << 20) / line.len());
    let mut enc = flate2::write::GzEncoder::new(Vec::new(), flate2::Compression::best());
    enc.write_all(block.as_bytes()).unwrap();
    let member = enc.finish().unwrap();
    let members = (10u64 << 30) / block.len() as u64;
    let p = tmp("bomb.pdb.gz");
    let mut f = std::io::BufWriter::new(std::fs::File::create(&p).unwrap());
    for _ in 0..members {
        f.write_all(&member).unwrap();
    }
    drop(f);
    let e = bounded("gzip bomb", TWO_S, || load_molecule(&p).expect_err("bomb"));
    assert!(
        matches!(e.kind, LoadErrorKind::TooLarge(_)) && e.to_string().contains("inflates more than 64 times") && e.to_string().contains("bomb.pdb.gz"),
        "{e}"
    );
    short_line(&e.to_string());
    // An ordinary gzip molecule still reads.
    let mut enc = flate2::write::GzEncoder::new(Vec::new(), flate2::Compression::default());
    enc.write_all(pdb_atom(1, Vec3::ZERO).as_bytes()).unwrap();
    let p = write("one.pdb.gz", &enc.finish().unwrap());
    assert_eq!(load_molecule(&p).unwrap().atoms.len(), 1);
}

/// A 1 GiB OBJ that is one line (a sparse file, no disk used): refused after reading 2 MiB.
/// Before: read whole, then refused.
#[test]
fn obj_gigabyte_line_is_refused_without_reading_it() {
    let p = tmp("one_line.obj");
    let f = std::fs::File::create(&p).unwrap();
    f.set_len(1 << 30).unwrap();
    drop(f);
    let e = bounded("1 GiB line", TWO_S, || vrt_core::io::load_mesh(&p).expect_err("long line"));
    assert!(matches!(e.kind, LoadErrorKind::TooLarge(_)) && e.to_string().contains("line 1 is longer"), "{e}");
    short_line(&e.to_string());
    let _ = std::fs::remove_file(&p);
}

fn scene_dir_with_molecule() -> PathBuf {
    let d = tmp("scene");
    std::fs::create_dir_all(&d).unwrap();
    std::fs::write(d.join("m.pdb"), pdb_atom(1, Vec3::ZERO) + &pdb_atom(2, Vec3::new(1.5, 0.0, 0.0))).unwrap();
    d
}

fn scene_error(rep: &str) -> String {
    let d = scene_dir_with_molecule();
    let text = format!("[[molecules]]\nfile = \"m.pdb\"\n[[molecules.representations]]\n{rep}\n");
    match vrt_core::scene_file::load_scene_str(&text, &d, &d.join("bad.toml")) {
        Ok(_) => panic!("{rep}: loaded"),
        Err(e) => e.to_string(),
    }
}

/// NaN and out-of-range colours, opacities and radii of a scene file's representation are
/// refused naming the key. Before: `[nan, -1, 7]` rendered, clamped.
#[test]
fn bad_representation_numbers_are_refused_by_key() {
    for (rep, key) in [
        ("color = [nan, -1, 7]", "color = [NaN, -1, 7]"),
        ("color = \"7,-1,0\"", "color = [7, -1, 0]"),
        ("opacity = nan", "opacity = NaN"),
        ("opacity = 2", "opacity = 2"),
        ("bond_radius = -1", "bond_radius = -1"),
        ("atom_scale = inf", "atom_scale = inf"),
        ("specular = [0, 0, nan]", "specular = [0, 0, NaN]"),
    ] {
        let e = scene_error(rep);
        assert!(e.contains(key) && e.contains("bad.toml") && e.contains("molecule 0") && e.contains("representation 0"), "{rep}: {e}");
        short_line(&e);
    }
    // The library refuses a non-finite colour as well.
    let mut r = Representation::new(Style::Licorice);
    r.color = ColorBy::Uniform([f32::NAN, 0.0, 0.0]);
    assert!(r.validate().is_err());
}

/// A 1 MB garbage selection gives one short line. Before: a 2 MB error quoting it twice.
#[test]
fn garbage_selection_message_is_short() {
    let garbage: String = "x".repeat(1 << 20);
    let e = Selection::parse(&garbage).expect_err("garbage").to_string();
    short_line(&e);
    assert!(e.contains("unknown term") && e.contains("more characters"), "{e}");
    // A term of one argument given half a million (`chain` takes a list since the chain lists,
    // so `resname`).
    let words = "resname ".to_string() + &"A ".repeat(500_000);
    short_line(&Selection::parse(&words).expect_err("too many arguments").to_string());
    // In a scene file the path and the entry come first: still one line of a few hundred.
    let e = scene_error(&format!("selection = \"{garbage}\""));
    assert!(!e.contains('\n') && e.chars().count() <= 450, "{e}");
}

/// MODEL/ENDMDL oddities are warned and not merged. Before: merged silently.
#[test]
fn pdb_model_oddities_are_warned() {
    let a = |i: usize| pdb_atom(i, Vec3::new(5.0 * i as f32, 0.0, 0.0));
    // Atoms after ENDMDL outside any MODEL, and a stray ENDMDL.
    let text = format!("MODEL        1\n{}{}ENDMDL\n{}ENDMDL\nEND\n", a(1), a(2), a(3));
    let m = load_molecule(&write("after.pdb", text.as_bytes())).unwrap();
    assert_eq!(m.atoms.len(), 2);
    assert!(m.warnings.iter().any(|w| w.contains("after ENDMDL outside any MODEL") && w.contains("line 5")), "{:?}", m.warnings);
    assert!(m.warnings.iter().any(|w| w.contains("line 6: ENDMDL without a MODEL")), "{:?}", m.warnings);
    // Two MODEL 1 blocks: the second is not read.
    let text = format!("MODEL        1\n{}ENDMDL\nMODEL        1\n{}{}ENDMDL\n", a(1), a(2), a(3));
    let m = load_molecule(&write("twice.pdb", text.as_bytes())).unwrap();
    assert_eq!((m.atoms.len(), m.model_count), (1, 1));
    assert!(m.warnings.iter().any(|w| w.contains("line 4: a second MODEL 1 (the first is on line 1)")), "{:?}", m.warnings);
    // An ordinary two-model file has no warning.
    let text = format!("MODEL        1\n{}ENDMDL\nMODEL        2\n{}ENDMDL\n", a(1), a(2));
    let m = load_molecule(&write("two.pdb", text.as_bytes())).unwrap();
    assert!(m.warnings.is_empty(), "{:?}", m.warnings);
    // The warnings reach scene_warnings, naming the file.
    let mut scene = Scene::default();
    scene.add_molecule(load_molecule(&write("after2.pdb", format!("MODEL 1\n{}ENDMDL\n{}", a(1), a(2)).as_bytes())).unwrap(), Mat4::IDENTITY, vec![]);
    assert!(scene_warnings(&scene).iter().any(|w| w.contains("after2.pdb") && w.contains("after ENDMDL")), "{:?}", scene_warnings(&scene));
}

/// What makes a picture empty is said: a level outside the data, a clip box or plane that keeps
/// nothing, a selection that matches no atom, a molecule far from the origin.
#[test]
fn empty_pictures_say_why() {
    let v = vrt_core::synthetic::gaussian_atoms(16, 3, 1);
    let (lo, hi) = (v.stats.min, v.stats.max);
    let mut scene = Scene::default();
    let k = scene.add_volume(v, Mat4::IDENTITY, vrt_core::TransferFunction::preset(vrt_core::Preset::Grey, &Default::default()));
    assert!(scene_warnings(&scene).is_empty(), "{:?}", scene_warnings(&scene));
    scene.volume_instances[k].display = vrt_core::VolumeDisplay::isosurfaces(&[hi + 1.0, (lo + hi) / 2.0]);
    scene.volume_instances[k].display.clip_box = Some(vrt_core::ClipBox { min: [20.0, 0.0, 0.0], max: [30.0, 15.0, 15.0] });
    let w = scene_warnings(&scene);
    assert!(w.iter().any(|l| l.contains(&format!("isosurface level {}", hi + 1.0)) && l.contains("outside the data range")), "{w:?}");
    assert_eq!(w.iter().filter(|l| l.contains("isosurface level")).count(), 1, "{w:?}");
    assert!(w.iter().any(|l| l.contains("clip box")), "{w:?}");
    scene.volume_instances[k].display.clip_box = None;
    // A plane whose kept side is far beyond the box.
    let (_, b) = scene.volumes[0].world_bounds();
    scene.clip_planes.push(vrt_core::SceneClipPlane { point: (b + Vec3::ONE).to_array(), normal: [1.0, 0.0, 0.0], surfaces: false });
    assert!(scene_warnings(&scene).iter().any(|l| l.contains("scene clip plane") && l.contains("removes the whole volume")), "{:?}", scene_warnings(&scene));

    let mut scene = Scene::default();
    let m = vrt_core::synthetic::protein_like_molecule(100, 3);
    let mut rep = Representation::new(Style::Licorice);
    rep.selection = Selection::parse("resname HOH").unwrap();
    scene.add_molecule(m.clone(), Mat4::IDENTITY, vec![rep]);
    scene.add_molecule(m, Mat4::from_translation(Vec3::new(1e30, 0.0, 0.0)), vec![Representation::new(Style::SpaceFilling)]);
    let w = scene_warnings(&scene);
    assert!(w.iter().any(|l| l.contains("molecule instance 0") && l.contains("selects none of the 100 atoms") && l.contains("resname HOH")), "{w:?}");
    assert!(w.iter().any(|l| l.contains("molecule instance 1") && l.contains("from the world origin")), "{w:?}");
    for l in &w {
        short_line(l);
    }
}

/// A camera error names the scene file and says "camera" once. Before: "invalid camera: camera
/// eye ...".
#[test]
fn camera_errors_do_not_repeat_themselves() {
    let d = scene_dir_with_molecule();
    let text = "[camera]\neye = [1, 2, 3]\ntarget = [1, 2, 3]\nup = [0, 1, 0]\nprojection = { type = \"perspective\", fov_y_deg = 40.0 }\n[[molecules]]\nfile = \"m.pdb\"\n";
    let e = vrt_core::scene_file::load_scene_str(text, &d, &d.join("cam.toml")).expect_err("eye at target").to_string();
    assert!(e.contains("cam.toml") && e.matches("camera").count() == 1, "{e}");
}

/// 10,000 `[[molecules]]` entries of one file read it once and share one molecule (before:
/// 10,000 reads and copies).
#[test]
fn many_entries_of_one_file_share_one_molecule() {
    let d = scene_dir_with_molecule();
    let text: String = (0..10_000).map(|k| format!("[[molecules]]\nfile = \"m.pdb\"\ntransform = {{ translate = [{}, 0, 0] }}\n", 10 * k)).collect();
    let scene = bounded("10,000 entries", TWO_S, || vrt_core::scene_file::load_scene_str(&text, &d, &d.join("many.toml")).unwrap());
    assert_eq!((scene.molecules.len(), scene.molecule_instances.len()), (1, 10_000));
    assert!(scene.molecule_instances.iter().all(|mi| mi.molecule == 0));
}
