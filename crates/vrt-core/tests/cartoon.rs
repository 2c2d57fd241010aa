//! Cartoons and secondary structure: an ideal alpha helix generated with known geometry, a
//! generated beta hairpin, the file records against the computed hydrogen-bond rule on the
//! models in tests/data, and bad records.

use std::path::PathBuf;

use glam::{Mat3, Vec3};
use vrt_core::molecule::backbone::{self, Polymer};
use vrt_core::molecule::cartoon::{build_cartoon, CartoonParams};
use vrt_core::molecule::secondary::{self, SecondaryKind, SecondaryRange, SecondarySource};
use vrt_core::molecule::{load_molecule, Atom, ColorBy, Element, Molecule, Representation, Style};

fn data(name: &str) -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../tests/data").join(name)
}

/// Places atom d from c, b, a (NeRF): |cd| = len, angle bcd = angle, dihedral abcd = torsion.
fn place(a: Vec3, b: Vec3, c: Vec3, len: f32, angle_deg: f32, torsion_deg: f32) -> Vec3 {
    let (ang, tor) = (angle_deg.to_radians(), torsion_deg.to_radians());
    let bc = (c - b).normalize();
    let n = (b - a).cross(bc).normalize();
    let m = Mat3::from_cols(bc, n.cross(bc), n);
    let d = Vec3::new(-len * ang.cos(), len * ang.sin() * tor.cos(), len * ang.sin() * tor.sin());
    c + m * d
}

/// Backbone (N, CA, C, O per residue) with constant phi and psi (trans peptides), from
/// Engh & Huber bond lengths and angles.
fn backbone_chain(count: usize, phi: f32, psi: f32) -> Vec<[Vec3; 4]> {
    let mut out: Vec<[Vec3; 4]> = Vec::new();
    let (mut n, mut ca) = (Vec3::ZERO, Vec3::new(1.458, 0.0, 0.0));
    let mut c = place(Vec3::new(0.0, 1.0, 0.0), n, ca, 1.525, 111.2, phi);
    for _ in 0..count {
        let n1 = place(n, ca, c, 1.329, 116.2, psi);
        let o = place(n1, ca, c, 1.231, 120.5, 180.0);
        out.push([n, ca, c, o]);
        let ca1 = place(ca, c, n1, 1.458, 121.7, 180.0);
        let c1 = place(c, n1, ca1, 1.525, 111.2, phi);
        (n, ca, c) = (n1, ca1, c1);
    }
    out
}

/// (twist in degrees, rise in Å, radius in Å, axis direction) of the CA helix of a backbone.
fn ca_helix(bb: &[[Vec3; 4]]) -> (f32, f32, f32, Vec3) {
    let ca: Vec<Vec3> = bb.iter().map(|r| r[1]).collect();
    let bis = |i: usize| (ca[i - 1] - ca[i]) + (ca[i + 1] - ca[i]);
    let axis = bis(2).cross(bis(3)).normalize();
    let axis = if axis.dot(ca[4] - ca[2]) < 0.0 { -axis } else { axis };
    let rise = (ca[3] - ca[2]).dot(axis);
    let perp = |v: Vec3| v - v.dot(axis) * axis;
    let twist = perp(bis(2)).angle_between(perp(bis(3))).to_degrees();
    let d2 = ca[3].distance_squared(ca[2]);
    let radius = ((d2 - rise * rise) / (2.0 * (1.0 - twist.to_radians().cos()))).sqrt();
    (twist, rise, radius, axis)
}

