//! Bricked volume storage (`vrt_gpu::bricks`): with the brick size and the 3D-texture limit
//! forced small, betaGal.mrc renders equal to its dense render within 1/255 per channel (brick
//! seams included: every ray crosses several of its 16³ bricks), as DVR, lit DVR and as its
//! first-picture isosurface; sparse residency gives the same image (to the float rounding of
//! texture coordinates in a smaller pool: under 0.01/255); a volume larger than
//! the (forced) texture limit is bricked automatically; edits that show bricks not on the GPU
//! upload them; a memory budget too small is refused with what is needed, and the fallbacks fit.

mod common;

use std::path::PathBuf;

use common::*;
use vrt::{BrickMode, Scene, StorageOptions};

fn data(name: &str) -> PathBuf {
    PathBuf::from(concat!(env!("CARGO_MANIFEST_DIR"), "/tests/data")).join(name)
}

/// betaGal as `vrt render betaGal.mrc --width 64 --height 64` shows it (its isosurface).
fn beta_gal() -> Scene {
    let effects = vrt::cli::render::EffectArgs { width: Some(64), height: Some(64), ..Default::default() };
    vrt::cli::render::scene_from_inputs_with(&[data("betaGal.mrc")], &Default::default(), &Default::default(), Some(&effects)).expect("betaGal.mrc")
}

/// betaGal as DVR: a grey ramp over its upper values (most of the box is empty under it).
fn beta_gal_dvr(lit: bool) -> Scene {
    let mut s = beta_gal();
    let st = s.volumes[0].stats;
    let lo = (st.mean + 1.5 * st.std) as f32;
    let inst = &mut s.volume_instances[0];
    inst.display.isosurfaces.clear();
    inst.display.dvr = true;
    inst.display.lit = lit;
    inst.transfer = vrt::TransferFunction::grey(lo, st.max, 0.6);
    s
}

fn storage(mode: BrickMode, sparse: bool) -> StorageOptions {
    StorageOptions { mode, brick_size: 16, sparse, max_texture_3d: Some(128), ..Default::default() }
}

fn render(scene: &Scene, o: &StorageOptions) -> (Vec<[f32; 4]>, vrt::PreparedScene) {
    let g = gpu();
    let r = shared_renderer();
    let p = r.prepare_with(scene, o).expect("prepare");
    let mut t = r.create_target(scene.settings.width, scene.settings.height).expect("target");
    r.render(&p, &mut t, &scene.camera, &scene.settings).expect("render");
    (t.read_color(&g.device, &g.queue).expect("read back"), p)
}

/// Largest and mean per-channel difference, in 255ths.
fn diff(a: &[[f32; 4]], b: &[[f32; 4]]) -> (f32, f32) {
    let d: Vec<f32> = a.iter().zip(b).flat_map(|(p, q)| (0..4).map(move |k| (p[k] - q[k]).abs() * 255.0)).collect();
    (d.iter().fold(0.0f32, |m, &x| m.max(x)), d.iter().sum::<f32>() / d.len() as f32)
}

fn visible(a: &[[f32; 4]]) -> usize {
    a.iter().filter(|p| p[3] > 0.05).count()
}

/// Dense against bricked (all bricks resident) within 1/255, and sparse against all-resident
/// identical, for one scene.
fn check(name: &str, scene: &Scene) {
    let (dense, pd) = render(scene, &storage(BrickMode::Never, true));
    let (full, pf) = render(scene, &storage(BrickMode::Always, false));
    let (sparse, ps) = render(scene, &storage(BrickMode::Always, true));
    assert!(pd.atlas().grids[0].is_none() && pf.atlas().grids[0].is_some(), "{name}: dense, then bricked");
    let (resident, total) = ps.atlas().brick_counts();
    assert_eq!(pf.atlas().brick_counts(), (total, total), "{name}: without sparse residency every brick is resident");
    assert!(resident < total, "{name}: sparse residency leaves empty bricks out ({resident} of {total})");
    assert!(visible(&dense) > 200, "{name}: the map is visible ({} pixels)", visible(&dense));
    let (worst, mean) = diff(&dense, &full);
    eprintln!("{name}: bricked (16³, {total} bricks) against dense: max {worst:.3}/255, mean {mean:.4}/255; sparse keeps {resident} of {total} bricks");
    assert!(worst <= 1.0, "{name}: bricked against dense differs by {worst}/255 (allowed 1/255)");
    // The same texels are read; only the pool's size (fewer slots) changes the float rounding
    // of the texture coordinates, far below one 8-bit step.
    let (sd, _) = diff(&full, &sparse);
    assert!(sd <= 0.01, "{name}: sparse residency changes the image by {sd}/255 (allowed 0.01/255: texture-coordinate rounding)");
    assert!(ps.memory.atlas_bytes < pf.memory.atlas_bytes, "{name}: sparse bricks take less GPU memory");
}

#[test]
fn bricked_dvr_equals_dense() {
    check("betaGal DVR", &beta_gal_dvr(false));
}

#[test]
fn bricked_lit_dvr_equals_dense() {
    check("betaGal lit DVR", &beta_gal_dvr(true));
}

#[test]
fn bricked_isosurface_equals_dense() {
    let s = beta_gal();
    assert!(!s.volume_instances[0].display.isosurfaces.is_empty(), "betaGal's first picture is an isosurface");
    check("betaGal isosurface", &s);
}

