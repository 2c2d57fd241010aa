//! The molecule first picture's CPU work on a 60k-atom structure (issue 26's speed row
//! "cartoon and ligands of a 60k-atom structure built in at most 100 ms on the CPU"): 4UPY
//! (12,072 atoms, RNA and protein, with ligands) copied 5 times side by side with new chain
//! ids (60,360 atoms; its HELIX/SHEET records copied with them). Rows:
//! - `first_picture_60k`: the rule's choice, the cartoon meshes (`derived::add_derived_geometry`)
//!   and the ligands' ball-and-stick spheres and cylinders (`build_geometry`): everything the
//!   CPU builds before the BVH.
//! - `cartoon_computed_ss_60k`: the cartoon with secondary structure from the hydrogen-bond
//!   rule instead of the file's records (a file without HELIX/SHEET).
//! - `within_5_of_ligand_60k`: the `within` selection's spatial grid.
//!
//! Run: `cargo bench --bench molecule_first_picture` (add `-- --quick` for a shorter run).

use std::time::Duration;

use criterion::{criterion_group, criterion_main, Criterion};
use glam::{Mat4, Vec3};
use vrt::molecule::cartoon::{scene::add_cartoon_meshes, CartoonParams};
use vrt::molecule::secondary::SecondarySource;
use vrt::molecule::{build_geometry, load_molecule, Molecule, Representation, Selection, Style};

fn structure_60k() -> Molecule {
    let one = load_molecule(std::path::Path::new(concat!(env!("CARGO_MANIFEST_DIR"), "/tests/data/4UPY.pdb"))).expect("4UPY.pdb");
    vrt::synthetic::tiled_molecule(&one, 5, Vec3::new(120.0, 0.0, 0.0))
}

fn bench(c: &mut Criterion) {
    let m = structure_60k();
    eprintln!("{} atoms, {} threads available", m.atoms.len(), std::thread::available_parallelism().map_or(1, |n| n.get()));
    let mut g = c.benchmark_group("molecule_first_picture");
    g.sample_size(10).measurement_time(Duration::from_secs(5));
    let mut scene = vrt::Scene::default();
    let (_, reason) = vrt::first_picture_molecule::add_molecule_first_picture(&mut scene, m.clone(), Mat4::IDENTITY, None);
    eprintln!("first picture: {reason}");
    g.bench_function("first_picture_60k", |b| {
        b.iter(|| {
            let mut s = vrt::Scene { molecules: scene.molecules.clone(), molecule_instances: scene.molecule_instances.clone(), ..Default::default() };
            let d = vrt::molecule::derived::add_derived_geometry(&mut s).expect("cartoon");
            let mi = &s.molecule_instances[0];
            let balls: Vec<Representation> = mi.representations.iter().filter(|r| r.style != Style::Cartoon).cloned().collect();
            let geo = build_geometry(&s.molecules[0], &balls);
            (d.cartoon.triangles, geo.spheres.len())
        })
    });
    let mut computed = vrt::Scene::default();
    computed.add_molecule(m.clone(), Mat4::IDENTITY, vec![Representation::new(Style::Cartoon)]);
    g.bench_function("cartoon_computed_ss_60k", |b| {
        b.iter(|| {
            let mut s = computed.clone();
            add_cartoon_meshes(&mut s, &CartoonParams { secondary: SecondarySource::Computed, ..Default::default() }).expect("cartoon").triangles
        })
    });
    let within = Selection::parse("within 5 of ligand").expect("valid");
    g.bench_function("within_5_of_ligand_60k", |b| b.iter(|| within.mask(&m).iter().filter(|&&x| x).count()));
    g.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
