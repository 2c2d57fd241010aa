//! The distance walk of empty-space skipping (`SkipWalk::Distance`): the GPU distance transform
//! of the macrocell grid against a brute-force search, and the image of the distance walk
//! against the cell-by-cell walk and against no skipping, on sparse Gaussian-blob fields seen
//! through perspective and orthographic cameras, one volume and two overlapping ones, with and
//! without the adaptive step and with an isosurface. The cells-visited counter must drop.

mod common;

use common::*;
use glam::{Mat4, Vec3};
use vrt::{Camera, ControlPoint, Projection, Scene, SkipWalk, TransferFunction, VolumeDisplay};

/// n^3 voxels over [-0.5, 0.5]^3 holding a few Gaussian blobs (radius `s` voxels) at fixed
/// fractional positions: mostly empty space, as a cryo-EM map of a small complex in a big box.
fn blobs(n: u32, centres: &[[f32; 3]], s: f32) -> vrt::Volume {
    let nf = n as f32;
    field("blobs", n, |x, y, z| {
        let p = Vec3::new(x as f32, y as f32, z as f32);
        centres.iter().map(|c| (-(p - Vec3::from(*c) * nf).length_squared() / (2.0 * s * s)).exp()).sum::<f32>()
    })
}

const CENTRES: [[f32; 3]; 5] = [[0.2, 0.25, 0.3], [0.75, 0.3, 0.6], [0.5, 0.7, 0.2], [0.3, 0.8, 0.8], [0.8, 0.75, 0.85]];

fn blob_transfer() -> TransferFunction {
    TransferFunction::new(vec![
        ControlPoint { value: 0.0, rgba: [0.0; 4], albedo: None },
        ControlPoint { value: 0.25, rgba: [0.3, 0.5, 1.0, 0.0], albedo: None },
        ControlPoint { value: 0.4, rgba: [0.9, 0.7, 0.4, 0.3], albedo: None },
        ControlPoint { value: 1.0, rgba: [1.0, 0.9, 0.8, 0.9], albedo: None },
    ])
}

fn blob_scene(orthographic: bool) -> Scene {
    let mut s = Scene::default();
    s.add_volume(blobs(96, &CENTRES, 4.5), Mat4::from_scale(Vec3::splat(2.0)), blob_transfer());
    s.camera = Camera::look_at(Vec3::new(0.7, 0.9, 3.3), Vec3::ZERO, Vec3::Y, 40.0);
    if orthographic {
        s.camera.projection = Projection::Orthographic { height: 2.4 };
    }
    s.settings.width = 64;
    s.settings.height = 48;
    s.settings.background = [0.0; 4];
    s.settings.shadows = false;
    s.settings.adaptive_step = 0.0;
    s
}

struct Frame {
    color: Vec<[f32; 4]>,
    samples: u32,
    cells: u32,
}

fn render(s: &Scene) -> Frame {
    let g = gpu();
    let r = shared_renderer();
    let p = r.prepare(s).expect("prepare");
    let mut t = r.create_target(s.settings.width, s.settings.height).expect("target");
    t.clear_stats(&g.queue);
    r.render(&p, &mut t, &s.camera, &s.settings).expect("render");
    Frame {
        samples: t.read_sample_count(&g.device, &g.queue).expect("samples"),
        cells: t.read_cell_count(&g.device, &g.queue).expect("cells"),
        color: t.read_color(&g.device, &g.queue).expect("read back"),
    }
}

fn worst(a: &[[f32; 4]], b: &[[f32; 4]]) -> f32 {
    a.iter().zip(b).flat_map(|(x, y)| (0..4).map(move |k| (x[k] - y[k]).abs())).fold(0.0, f32::max)
}