/// A volume over the (forced) largest 3D texture is bricked in auto mode and renders like the
/// dense one; with bricking off it is refused, naming the volume, the limit and the fallbacks.
#[test]
fn a_volume_over_the_texture_limit_is_bricked() {
    let s = beta_gal_dvr(false);
    let n = s.volumes[0].dims;
    let small = StorageOptions { max_texture_3d: Some(n[0].min(n[1]).min(n[2]) - 8), ..storage(BrickMode::Auto, true) };
    let (auto, p) = render(&s, &small);
    assert!(p.atlas().grids[0].is_some(), "auto mode bricks a volume over the texture limit");
    let (dense, _) = render(&s, &storage(BrickMode::Never, true));
    assert!(diff(&auto, &dense).0 <= 1.0);
    let err = shared_renderer().prepare_with(&s, &StorageOptions { mode: BrickMode::Never, ..small }).err().expect("refused").to_string();
    assert!(err.contains("betaGal") && err.contains("largest 3D texture") && err.contains("--downsample"), "{err}");
}

/// A transfer-function edit inside what is resident is made in place; one that shows bricks
/// not on the GPU uploads them (a full prepare), and both equal a fresh prepare.
#[test]
fn edits_that_need_more_bricks_upload_them() {
    let g = gpu();
    let r = shared_renderer();
    let mut s = beta_gal_dvr(false);
    let o = storage(BrickMode::Always, true);
    let mut p = r.prepare_with(&s, &o).unwrap();
    let before = p.atlas().brick_counts().0;
    // Narrower: fewer bricks needed, in place.
    let st = s.volumes[0].stats;
    s.volume_instances[0].transfer = vrt::TransferFunction::grey((st.mean + 2.5 * st.std) as f32, st.max, 0.6);
    let u = r.update(&mut p, &s).unwrap();
    assert!(!u.writes.contains(&vrt::GpuWrite::Full), "{:?}", u.writes);
    // Wider: the low values too, bricks that were left out.
    s.volume_instances[0].transfer = vrt::TransferFunction::grey(st.mean as f32, st.max, 0.3);
    let u = r.update(&mut p, &s).unwrap();
    assert!(u.writes.contains(&vrt::GpuWrite::Full), "{:?}", u.writes);
    assert!(p.atlas().brick_counts().0 > before, "more bricks resident");
    assert_eq!(p.storage(), o, "prepared again with its own storage options");
    let mut t = r.create_target(64, 64).unwrap();
    r.render(&p, &mut t, &s.camera, &s.settings).unwrap();
    let edited = t.read_color(&g.device, &g.queue).unwrap();
    let (fresh, _) = render(&s, &o);
    assert_eq!(diff(&edited, &fresh).0, 0.0);
}

/// A budget smaller than the dense volume makes auto mode brick it sparsely (same image); a
/// budget smaller than that is refused with the need, the budget and the fallback flags, and
/// the downsampled volume fits it.
#[test]
fn a_memory_budget_picks_sparse_bricks_or_says_what_helps() {
    let s = beta_gal_dvr(false);
    let dense_bytes = s.volumes[0].voxel_count() * 2;
    let (dense, _) = render(&s, &storage(BrickMode::Never, true));
    let o = StorageOptions { memory_budget: Some(dense_bytes / 2), ..storage(BrickMode::Auto, true) };
    let (sparse, p) = render(&s, &o);
    assert!(p.atlas().grids[0].is_some() && p.atlas().bytes <= dense_bytes / 2);
    assert!(diff(&sparse, &dense).0 <= 1.0);
    let tiny = StorageOptions { memory_budget: Some(4096), ..o };
    let err = shared_renderer().prepare_with(&s, &tiny).err().expect("refused").to_string();
    assert!(err.contains("memory budget") && err.contains("--downsample") && err.contains("--region") && err.contains("betaGal"), "{err}");
    let mut small = s.clone();
    small.volumes[0] = small.volumes[0].downsample(8).unwrap();
    let big_enough = StorageOptions { memory_budget: Some(dense_bytes / 100), ..o };
    let (img, _) = render(&small, &big_enough);
    assert!(visible(&img) > 20, "the downsampled map fits and shows");
}

/// `--precision u8`: an f32 map stored in 8 bits takes half the GPU memory of R16Float and
/// renders close to it (the values rounded to 1/255 of the range); a budget between the two
/// sizes refuses the 16-bit volume naming `--precision u8`, and fits the 8-bit one.
#[test]
fn eight_bit_storage_halves_an_f32_map() {
    let s = beta_gal_dvr(false);
    let never = storage(BrickMode::Never, true);
    let (wide, pw) = render(&s, &never);
    let eight = StorageOptions { precision: vrt::precision::Precision::U8, ..never };
    let (narrow, pn) = render(&s, &eight);
    assert!(pn.atlas().slots[0].unwrap().texels == vrt::precision::Texels::Byte && pw.atlas().slots[0].unwrap().texels == vrt::precision::Texels::Half);
    let voxels = s.volumes[0].voxel_count();
    assert!(pn.memory.atlas_bytes < voxels + 4096 && pw.memory.atlas_bytes >= 2 * voxels, "{} and {} bytes", pn.memory.atlas_bytes, pw.memory.atlas_bytes);
    let (worst, mean) = diff(&wide, &narrow);
    eprintln!("betaGal DVR, 8-bit against 16-bit storage: max {worst:.2}/255, mean {mean:.3}/255");
    assert!(mean < 1.0 && worst < 24.0, "8-bit storage: mean {mean}/255, max {worst}/255 (allowed 1 and 24)");
    let budget = Some(voxels * 3 / 2);
    let err = shared_renderer().prepare_with(&s, &StorageOptions { memory_budget: budget, ..never }).err().expect("16-bit over the budget").to_string();
    assert!(err.contains("--precision u8"), "{err}");
    shared_renderer().prepare_with(&s, &StorageOptions { memory_budget: budget, ..eight }).expect("8-bit fits the budget");
}
