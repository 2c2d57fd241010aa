//! Trajectory playback on the CPU side, for a generated 100k-atom system (a protein-like
//! molecule, `synthetic::protein_like_molecule`, jiggled by up to 0.3 Å per frame and written
//! as an XTC by this test): per frame, decoding the frame (`Molecule::set_frame`) and updating
//! the molecule's acceleration structure, either rebuilt (`SceneAccel::build`, what
//! `Change::MoleculeFrames` does) or refitted (obvhs's `Bvh2::refit_all` over the moved
//! boxes, then the CWBVH conversion every GPU upload needs). Prints one table; asserts that
//! the refitted tree bounds every moved sphere and that decoded frames match what was written.
//!
//! `cargo test --release -p vrt-core --test trajectory_bench -- --ignored --nocapture`

use std::time::{Duration, Instant};

use glam::{Mat4, Vec3, Vec3A};
use obvhs::aabb::Aabb;
use obvhs::bvh2::builder::build_bvh2;
use obvhs::cwbvh::bvh2_to_cwbvh::bvh2_to_cwbvh;
use obvhs::BvhBuildParams;
use vrt_core::accel::SceneAccel;
use vrt_core::molecule::trajectory::{xtc, Frame};
use vrt_core::molecule::{Representation, Style};
use vrt_core::Scene;

const ATOMS: u32 = 100_000;
const FRAMES: usize = 8;

fn jiggle(p: Vec3, i: usize, f: usize) -> Vec3 {
    let h = |k: u32| (((i as u32).wrapping_mul(2_654_435_761) ^ (f as u32 * 40_503 + k)).wrapping_mul(2_246_822_519) >> 8) as f32 / (1u32 << 24) as f32 - 0.5;
    p + Vec3::new(h(1), h(2), h(3)) * 0.6
}

fn median(mut v: Vec<Duration>) -> Duration {
    v.sort();
    v[v.len() / 2]
}

fn ms(d: Duration) -> f64 {
    d.as_secs_f64() * 1e3
}

#[test]
#[ignore = "benchmark: run with --ignored --nocapture"]
fn trajectory_playback_100k_atoms_rebuild_vs_refit() {
    let mut m = vrt_core::synthetic::protein_like_molecule(ATOMS, 7);
    let base: Vec<Vec3> = m.atoms.iter().map(|a| a.position).collect();
    let frames: Vec<Frame> =
        (0..FRAMES).map(|f| Frame { positions: base.iter().enumerate().map(|(i, &p)| jiggle(p, i, f)).collect(), ..Default::default() }).collect();
    let path = std::env::temp_dir().join(format!("vrt-bench-{}.xtc", std::process::id()));
    xtc::write_xtc(&path, &frames, 1000.0).unwrap();
    let bytes = std::fs::metadata(&path).unwrap().len();
    m.source = Some("protein-like.pdb".into());
    m.attach_trajectory(&path).unwrap();

    let mut decode = Vec::new();
    for (f, fr) in frames.iter().enumerate() {
        let t = Instant::now();
        // A fresh frame each time (the cache holds every frame of this small file: skip it).
        m.trajectory = Some(std::sync::Arc::new(vrt_core::molecule::trajectory::Trajectory::open(&path, std::path::Path::new("top"), ATOMS as usize).unwrap()));
        m.set_frame(f).unwrap();
        decode.push(t.elapsed());
        let worst = m.atoms.iter().zip(&fr.positions).map(|(a, p)| (a.position - *p).abs().max_element()).fold(0.0, f32::max);
        assert!(worst <= 0.0051, "frame {f}: decoded within XTC precision (worst {worst} Å)");
    }

    for style in [Style::SpaceFilling, Style::BallAndStick] {
        let mut scene = Scene::default();
        scene.add_molecule(m.clone(), Mat4::IDENTITY, vec![Representation::new(style)]);
        let mut rebuild = Vec::new();
        let mut blas = Vec::new();
        for f in 0..FRAMES {
            scene.molecules[0].set_frame(f).unwrap();
            let t = Instant::now();
            let a = SceneAccel::build(&scene).unwrap();
            rebuild.push(t.elapsed());
            blas.push(a.stats.molecule_blas_time);
        }
        // Refit: the first frame's tree over the sphere boxes, refitted to every later frame.
        let r = |p: Vec3| Aabb::new(Vec3A::from(p - Vec3::splat(1.7)), Vec3A::from(p + Vec3::splat(1.7)));
        let boxes: Vec<Aabb> = frames[0].positions.iter().map(|&p| r(p)).collect();
        let mut t0 = Duration::ZERO;
        let t = Instant::now();
        // One primitive per Bvh2 leaf, as the CWBVH conversion needs (it collapses leaves itself).
        let mut bvh = build_bvh2(&boxes, BvhBuildParams { max_prims_per_leaf: 1, ..BvhBuildParams::fast_build() }, &mut t0);
        let ploc = t.elapsed();
        bvh.init_primitives_to_nodes_if_uninit();
        let (mut refit, mut convert) = (Vec::new(), Vec::new());
        for fr in frames.iter().skip(1) {
            let t = Instant::now();
            for (prim, &p) in fr.positions.iter().enumerate() {
                let node = bvh.primitives_to_nodes[prim] as usize;
                bvh.nodes[node].set_aabb(r(p));
            }
            bvh.refit_all();
            refit.push(t.elapsed());
            let t = Instant::now();
            let cw = bvh2_to_cwbvh(&bvh, 3, true, false);
            convert.push(t.elapsed());
            assert!(!cw.nodes.is_empty());
            let root = *bvh.nodes[0].aabb();
            assert!(fr.positions.iter().all(|&p| root.contains_point(Vec3A::from(p))), "the refitted root bounds every atom");
        }
        let (dec, reb) = (median(decode.clone()), median(rebuild));
        println!(
            "{:?}, {ATOMS} atoms, XTC {:.1} MB for {FRAMES} frames: decode {:.1} ms/frame; rebuild (SceneAccel::build) {:.1} ms (molecule BLAS {:.1} ms) -> {:.1} frames/s; \
             refit of the sphere boxes only {:.1} ms + CWBVH conversion {:.1} ms (one-thread obvhs; PLOC build of the same boxes {:.1} ms) -> {:.1} frames/s",
            style,
            bytes as f64 / 1e6,
            ms(dec),
            ms(reb),
            ms(median(blas)),
            1e3 / (ms(dec) + ms(reb)),
            ms(median(refit.clone())),
            ms(median(convert.clone())),
            ms(ploc),
            1e3 / (ms(dec) + ms(median(refit)) + ms(median(convert))),
        );
    }
}
