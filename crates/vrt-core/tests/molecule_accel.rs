//! The molecule group of the BVH: the CPU traversal (the reference the GPU is tested against)
//! against brute force over every primitive, layout checks, instancing through assemblies, and
//! degenerate molecules (coincident atoms) that must still build and be hit.

use glam::{Mat4, Quat, Vec3};
use vrt_core::accel::molecules::{cylinder_interval, sphere_interval};
use vrt_core::accel::SceneAccel;
use vrt_core::molecule::{Assembly, Atom, ColorBy, Element, Representation, Style};
use vrt_core::{Molecule, Scene};

fn rng(seed: &mut u32) -> f32 {
    *seed = seed.wrapping_mul(1664525).wrapping_add(1013904223);
    (*seed >> 8) as f32 / (1u32 << 24) as f32
}

fn random_molecule(n: usize, seed: u32) -> Molecule {
    let mut s = seed;
    let pts: Vec<Vec3> = (0..n).map(|_| Vec3::new(rng(&mut s), rng(&mut s), rng(&mut s)) * 10.0 - 5.0).collect();
    let mut bonds = Vec::new();
    for i in 0..n {
        for j in i + 1..n {
            if pts[i].distance(pts[j]) < 1.8 {
                bonds.push([i as u32, j as u32]);
            }
        }
    }
    Molecule::from_atoms("random", pts.into_iter().map(|p| Atom::new(p, Element::C)).collect(), bonds)
}

/// Closest hit by testing every primitive of every copy in world space.
fn brute_force(scene: &Scene, o: Vec3, d: Vec3) -> Option<f32> {
    let mut best: Option<f32> = None;
    for mi in &scene.molecule_instances {
        let m = &scene.molecules[mi.molecule];
        let g = vrt_core::molecule::build_geometry(m, &mi.representations);
        for op in m.assembly_operators(mi.assembly.as_deref()).unwrap() {
            let w2o = (mi.transform * op).inverse();
            let (oo, od) = (w2o.transform_point3(o), w2o.transform_vector3(d));
            let ivs = g
                .spheres
                .iter()
                .filter_map(|s| sphere_interval(s.center, s.radius, oo, od))
                .chain(g.cylinders.iter().filter_map(|c| cylinder_interval(c.p0, c.p1, c.radius, oo, od)));
            for iv in ivs {
                if let Some((t, _)) = iv.nearest(0.0, best.unwrap_or(f32::INFINITY)) {
                    best = Some(t);
                }
            }
        }
    }
    best
}

#[test]
fn cpu_traversal_finds_the_brute_force_closest_hit() {
    let mut scene = Scene::default();
    let mut m = random_molecule(300, 5);
    m.assemblies.push(Assembly {
        id: "1".into(),
        operators: vec![Mat4::IDENTITY, Mat4::from_rotation_translation(Quat::from_rotation_y(1.0), Vec3::new(12.0, 0.0, 0.0))],
        parts: Vec::new(),
    });
    let mut sticks = Representation::new(Style::Licorice);
    sticks.color = ColorBy::Chain;
    let mut balls = Representation::new(Style::BallAndStick);
    balls.atom_scale = 0.3;
    let i = scene.add_molecule(m, Mat4::from_scale(Vec3::new(1.0, 1.3, 0.8)), vec![sticks, balls]);
    scene.molecule_instances[i].assembly = Some("1".into());
    let acc = SceneAccel::build(&scene).unwrap();
    acc.check_layout().unwrap();
    assert_eq!(acc.molecule_instances.len(), 2, "one TLAS entry per assembly copy");
    assert_eq!(acc.molecule_blas.len(), 1, "copies share one BLAS");
    let mut s = 99u32;
    let (mut hits, mut agree) = (0, 0);
    for _ in 0..2000 {
        let o = Vec3::new(rng(&mut s) * 30.0 - 9.0, rng(&mut s) * 20.0 - 10.0, 30.0);
        let target = Vec3::new(rng(&mut s) * 24.0 - 6.0, rng(&mut s) * 12.0 - 6.0, rng(&mut s) * 8.0 - 4.0);
        let d = (target - o).normalize();
        let cpu = acc.closest_molecule_hit(o, d, 0.0, f32::INFINITY).map(|h| h.t);
        let bf = brute_force(&scene, o, d);
        hits += usize::from(bf.is_some());
        agree += usize::from(match (cpu, bf) {
            (None, None) => true,
            (Some(a), Some(b)) => (a - b).abs() <= 1e-4 * b.max(1.0),
            _ => false,
        });
    }
    assert!(hits > 500, "{hits} rays hit");
    assert_eq!(agree, 2000, "the traversal must equal brute force on every ray");
}