/// Renders with no skipping, the cell walk and the distance walk; checks the images and that
/// the distance walk examines fewer cells. Returns (cells/ray of the cell walk, of the distance
/// walk) for the message.
fn compare_walks(mut s: Scene, what: &str, min_cut: f64) -> (f64, f64) {
    let pixels = (s.settings.width * s.settings.height) as f64;
    s.settings.empty_space_skipping = false;
    let none = render(&s);
    assert_eq!(none.cells, 0, "{what}: no skipping examined {} cells", none.cells);
    s.settings.empty_space_skipping = true;
    s.settings.skip_walk = SkipWalk::Cells;
    let cells = render(&s);
    s.settings.skip_walk = SkipWalk::Distance;
    let dist = render(&s);
    // The distance walk samples the same grid steps in occupied cells as the cell walk (it
    // only skips more of the empty ones, whose samples are exactly zero): the same image. The
    // 1e-6 allows for a grid snap at a cube exit computed from another face than the cell's.
    let d_cells = worst(&dist.color, &cells.color);
    assert!(d_cells <= 1e-6, "{what}: distance walk differs from the cell walk by {d_cells}");
    if s.settings.adaptive_step == 0.0 {
        let d_none = worst(&dist.color, &none.color);
        assert!(d_none <= 1.0 / 255.0, "{what}: distance walk differs from no skipping by {d_none} (> 1/255)");
    }
    let lit = none.color.iter().filter(|c| c[3] > 0.05).count();
    let (pc, pd) = (cells.cells as f64 / pixels, dist.cells as f64 / pixels);
    eprintln!(
        "{what}: {lit} pixels lit; worst channel vs cell walk {d_cells:e}, vs no skipping {:e}; cells/ray {pc:.2} (cell walk) -> {pd:.2} (distance walk); samples {} (none) {} (cells) {} (distance)",
        worst(&dist.color, &none.color),
        none.samples,
        cells.samples,
        dist.samples
    );
    assert!(lit > 100 && lit < none.color.len(), "{what}: {lit} of {} pixels show the volume", none.color.len());
    assert!(cells.cells > 0, "{what}: the cell walk examined no cells");
    assert!(pd <= (1.0 - min_cut) * pc, "{what}: the distance walk examined {pd:.2} cells per ray against {pc:.2} for the cell walk");
    assert!(dist.samples <= cells.samples, "{what}: the distance walk took more samples ({}) than the cell walk ({})", dist.samples, cells.samples);
    (pc, pd)
}

#[test]
fn distance_walk_matches_the_cell_walk_perspective() {
    compare_walks(blob_scene(false), "perspective", 0.3);
}

#[test]
fn distance_walk_matches_the_cell_walk_orthographic() {
    compare_walks(blob_scene(true), "orthographic", 0.3);
}

#[test]
fn distance_walk_matches_the_cell_walk_with_the_adaptive_step() {
    let mut s = blob_scene(false);
    s.settings.adaptive_step = vrt::settings::DEFAULT_ADAPTIVE_STEP;
    compare_walks(s, "adaptive step", 0.3);
}

/// Two overlapping boxes (the overlap loop of march_volumes skips for both at once).
#[test]
fn distance_walk_matches_the_cell_walk_in_overlapping_volumes() {
    let mut s = blob_scene(false);
    let second = blobs(64, &[[0.3, 0.4, 0.6], [0.7, 0.6, 0.3]], 2.5);
    s.add_volume(second, Mat4::from_translation(Vec3::new(0.4, 0.1, 0.2)) * Mat4::from_scale(Vec3::splat(1.5)), blob_transfer());
    compare_walks(s, "overlap", 0.2);
}

/// An isosurface with DVR: crossings are found in the same steps by either walk.
#[test]
fn distance_walk_matches_the_cell_walk_with_an_isosurface() {
    let mut s = blob_scene(false);
    let mut d = VolumeDisplay::isosurfaces(&[0.6]);
    d.dvr = true;
    s.volume_instances[0].display = d;
    s.lights.push(vrt::Light::default_key());
    compare_walks(s, "isosurface", 0.2);
}

