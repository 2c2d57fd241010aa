//! The GPU Gaussian density (`vrt_gpu::GpuDensity`, shaders/gaussian_density.wgsl) against the
//! CPU reference (`DensityGrid::fill_cpu`): the same grid within 1e-5 relative wherever the
//! density is at least 0.01 (1e-7 absolute below), for a synthetic cloud of mixed elements
//! (computed in several slabs) and a real model; one atom's surface on the GPU grid is the
//! sphere of the closed-form radius; the job uniform has the Rust layout; grids past the
//! device's limits are refused with a message saying what to do.

use std::sync::OnceLock;

use glam::Vec3;
use vrt_core::gpu_layout::GpuStruct;
use vrt_core::molecule::derived::add_derived_geometry_with;
use vrt_core::molecule::surface::{density_grid, DensityGrid, SurfaceParams};
use vrt_core::molecule::{Atom, ColorBy, Element, Molecule, Representation, Selection, Style};
use vrt_gpu::passes::gaussian_density::{slab_slices, DensityBins, DensityJob};
use vrt_gpu::{GpuContext, GpuDensity};

fn ctx() -> &'static GpuContext {
    static CTX: OnceLock<GpuContext> = OnceLock::new();
    CTX.get_or_init(|| GpuContext::new(None).expect("a GPU adapter (lavapipe in CI)"))
}

fn gpu() -> &'static GpuDensity {
    static GPU: OnceLock<GpuDensity> = OnceLock::new();
    GPU.get_or_init(|| GpuDensity::new(&ctx().device, &ctx().queue))
}

/// Compares two grids; returns the largest relative difference (over voxels >= 0.01).
fn compare(what: &str, gpu: &[f32], cpu: &[f32]) -> f32 {
    assert_eq!(gpu.len(), cpu.len(), "{what}: voxel counts");
    let mut worst = 0.0f32;
    for (i, (&g, &c)) in gpu.iter().zip(cpu).enumerate() {
        let d = (g - c).abs();
        assert!(g.is_finite() && d <= 1e-5 * c.abs().max(0.01), "{what}: voxel {i}: GPU {g}, CPU {c}");
        if c >= 0.01 {
            worst = worst.max(d / c);
        }
    }
    let above = cpu.iter().filter(|&&c| c >= 0.5).count();
    assert!(above > 0, "{what}: no voxel above the level: the comparison would be empty");
    worst
}

/// `n` atoms of H, C, N, O and S spread pseudo-randomly over a box of `side` Å.
fn cloud(n: usize, side: f32) -> Molecule {
    let mut s = 0x2545_f491u32;
    let mut r = || {
        s ^= s << 13;
        s ^= s >> 17;
        s ^= s << 5;
        s as f32 / u32::MAX as f32
    };
    let els = [Element::H, Element::C, Element::N, Element::O, Element::S];
    let atoms = (0..n).map(|i| Atom::new(Vec3::new(r(), r(), r()) * side - 3.7, els[i % els.len()])).collect();
    Molecule::from_atoms("cloud", atoms, vec![])
}

fn grid_of(m: &Molecule, sel: &str, spacing: f32) -> DensityGrid {
    density_grid(m, &Selection::parse(sel).unwrap(), |_| true, &SurfaceParams { spacing, ..Default::default() }).unwrap().unwrap()
}

#[test]
fn synthetic_cloud_in_several_slabs_equals_the_cpu_grid() {
    let grid = grid_of(&cloud(300, 14.0), "all", 0.5);
    let cpu = grid.fill_cpu();
    // Slabs of 8 z slices: the grid is computed in several dispatches.
    let slab = grid.dims.x as u64 * grid.dims.y as u64 * 4 * 8;
    let mut several = GpuDensity::new(&ctx().device, &ctx().queue);
    several.slab_bytes = slab;
    let t = std::time::Instant::now();
    let g = several.compute(&grid).unwrap();
    let worst = compare("cloud", &g, &cpu);
    let bins = DensityBins::new(&grid);
    let visited = bins.atoms_visited(&grid) as f64 / grid.voxels() as f64;
    eprintln!(
        "cloud: {:?} grid, {} slabs, {:.0} ms, worst relative difference {worst:.2e}, {visited:.1} atoms visited per voxel",
        grid.dims,
        grid.dims.z.div_ceil(8),
        t.elapsed().as_secs_f64() * 1e3
    );
    assert!(grid.dims.z > 16, "the grid must take several slabs");
    // The bins hold every atom once.
    assert_eq!(bins.atoms.len(), 300);
    assert_eq!(*bins.cell_start.last().unwrap() as usize, 300);
}

