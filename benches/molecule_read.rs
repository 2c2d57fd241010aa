//! Molecule readers and distance bonding: `load_molecule` on the real files in `tests/data/`
//! (read, parse, bond), `parse_mmcif` on a synthetic ~54k-atom mmCIF made in memory (1U19's
//! `_atom_site` rows repeated 9 times with shifted coordinates and new ids; its `struct_conn`
//! rows resolve to the first copy only), and the grid distance bonder on ~1.2M atoms (4UPY
//! repeated on a 5x5x4 lattice of non-overlapping copies), parallel (rayon) and serial.
//!
//! Run: `cargo bench --bench molecule_read` (add `-- --quick` for a shorter run).

use std::path::Path;
use std::time::Duration;

use criterion::{criterion_group, criterion_main, BenchmarkId, Criterion, Throughput};
use vrt::molecule::{bonds, load_molecule, mmcif, MoleculeOptions};

macro_rules! data {
    ($f:literal) => {
        concat!(env!("CARGO_MANIFEST_DIR"), "/tests/data/", $f)
    };
}

/// 1U19.cif with its `_atom_site` rows repeated `copies` times, copy k shifted by 100·k Å in x.
fn synthetic_mmcif(copies: usize) -> Vec<u8> {
    let text = std::fs::read_to_string(data!("1U19.cif")).expect("1U19.cif");
    let lines: Vec<&str> = text.lines().collect();
    let is_row = |l: &&str| l.starts_with("ATOM ") || l.starts_with("HETATM ");
    let first = lines.iter().position(is_row).expect("atom rows");
    let last = lines.iter().rposition(is_row).expect("atom rows");
    let mut out = String::with_capacity(text.len() * copies);
    for l in &lines[..first] {
        out += l;
        out.push('\n');
    }
    let mut id = 0usize;
    for k in 0..copies {
        for l in &lines[first..=last] {
            id += 1;
            let mut t: Vec<String> = l.split_ascii_whitespace().map(str::to_string).collect();
            t[1] = id.to_string(); // _atom_site.id
            let x: f32 = t[10].parse().expect("Cartn_x");
            t[10] = format!("{:.3}", x + 100.0 * k as f32);
            out += &t.join(" ");
            out.push('\n');
        }
    }
    for l in &lines[last + 1..] {
        out += l;
        out.push('\n');
    }
    out.into_bytes()
}

fn molecule_read(c: &mut Criterion) {
    let mut group = c.benchmark_group("load_molecule");
    group.sample_size(10).warm_up_time(Duration::from_secs(1)).measurement_time(Duration::from_secs(3));
    for (name, path) in [("1U19.cif", data!("1U19.cif")), ("4UPY.pdb", data!("4UPY.pdb"))] {
        let p = Path::new(path);
        let m = load_molecule(p).unwrap_or_else(|e| panic!("{e}"));
        println!("{name}: {} atoms, {} bonds", m.atoms.len(), m.bonds.len());
        group.throughput(Throughput::Elements(m.atoms.len() as u64));
        group.bench_with_input(BenchmarkId::from_parameter(name), p, |b, p| b.iter(|| load_molecule(std::hint::black_box(p)).expect("load")));
    }
    group.finish();

    let text = synthetic_mmcif(9);
    let mut group = c.benchmark_group("parse_mmcif_synthetic");
    group.sample_size(10).warm_up_time(Duration::from_secs(1)).measurement_time(Duration::from_secs(3));
    for (label, distance_bonds) in [("read_only", false), ("read_and_bond", true)] {
        let opts = MoleculeOptions { distance_bonds, ..Default::default() };
        let m = mmcif::parse_mmcif(&text, "synthetic", &opts).expect("synthetic mmCIF");
        println!("synthetic mmCIF: {} bytes, {} atoms, {} bonds ({label})", text.len(), m.atoms.len(), m.bonds.len());
        group.throughput(Throughput::Elements(m.atoms.len() as u64));
        group.bench_function(BenchmarkId::new(label, m.atoms.len()), |b| {
            b.iter(|| mmcif::parse_mmcif(std::hint::black_box(&text), "synthetic", &opts).expect("parse"))
        });
    }
    group.finish();

    // ~1M atoms: 4UPY (12,072 atoms) on a 5x5x4 lattice of copies spaced by its extent + 5 Å.
    let m = load_molecule(Path::new(data!("4UPY.pdb"))).expect("4UPY");
    let (lo, hi) = m.bounds().expect("atoms");
    let step = hi - lo + glam::Vec3::splat(5.0);
    let (mut pos, mut el) = (Vec::new(), Vec::new());
    for z in 0..4 {
        for y in 0..5 {
            for x in 0..5 {
                let off = step * glam::Vec3::new(x as f32, y as f32, z as f32);
                pos.extend(m.atoms.iter().map(|a| a.position + off));
                el.extend(m.atoms.iter().map(|a| a.element));
            }
        }
    }
    let n = bonds::distance_bonds_with(&pos, &el, bonds::DEFAULT_TOLERANCE).len();
    println!("bonding: {} atoms, {n} bonds", pos.len());
    let mut group = c.benchmark_group("distance_bonds");
    group.sample_size(10).warm_up_time(Duration::from_secs(1)).measurement_time(Duration::from_secs(5));
    group.throughput(Throughput::Elements(pos.len() as u64));
    group.bench_function(BenchmarkId::new("parallel", pos.len()), |b| {
        b.iter(|| bonds::distance_bonds_with(std::hint::black_box(&pos), &el, bonds::DEFAULT_TOLERANCE))
    });
    group.bench_function(BenchmarkId::new("serial", pos.len()), |b| {
        b.iter(|| bonds::distance_bonds_serial(std::hint::black_box(&pos), &el, bonds::DEFAULT_TOLERANCE))
    });
    group.finish();
}

criterion_group!(benches, molecule_read);
criterion_main!(benches);