#[test]
fn coincident_atoms_build_a_shallow_enough_tree_and_are_hit() {
    // 2,000 atoms at one point (a broken file, or hydrogens without coordinates).
    let atoms = (0..2000).map(|_| Atom::new(Vec3::new(1.0, 2.0, 3.0), Element::C)).collect();
    let mut scene = Scene::default();
    scene.add_molecule(Molecule::from_atoms("pile", atoms, vec![]), Mat4::IDENTITY, vec![Representation::new(Style::SpaceFilling)]);
    let acc = SceneAccel::build(&scene).expect("coincident atoms must build");
    acc.check_layout().unwrap();
    assert!(acc.stats.molecule_stack_needed as usize <= vrt_core::accel::TRAVERSAL_STACK_SIZE);
    let h = acc.closest_molecule_hit(Vec3::new(1.0, 2.0, 10.0), Vec3::NEG_Z, 0.0, f32::INFINITY).expect("hit");
    let r = Element::C.vdw_radius();
    assert!((h.t - (7.0 - r)).abs() < 1e-4, "t {} vs {}", h.t, 7.0 - r);
}

#[test]
fn solid_intervals_match_their_closed_forms() {
    // Sphere of radius 2 at the origin, ray along x at height 1: enters at -sqrt(3), leaves at sqrt(3).
    let iv = sphere_interval(Vec3::ZERO, 2.0, Vec3::new(-10.0, 1.0, 0.0), Vec3::X).unwrap();
    assert!((iv.t_in - (10.0 - 3f32.sqrt())).abs() < 1e-5 && (iv.t_out - (10.0 + 3f32.sqrt())).abs() < 1e-5);
    // A direction of length 2 halves t.
    let iv2 = sphere_interval(Vec3::ZERO, 2.0, Vec3::new(-10.0, 1.0, 0.0), Vec3::X * 2.0).unwrap();
    assert!((iv2.t_in - iv.t_in / 2.0).abs() < 1e-5);
    // Cylinder along z from 0 to 4, radius 1: a ray along z through its axis hits the caps.
    let c = cylinder_interval(Vec3::ZERO, Vec3::new(0.0, 0.0, 4.0), 1.0, Vec3::new(0.5, 0.0, -3.0), Vec3::Z).unwrap();
    assert_eq!((c.code_in, c.code_out), (1, 2));
    assert!((c.t_in - 3.0).abs() < 1e-6 && (c.t_out - 7.0).abs() < 1e-6);
    // Across the side at height 2: enters and leaves the side at x = -1, 1.
    let c = cylinder_interval(Vec3::ZERO, Vec3::new(0.0, 0.0, 4.0), 1.0, Vec3::new(-5.0, 0.0, 2.0), Vec3::X).unwrap();
    assert_eq!((c.code_in, c.code_out), (0, 0));
    assert!((c.t_in - 4.0).abs() < 1e-6 && (c.t_out - 6.0).abs() < 1e-6);
    // Passing beyond the cap: no hit.
    assert!(cylinder_interval(Vec3::ZERO, Vec3::new(0.0, 0.0, 4.0), 1.0, Vec3::new(-5.0, 0.0, 4.5), Vec3::X).is_none());
    // A ray starting inside leaves through the side: nearest() in (0, inf) is the exit.
    let c = cylinder_interval(Vec3::ZERO, Vec3::new(0.0, 0.0, 4.0), 1.0, Vec3::new(0.0, 0.0, 2.0), Vec3::X).unwrap();
    assert_eq!(c.nearest(0.0, f32::INFINITY), Some((1.0, 0)));
    assert_eq!(c.crossings(0.0, f32::INFINITY), 1);
}

#[test]
fn geometry_bounds_contain_the_built_geometry() {
    let m = random_molecule(200, 11);
    for style in [Style::SpaceFilling, Style::BallAndStick, Style::Licorice] {
        let reps = vec![Representation::new(style)];
        let (glo, ghi) = vrt_core::molecule::build_geometry(&m, &reps).bounds().unwrap();
        let (lo, hi) = vrt_core::molecule::geometry_bounds(&m, &reps).unwrap();
        assert!(lo.cmple(glo).all() && hi.cmpge(ghi).all(), "{style:?}: {lo:?}..{hi:?} does not contain {glo:?}..{ghi:?}");
        // Padded by at most the largest radius: not much larger than the geometry.
        assert!((glo - lo).max_element() < 1.0 && (hi - ghi).max_element() < 1.0, "{style:?}: too loose");
    }
}