#[test]
fn real_model_equals_the_cpu_grid() {
    let path = std::path::PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../tests/data/1U19.cif");
    let m = vrt_core::molecule::load_molecule(&path).unwrap();
    let grid = grid_of(&m, "protein", 1.0);
    let cpu = grid.fill_cpu();
    let t = std::time::Instant::now();
    let g = gpu().compute(&grid).unwrap();
    let ms = t.elapsed().as_secs_f64() * 1e3;
    let worst = compare("1U19", &g, &cpu);
    eprintln!("1U19 protein ({} atoms): {:?} grid on the GPU in {ms:.0} ms, worst relative difference {worst:.2e}", grid.atoms.len(), grid.dims);
    // The same through derived geometry with the GPU as its density provider.
    let mut scene = vrt_core::Scene::default();
    let mut rep = Representation::new(Style::Surface);
    rep.color = ColorBy::Uniform([1.0; 3]);
    rep.selection = Selection::parse("protein").unwrap();
    rep.surface = SurfaceParams { spacing: 1.0, ..Default::default() };
    scene.add_molecule(m, glam::Mat4::IDENTITY, vec![rep]);
    let stats = add_derived_geometry_with(&mut scene, Some(GpuDensity::shared(&ctx().device, &ctx().queue))).unwrap();
    assert_eq!((stats.surfaces, stats.surface_on, stats.surface_fallback.as_deref()), (1, "GPU", None), "{}", stats.summary());
    let vrt_core::VoxelData::F32(d) = &scene.volumes[0].data else { panic!("an f32 density volume") };
    compare("1U19 derived", d, &cpu);
}

#[path = "../../vrt-core/tests/support/level_crossing.rs"]
mod level_crossing;
use level_crossing::crossing;

#[test]
fn one_atom_on_the_gpu_is_a_sphere_of_the_predicted_radius() {
    let c = Vec3::new(0.31, -0.17, 0.09);
    let m = Molecule::from_atoms("one", vec![Atom::new(c, Element::C)], vec![]);
    let p = SurfaceParams { spacing: 0.25, ..Default::default() };
    let v = vrt_gpu::gaussian_density(&ctx().device, &ctx().queue, &m, &Selection::default(), &p).unwrap().unwrap();
    let want = p.sphere_radius(p.radius_scale * Element::C.vdw_radius());
    let mut worst = 0.0f32;
    for d in [Vec3::X, Vec3::NEG_Y, Vec3::Z, Vec3::ONE.normalize(), Vec3::new(0.3, 0.5, -0.81).normalize(), Vec3::new(-1.0, 1.0, 0.0).normalize()] {
        worst = worst.max((crossing(&v, c, d, p.level, 3.0 * want) - want).abs() / want);
    }
    eprintln!("one atom on the GPU at 0.25 Å: radius {want:.4} Å, worst relative error {worst:.5}");
    assert!(worst < 0.01, "crossing off by {:.2}% of {want}", 100.0 * worst);
    // No atom selected: no grid.
    let water = Selection::parse("water").unwrap();
    assert!(vrt_gpu::gaussian_density(&ctx().device, &ctx().queue, &m, &water, &p).unwrap().is_none());
}

#[test]
fn the_job_uniform_has_the_rust_layout() {
    let module = vrt_gpu::shader::validate(&vrt_gpu::shader::compose("gaussian_density.wgsl").unwrap()).unwrap();
    vrt_gpu::layout::check_against_wgsl(&module, &[(DensityJob::WGSL_NAME, DensityJob::members(), std::mem::size_of::<DensityJob>())])
        .unwrap_or_else(|e| panic!("{}", e.join("\n")));
}

#[test]
fn grids_past_the_device_limits_are_refused_with_what_to_do() {
    let grid = grid_of(&cloud(300, 14.0), "all", 0.5);
    let bins = DensityBins::new(&grid);
    let tiny = wgpu::Limits { max_storage_buffer_binding_size: 1024, ..wgpu::Limits::default() };
    let e = slab_slices(&grid, &bins, &tiny, u64::MAX).unwrap_err().to_string();
    assert!(e.contains("cloud") && e.contains("storage binding") && e.contains("on the CPU"), "{e}");
    let slice = wgpu::Limits { max_storage_buffer_binding_size: 8 << 10, ..wgpu::Limits::default() };
    let e = slab_slices(&grid, &bins, &slice, u64::MAX).unwrap_err().to_string();
    assert!(e.contains("z slices") && e.contains("coarser spacing"), "{e}");
    assert_eq!(slab_slices(&grid, &bins, &wgpu::Limits::default(), u64::MAX).unwrap(), grid.dims.z);
}
