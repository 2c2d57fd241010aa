//! Trajectory frames on the GPU: frame N of a molecule, reached by `Renderer::update` from
//! frame 0 (a `Change::MoleculeFrames`, the BVH rebuilt and written in place), renders the same
//! picture as a static molecule made with frame N's coordinates (max per-channel difference
//! below 1e-5 at 64x64 on lavapipe: the same primitives and the same BVH give the same hits).

mod common;

use std::sync::Arc;

use common::*;
use glam::{Mat4, Vec3};
use vrt::gpu::GpuWrite;
use vrt::molecule::trajectory::{Frame, Trajectory};
use vrt::molecule::{Atom, ColorBy, Element, Representation, Selection, Style};
use vrt::{Light, Molecule, Scene};

const N: u32 = 64;

fn positions(frame: usize) -> Vec<Vec3> {
    (0..40)
        .map(|i| {
            let t = i as f32 * 0.61;
            let base = Vec3::new(0.9 * t.cos(), 0.9 * t.sin(), 0.04 * i as f32 - 0.8) * (0.6 + 0.01 * i as f32);
            match frame {
                0 => base,
                // A rigid shift: the rebuilt tree has the same shape, so it is written in place.
                1 => base + Vec3::new(0.3, -0.2, 0.1),
                // Atoms moved apart (a different tree: in place or prepared again, either way).
                _ => base * 1.2 + Vec3::new(0.05 * (i % 3) as f32, -0.1, 0.0),
            }
        })
        .collect()
}

fn representation() -> Representation {
    let mut r = Representation::new(Style::BallAndStick);
    r.color = ColorBy::Chain;
    r.selection = Selection::parse("all").unwrap();
    r.atom_scale = 0.5;
    r
}

fn molecule(frame: usize) -> Molecule {
    let atoms: Vec<Atom> = positions(frame)
        .into_iter()
        .enumerate()
        .map(|(i, p)| Atom { chain: ["A", "B"][i % 2].into(), ..Atom::new(p, [Element::C, Element::N, Element::O][i % 3]) })
        .collect();
    let bonds = (0..39u32).map(|i| [i, i + 1]).collect();
    Molecule::from_atoms("traj", atoms, bonds)
}

fn scene(m: Molecule) -> Scene {
    let mut s = analytic_scene(N);
    s.settings.ambient = 0.3;
    s.settings.shadows = true;
    s.lights.push(Light::Directional { direction: Vec3::new(-0.3, -0.4, -1.0).normalize(), color: [1.0; 3], intensity: 1.0 });
    s.add_molecule(m, Mat4::IDENTITY, vec![representation()]);
    s
}

fn max_diff(a: &[[f32; 4]], b: &[[f32; 4]]) -> f32 {
    a.iter().zip(b).flat_map(|(x, y)| (0..4).map(move |c| (x[c] - y[c]).abs())).fold(0.0, f32::max)
}

#[test]
fn frame_n_renders_as_a_static_molecule_with_frame_n_coordinates() {
    let g = gpu();
    let r = shared_renderer();
    let mut m = molecule(0);
    let frames = (0..3).map(|f| Frame { positions: positions(f), ..Default::default() }).collect();
    m.trajectory = Some(Arc::new(Trajectory::from_frames(None, frames)));
    let mut s = scene(m);
    let mut p = r.prepare(&s).unwrap();
    let mut t = r.create_target(N, N).unwrap();
    let frame0 = render_color(r, &scene(molecule(0)));
    for f in [1usize, 2, 0] {
        s.molecules[0].set_frame(f).unwrap();
        let u = r.update(&mut p, &s).unwrap();
        if f == 1 {
            assert_eq!(u.writes, vec![GpuWrite::MoleculeFrame], "a rigid shift is written in place");
        } else {
            assert!(u.writes == vec![GpuWrite::MoleculeFrame] || u.is_full(), "frame {f}: {:?}", u.writes);
        }
        assert!(r.update(&mut p, &s).unwrap().is_empty(), "frame {f}: a second update changes nothing");
        r.render(&p, &mut t, &s.camera, &s.settings).unwrap();
        let moving = t.read_color(&g.device, &g.queue).unwrap();
        let fixed = render_color(r, &scene(molecule(f)));
        let covered = fixed.iter().filter(|c| c[3] > 0.5).count();
        assert!(covered > 200 && covered < (N * N) as usize, "frame {f}: {covered} pixels covered");
        let d = max_diff(&moving, &fixed);
        assert!(d < 1e-5, "frame {f}: the updated scene differs from the static molecule by {d}");
        if f != 0 {
            assert!(max_diff(&fixed, &frame0) > 0.1, "frame {f} must move the picture");
        }
    }
}