/// A molecule large enough for the split BLAS conversion (>= 65,536 primitives) and for several
/// chunks of the parallel `prim_refs` fill, drawn as two assembly parts that name chains (so
/// each part's BLAS holds a subset): layout checks, and the traversal against brute force over
/// the parts' own primitives.
#[test]
fn large_molecule_with_chain_parts_matches_brute_force() {
    use vrt_core::molecule::AssemblyPart;
    let mut m = vrt_core::synthetic::protein_like_molecule(40_000, 9);
    let chains: Vec<String> = m.chains().iter().map(|c| c.to_string()).collect();
    let (first, rest) = chains.split_at(25);
    let shift = Mat4::from_translation(Vec3::new(0.0, 0.0, 90.0));
    m.assemblies.push(Assembly {
        id: "1".into(),
        operators: vec![Mat4::IDENTITY, shift],
        parts: vec![
            AssemblyPart { chains: first.to_vec(), operators: vec![Mat4::IDENTITY, shift] },
            AssemblyPart { chains: rest.to_vec(), operators: vec![Mat4::IDENTITY] },
        ],
    });
    let mut scene = Scene::default();
    let i = scene.add_molecule(m, Mat4::IDENTITY, vec![Representation::new(Style::BallAndStick)]);
    scene.molecule_instances[i].assembly = Some("1".into());
    let acc = SceneAccel::build(&scene).unwrap();
    acc.check_layout().unwrap();
    let m = &scene.molecules[0];
    let g = vrt_core::molecule::build_geometry(m, &scene.molecule_instances[0].representations);
    assert!(g.spheres.len() + g.cylinders.len() > 70_000);
    assert_eq!(acc.molecule_blas.len(), 2, "one BLAS per part");
    assert_eq!(acc.molecule_instances.len(), 3, "part 1 twice, part 2 once");
    assert_eq!(acc.spheres.len(), g.spheres.len());
    assert!(acc.stats.molecule_stack_needed as usize <= vrt_core::accel::TRAVERSAL_STACK_SIZE);
    let parts = m.assembly_parts(Some("1")).unwrap();
    let brute = |o: Vec3, d: Vec3| -> Option<f32> {
        let mut best: Option<f32> = None;
        for (chains, ops) in &parts {
            let keep = |atom: u32| chains.contains(&m.atoms[atom as usize].chain);
            for op in ops {
                let w2o = op.inverse();
                let (oo, od) = (w2o.transform_point3(o), w2o.transform_vector3(d));
                let ivs = g
                    .spheres
                    .iter()
                    .filter(|s| keep(s.atom))
                    .filter_map(|s| sphere_interval(s.center, s.radius, oo, od))
                    .chain(g.cylinders.iter().filter(|c| keep(c.atoms[0])).filter_map(|c| cylinder_interval(c.p0, c.p1, c.radius, oo, od)));
                for iv in ivs {
                    if let Some((t, _)) = iv.nearest(0.0, best.unwrap_or(f32::INFINITY)) {
                        best = Some(t);
                    }
                }
            }
        }
        best
    };
    let (lo, hi) = m.bounds().unwrap();
    let (c, r) = ((lo + hi) * 0.5, (hi - lo).length() * 0.5);
    let mut s = 3u32;
    let (mut hits, mut agree) = (0, 0);
    let n = 150;
    for _ in 0..n {
        let o = c + Vec3::new(rng(&mut s) - 0.5, rng(&mut s) - 0.5, 2.0) * 2.0 * r;
        let target = c + Vec3::new(rng(&mut s) - 0.5, rng(&mut s) - 0.5, rng(&mut s) * 3.0 - 0.5) * r;
        let d = (target - o).normalize();
        let cpu = acc.closest_molecule_hit(o, d, 0.0, f32::INFINITY).map(|h| h.t);
        let bf = brute(o, d);
        hits += usize::from(bf.is_some());
        agree += usize::from(match (cpu, bf) {
            (None, None) => true,
            (Some(a), Some(b)) => (a - b).abs() <= 1e-4 * b.max(1.0),
            _ => false,
        });
    }
    assert!(hits > n / 3, "{hits} rays hit");
    assert_eq!(agree, n, "the traversal must equal brute force on every ray");
}