/// An ideal alpha helix: CA atoms exactly on a helix of radius 2.3 Å, 100 degrees per residue
/// (3.6 residues per turn) and 1.5 Å rise along z; N, C and O placed around each CA as in a
/// backbone built with alpha-helix torsions (phi -57.8, psi -47), in the residue's cylindrical
/// frame (radial, tangential, axial).
fn ideal_helix_backbone(count: usize) -> Vec<[Vec3; 4]> {
    let proto = backbone_chain(8, -57.8, -47.0);
    let (_, _, r, axis) = ca_helix(&proto);
    let ca = |i: usize| proto[i][1];
    let bis = ((ca(2) - ca(3)) + (ca(4) - ca(3))).normalize();
    let on_axis = ca(3) + bis * r;
    let er = (ca(3) - on_axis).reject_from(axis).normalize();
    let frame = Mat3::from_cols(er, axis.cross(er), axis);
    let local: Vec<Vec3> = [0, 2, 3].iter().map(|&k| frame.transpose() * (proto[3][k] - ca(3))).collect();
    (0..count)
        .map(|i| {
            let a = (100.0 * i as f32).to_radians();
            let f = Mat3::from_cols(Vec3::new(a.cos(), a.sin(), 0.0), Vec3::new(-a.sin(), a.cos(), 0.0), Vec3::Z);
            let c = Vec3::new(2.3 * a.cos(), 2.3 * a.sin(), 1.5 * i as f32);
            [c + f * local[0], c, c + f * local[1], c + f * local[2]]
        })
        .collect()
}

fn molecule_from_backbone(bb: &[[Vec3; 4]], chain: &str, res_name: &str) -> Molecule {
    let mut atoms = Vec::new();
    for (k, r) in bb.iter().enumerate() {
        for (name, p, e) in [("N", r[0], Element::N), ("CA", r[1], Element::C), ("C", r[2], Element::C), ("O", r[3], Element::O)] {
            let mut a = Atom::new(p, e);
            a.name = name.into();
            a.residue_name = res_name.into();
            a.residue_seq = k as i32 + 1;
            a.chain = chain.into();
            atoms.push(a);
        }
    }
    Molecule::from_atoms("generated", atoms, Vec::new())
}

fn cartoon_rep() -> Representation {
    let mut r = Representation::new(Style::Cartoon);
    r.color = ColorBy::SecondaryStructure;
    r
}

/// Ring centres of a cartoon mesh of one segment without arrow steps: the vertices after the
/// start cap (`sides` ring vertices + the centre) and before the end cap, `sides` per ring.
fn ring_centres(mesh: &vrt_core::Mesh, sides: usize) -> Vec<Vec3> {
    let p = &mesh.positions[sides + 1..mesh.positions.len() - (sides + 1)];
    assert_eq!(p.len() % sides, 0);
    p.chunks(sides).map(|c| c.iter().copied().sum::<Vec3>() / sides as f32).collect()
}

