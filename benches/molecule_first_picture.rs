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
//! - `gaussian_surface_cpu_60k` / `gaussian_surface_gpu_60k`: the Gaussian surface density of
//!   all 60k atoms at 1 Å spacing on the CPU (rayon) and on the first GPU adapter
//!   (`vrt_gpu::GpuDensity`, read-back included), with the atoms the GPU pass visits per voxel
//!   (adapter-independent) printed first.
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
    surface_rows(c, &m);
}

fn surface_rows(c: &mut Criterion, m: &Molecule) {
    use vrt::molecule::surface::{density_grid, SurfaceParams};
    let p = SurfaceParams { spacing: 1.0, ..Default::default() };
    let grid = density_grid(m, &Selection::default(), |_| true, &p).expect("grid").expect("atoms");
    let bins = vrt::gpu::passes::gaussian_density::DensityBins::new(&grid);
    let visited = bins.atoms_visited(&grid) as f64;
    eprintln!(
        "gaussian surface 60k at 1 Å: {:?} grid ({:.1} M voxels), GPU pass visits {:.1} atoms per voxel ({:.2} G atom reads), cells of {:.2} Å",
        grid.dims,
        grid.voxels() as f64 / 1e6,
        visited / grid.voxels() as f64,
        visited / 1e9,
        bins.cell_size
    );
    let mut g = c.benchmark_group("molecule_surface");
    g.sample_size(10).measurement_time(Duration::from_secs(10));
    g.bench_function("gaussian_surface_cpu_60k", |b| b.iter(|| grid.fill_cpu().len()));
    match vrt::GpuContext::new(None) {
        Ok(ctx) => {
            eprintln!("GPU rows on {}", vrt::gpu::describe_adapter(&ctx.info()));
            let gpu = vrt::gpu::GpuDensity::new(&ctx.device, &ctx.queue);
            gpu.compute(&grid).expect("GPU density (warm-up: pipeline build)");
            g.bench_function("gaussian_surface_gpu_60k", |b| b.iter(|| gpu.compute(&grid).expect("GPU density").len()));
        }
        Err(e) => eprintln!("no GPU row: {e}"),
    }
    g.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