/// The GPU distance of every empty cell equals the brute-force Chebyshev distance to the
/// nearest occupied cell (capped), on the occupancy the GPU classified; occupied cells keep a
/// positive extinction.
#[test]
fn gpu_distance_transform_matches_brute_force() {
    let g = gpu();
    let r = shared_renderer();
    let check = |s: &Scene, what: &str| -> (usize, usize) {
        let p = r.prepare(s).expect("prepare");
        let b = p.macrocell_buffer().read(&g.device, &g.queue).unwrap();
        let cells: &[u32] = bytemuck::cast_slice(&b);
        let st = &p.states()[0];
        let dims = st.mc_dims.map(|d| d as usize);
        let n = dims[0] * dims[1] * dims[2];
        let v: Vec<f32> = cells[st.first_macrocell as usize..][..n].iter().map(|&c| f32::from_bits(c)).collect();
        let occupied: Vec<[usize; 3]> = (0..n).filter(|&i| v[i] > 0.0).map(|i| [i % dims[0], (i / dims[0]) % dims[1], i / (dims[0] * dims[1])]).collect();
        let cap = vrt::gpu::layout::MACROCELL_DISTANCE_CAP as usize;
        let mut wrong = 0;
        for (i, &value) in v.iter().enumerate() {
            if value > 0.0 {
                continue;
            }
            let c = [i % dims[0], (i / dims[0]) % dims[1], i / (dims[0] * dims[1])];
            let brute = occupied.iter().map(|o| (0..3).map(|k| o[k].abs_diff(c[k])).max().unwrap()).min().unwrap_or(cap).min(cap);
            if value != -(brute as f32) {
                wrong += 1;
                if wrong < 5 {
                    eprintln!("{what}: cell {c:?} holds {value}, brute force {brute}");
                }
            }
        }
        assert_eq!(wrong, 0, "{what}: {wrong} of {n} cells hold a distance other than the brute-force one");
        (occupied.len(), n)
    };
    // Sparse blobs: both kinds of cell, distances from 1 to several cells.
    let s = blob_scene(false);
    let (occ, n) = check(&s, "blobs");
    assert!(occ > 0 && occ * 4 < n, "blobs: {occ} of {n} cells occupied (the test needs mostly empty space)");
    // A column of 38 cells with one occupied end: distances 1..=37, capped at the cap.
    let mut col = Scene::default();
    let v = vrt::Volume::new(
        "column",
        [8, 8, 300],
        vrt::VoxelData::F32((0..8 * 8 * 300).map(|i| if i / 64 < 4 { 1.0 } else { 0.0 }).collect()),
        Vec3::ZERO,
        glam::Mat3::from_diagonal(Vec3::splat(0.01)),
        "test",
    );
    col.add_volume(v, Mat4::IDENTITY, blob_transfer());
    check(&col, "column");
    // No occupied cell at all: every cell holds the cap.
    let mut none = blob_scene(false);
    none.volume_instances[0].transfer = TransferFunction::new(vec![
        ControlPoint { value: 0.0, rgba: [0.0; 4], albedo: None },
        ControlPoint { value: 1.5, rgba: [0.0; 4], albedo: None },
        ControlPoint { value: 2.0, rgba: [1.0; 4], albedo: None },
    ]);
    let (occ_none, _) = check(&none, "empty");
    assert_eq!(occ_none, 0, "a transfer function zero over the whole field left cells occupied");
    // After a transfer-function edit the distances follow the new classification.
    let mut p = r.prepare(&s).unwrap();
    let tf = TransferFunction::new(vec![
        ControlPoint { value: 0.0, rgba: [0.0; 4], albedo: None },
        ControlPoint { value: 0.8, rgba: [0.0; 4], albedo: None },
        ControlPoint { value: 1.0, rgba: [1.0; 4], albedo: None },
    ]);
    r.set_transfer(&mut p, 0, &tf).unwrap();
    let mut edited = s.clone();
    edited.volume_instances[0].transfer = tf;
    let read = |p: &vrt::PreparedScene| -> Vec<u32> {
        let b = p.macrocell_buffer().read(&g.device, &g.queue).unwrap();
        bytemuck::cast_slice(&b).to_vec()
    };
    let fresh = r.prepare(&edited).unwrap();
    assert_eq!(read(&p), read(&fresh), "reclassified cells (distances included) differ from a fresh upload's");
    assert_ne!(read(&p), read(&r.prepare(&s).unwrap()), "the transfer-function edit changed no cell");
}