#[test]
fn ideal_helix_cartoon_recovers_axis_pitch_and_radius() {
    let n = 30;
    let bb = ideal_helix_backbone(n);
    let (twist, rise, radius, axis) = ca_helix(&bb);
    // The generator's geometry: 3.6 residues per turn, 1.5 Å rise, CA radius 2.3 Å.
    assert!((twist - 100.0).abs() < 0.01 && (rise - 1.5).abs() < 1e-3 && (radius - 2.3).abs() < 1e-3, "twist {twist}, rise {rise}, radius {radius}");
    assert!(axis.angle_between(Vec3::Z) < 1e-3);
    let m = molecule_from_backbone(&bb, "A", "ALA");

    // The hydrogen-bond rule finds the helix: every residue but the first and last few.
    let res = backbone::residues(&m);
    let ss = secondary::assign(&m, &res, SecondarySource::Computed);
    let helix = ss.iter().filter(|&&k| k == SecondaryKind::Helix).count();
    assert!(helix >= n - 4 && ss[2..n - 2].iter().all(|&k| k == SecondaryKind::Helix), "{ss:?}");

    let params = CartoonParams::default();
    let mesh = build_cartoon(&m, &cartoon_rep(), &[], &params).expect("a cartoon");
    mesh.validate().expect("a valid mesh");
    let c = ring_centres(&mesh, params.sides as usize);
    let sub = params.subdivisions as usize;
    assert_eq!(c.len(), (n - 1) * sub + 1);
    // Whole turns in the middle: 18 residues = 5 turns, from residue 6.
    let w = &c[6 * sub..24 * sub];
    // Unit chords over the 5 turns (18 * sub of them, the last ending at residue 24).
    let tangent: Vec3 = c[6 * sub..=24 * sub].windows(2).map(|p| (p[1] - p[0]).normalize()).sum::<Vec3>();
    let fit_axis = tangent.normalize();
    let centre = w.iter().copied().sum::<Vec3>() / w.len() as f32;
    let angle = fit_axis.angle_between(axis).to_degrees();
    assert!(angle < 1.0, "axis off by {angle} degrees");
    // The fitted axis passes through the CA helix's axis: the CA points are 2.3 Å from it.
    let ca_dist: Vec<f32> = bb[6..24].iter().map(|r| (r[1] - centre).reject_from(fit_axis).length()).collect();
    for d in &ca_dist {
        assert!((d - radius).abs() < 0.05 * radius, "CA at {d} Å from the fitted axis, radius {radius}");
    }
    // Radius of the cartoon's curve at every sample (between the CA atoms too).
    let dist: Vec<f32> = w.iter().map(|p| (*p - centre).reject_from(fit_axis).length()).collect();
    let mean = dist.iter().sum::<f32>() / dist.len() as f32;
    for d in &dist {
        assert!((d - radius).abs() < 0.05 * radius, "curve at {d} Å from the axis, radius {radius}");
    }
    // Pitch: axial advance per full turn of the curve around the axis.
    let (e1, e2) = (fit_axis.any_orthonormal_vector(), fit_axis.any_orthonormal_vector().cross(fit_axis));
    let mut turned = 0.0f32;
    for p in w.windows(2) {
        let (a, b) = (p[0] - centre, p[1] - centre);
        let (fa, fb) = (a.dot(e2).atan2(a.dot(e1)), b.dot(e2).atan2(b.dot(e1)));
        let mut d = fb - fa;
        d -= std::f32::consts::TAU * (d / std::f32::consts::TAU).round();
        turned += d;
    }
    let advance = (w[w.len() - 1] - w[0]).dot(fit_axis);
    let pitch = advance / (turned.abs() / std::f32::consts::TAU);
    assert!((pitch - 5.4).abs() < 0.05 * 5.4, "pitch {pitch} Å");
    eprintln!("helix cartoon: axis off by {angle:.2} deg, pitch {pitch:.3} Å, curve radius mean {mean:.3} Å (CA radius {radius:.3})");
}

/// A beta hairpin: two antiparallel strands of 6 residues in the xy plane (CA 3.4 Å apart
/// along x, 4.8 Å between the strands, carbonyls alternating along +-y) joined by a 2-residue
/// turn, with SHEET-like ranges for the strands.
fn hairpin() -> Molecule {
    let mut bb: Vec<[Vec3; 4]> = Vec::new();
    let strand = |k: usize, y: f32, dir: f32, x0: f32| {
        let x = x0 + dir * 3.4 * k as f32;
        let z = if k.is_multiple_of(2) { 0.4 } else { -0.4 };
        let side = if k.is_multiple_of(2) { 1.0 } else { -1.0 };
        let ca = Vec3::new(x, y, z);
        [ca - Vec3::new(dir * 1.2, 0.3 * side, 0.0), ca, ca + Vec3::new(dir * 1.2, 0.3 * side, 0.0), ca + Vec3::new(dir * 1.5, 1.5 * side, 0.0)]
    };
    for k in 0..6 {
        bb.push(strand(k, 0.0, 1.0, 0.0));
    }
    // The turn: two residues beyond x = 17 Å.
    for (x, y) in [(19.6, 1.2), (19.6, 3.6)] {
        let ca = Vec3::new(x, y, 0.0);
        bb.push([ca - Vec3::Y, ca, ca + Vec3::Y, ca + Vec3::new(1.0, 1.0, 0.0)]);
    }
    for k in 0..6 {
        bb.push(strand(k, 4.8, -1.0, 17.0));
    }
    let mut m = molecule_from_backbone(&bb, "A", "VAL");
    let range = |a: i32, b: i32| SecondaryRange { kind: SecondaryKind::Strand, chain: "A".into(), start: (a, ' '), end: (b, ' ') };
    m.secondary = vec![range(1, 6), range(9, 14)];
    m
}

#[test]
fn hairpin_strands_get_arrows() {
    let m = hairpin();
    let params = CartoonParams::default();
    let mesh = build_cartoon(&m, &cartoon_rep(), &[], &params).expect("a cartoon");
    mesh.validate().expect("a valid mesh");
    // Half-width across the first strand (y < 2.4, the width runs along y) in 1 Å bins of x.
    let mut half = vec![0.0f32; 20];
    for p in mesh.positions.iter().filter(|p| p.y < 2.4 && p.x >= 0.0 && p.x < 20.0) {
        let b = p.x as usize;
        half[b] = half[b].max(p.y.abs());
    }
    // Body: residues 1-4 (x 1..10) at the strand's half-width; the head: residue 5 to 6
    // (x 13.6..17) starts at the arrow half-width and narrows to the coil tube at its tip.
    let body = half[2..10].iter().fold(0.0f32, |a, &b| a.max(b));
    let head = half[13..15].iter().fold(0.0f32, |a, &b| a.max(b));
    let tip = half[16];
    eprintln!("hairpin half-widths per Å of x: {half:?}");
    assert!((body - params.strand[0]).abs() < 0.15, "strand body half-width {body}");
    assert!(head > 0.9 * params.arrow_half_width, "arrow head half-width {head}");
    assert!(tip < 0.6 * params.arrow_half_width && tip < head, "the head narrows to {tip} at its tip");
    // The second strand has its own arrow: head widening near its end (x about 0..3.4).
    let second: f32 = mesh.positions.iter().filter(|p| p.y > 2.4 && p.x > 2.0 && p.x < 3.6).map(|p| (p.y - 4.8).abs()).fold(0.0, f32::max);
    assert!(second > 0.9 * params.arrow_half_width, "second arrow half-width {second}");
    // Outward-facing triangles: each face normal agrees with its vertices' normals.
    for t in &mesh.indices {
        let [a, b, c] = t.map(|i| mesh.positions[i as usize]);
        let f = (b - a).cross(c - a);
        let n: Vec3 = t.iter().map(|&i| mesh.normals[i as usize]).sum();
        assert!(f.length() < 1e-6 || f.dot(n) > -1e-6, "triangle {t:?} faces inwards");
    }
}

/// Fraction of the protein residues on which two assignments agree (helix, strand, coil).
fn agreement(m: &Molecule, a: &[SecondaryKind], b: &[SecondaryKind]) -> f64 {
    let res = backbone::residues(m);
    let mut same = 0;
    let mut total = 0;
    for (k, r) in res.iter().enumerate() {
        if r.kind == Polymer::Protein && r.ca.is_some() {
            total += 1;
            same += usize::from(a[k] == b[k]);
        }
    }
    same as f64 / total.max(1) as f64
}

#[test]
fn computed_secondary_structure_agrees_with_the_file_records() {
    let mut worst: f64 = 1.0;
    for name in ["3pqr.pdb", "1U19.cif", "3ek3.cif", "4UPY.pdb"] {
        let m = load_molecule(&data(name)).expect("loads");
        assert!(!m.secondary.is_empty(), "{name} has records");
        let res = backbone::residues(&m);
        let file = secondary::assign(&m, &res, SecondarySource::File);
        let computed = secondary::assign(&m, &res, SecondarySource::Computed);
        let f = agreement(&m, &file, &computed);
        let count = |s: &[SecondaryKind], k| s.iter().filter(|&&x| x == k).count();
        eprintln!(
            "{name}: {} ranges; file H {} E {}, computed H {} E {}; agreement {:.1}%",
            m.secondary.len(),
            count(&file, SecondaryKind::Helix),
            count(&file, SecondaryKind::Strand),
            count(&computed, SecondaryKind::Helix),
            count(&computed, SecondaryKind::Strand),
            100.0 * f
        );
        worst = worst.min(f);
        if name == "3pqr.pdb" || name == "1U19.cif" {
            assert!(f >= 0.90, "{name}: the computed rule agrees with the file on {:.1}% of the residues", 100.0 * f);
        }
    }
    eprintln!("worst agreement {:.1}%", 100.0 * worst);
}

#[test]
fn record_counts_and_bad_records() {
    let text = std::fs::read(data("3pqr.pdb")).unwrap();
    let want = text.split(|&c| c == b'\n').filter(|l| l.starts_with(b"HELIX ") || l.starts_with(b"SHEET ")).count();
    let got = secondary::from_pdb_text(&text).unwrap();
    assert_eq!(got.len(), want);
    assert_eq!(got[1], SecondaryRange { kind: SecondaryKind::Helix, chain: "A".into(), start: (33, ' '), end: (65, ' ') });
    let bad = b"HELIX    1   1 SER A   xx  GLY A   18  5                                   5\n";
    let e = secondary::from_pdb_text(bad).unwrap_err().to_string();
    assert!(e.contains("line 1") && e.contains("HELIX"), "{e}");
    let cross = b"SHEET    1   A 2 THR A   4  GLY B   6  0\n";
    let e = secondary::from_pdb_text(cross).unwrap_err().to_string();
    assert!(e.contains("chain"), "{e}");
    // Loading a file with a bad record names the file and the line.
    let dir = std::env::temp_dir().join(format!("vrt-cartoon-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let p = dir.join("bad.pdb");
    let mut t = bad.to_vec();
    t.extend_from_slice(b"ATOM      1  CA  ALA A   1       0.000   0.000   0.000  1.00  0.00           C\n");
    std::fs::write(&p, t).unwrap();
    let e = load_molecule(&p).unwrap_err().to_string();
    assert!(e.contains("bad.pdb") && e.contains("line 1"), "{e}");
    // mmCIF: 1U19 lists its helices in struct_conf and strands in struct_sheet_range.
    let m = load_molecule(&data("1U19.cif")).unwrap();
    assert!(m.secondary.iter().any(|r| r.kind == SecondaryKind::Helix) && m.secondary.iter().any(|r| r.kind == SecondaryKind::Strand));
}

/// Cartoon build time of a 60k-atom structure: five copies of 4UPY (12,072 atoms each, RNA and
/// protein) side by side as 15 chains. Prints the time (the bound here is loose: the test
/// machine's cores are shared); the figure is reported with the machine it ran on.
#[test]
fn cartoon_build_time_of_60k_atoms() {
    let one = load_molecule(&data("4UPY.pdb")).unwrap();
    let m = vrt_core::synthetic::tiled_molecule(&one, 5, Vec3::new(120.0, 0.0, 0.0));
    assert!(m.atoms.len() >= 60_000);
    let mut scene = vrt_core::Scene::default();
    scene.add_molecule(m, glam::Mat4::IDENTITY, vec![Representation::new(Style::Cartoon)]);
    let mut best = f64::INFINITY;
    let mut tris = 0;
    for _ in 0..5 {
        let mut s = scene.clone();
        let stats = vrt_core::molecule::cartoon::scene::add_cartoon_meshes(&mut s, &CartoonParams::default()).unwrap();
        best = best.min(stats.build_time.as_secs_f64() * 1e3);
        tris = stats.triangles;
    }
    let m = &scene.molecules[0];
    let res = backbone::residues(m);
    let t = std::time::Instant::now();
    let computed = secondary::assign(m, &res, SecondarySource::Computed);
    let dssp_ms = t.elapsed().as_secs_f64() * 1e3;
    eprintln!(
        "{} atoms, {} residues: cartoon from the file records built in {best:.1} ms (best of 5), {tris} triangles; H-bond rule {dssp_ms:.1} ms ({} helix residues)",
        m.atoms.len(),
        res.len(),
        computed.iter().filter(|&&k| k == SecondaryKind::Helix).count()
    );
    assert!(best < 1000.0, "cartoon of 60k atoms took {best} ms");
}
