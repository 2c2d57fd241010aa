//! Scene-wide clipping planes (`Scene::clip_planes`): they clip every volume instance (the
//! transmittance through a clipped constant box is exp(-sigma L') for the analytic shortened
//! path, alone and intersected with an instance's own plane); with `surfaces` they also clip
//! meshes and molecules, which then show what lies behind or their own inside and cast no
//! shadow from the clipped part; `Renderer::update` rewrites only the clipping data when planes
//! move, are toggled, added or removed.

mod common;

use common::*;
use glam::{Mat4, Vec3};
use vrt::gpu::GpuWrite;
use vrt::molecule::{Atom, ColorBy, Element, Representation, Selection, Style};
use vrt::{ClipPlane, Light, Molecule, Scene, SceneClipPlane};

fn plane(point: [f32; 3], normal: [f32; 3], surfaces: bool) -> SceneClipPlane {
    SceneClipPlane { point, normal, surfaces }
}

/// A constant box filling [-1, 1]^3 with opacity `alpha` per 0.25 voxel; returns sigma.
fn constant_box(s: &mut Scene, alpha: f32) -> f32 {
    s.add_volume(constant_volume(8, 1.0), scale(2.0), constant_tf(alpha, [1.0; 3]));
    -(1.0 - alpha).ln() / 0.25
}

/// Worst per-pixel error of the transmittance against exp(-sigma L(x, z-range)) over the
/// pixels whose rays cross the box (|x|, |y| < 1 with a pixel of margin); `path` is the
/// clipped path length of the ray at world (x, y).
fn worst_transmittance_error(s: &Scene, img: &[[f32; 4]], sigma: f32, path: impl Fn(f32, f32) -> f32) -> (f32, usize) {
    let n = s.settings.width;
    let basis = s.camera.basis(1.0);
    let (mut worst, mut count) = (0.0f32, 0);
    for y in 0..n {
        for x in 0..n {
            let (o, _) = basis.ray(x as f32, y as f32, n, n);
            if o.x.abs() > 0.9 || o.y.abs() > 0.9 {
                continue;
            }
            let got = 1.0 - img[(y * n + x) as usize][3];
            worst = worst.max((got - (-sigma * path(o.x, o.y)).exp()).abs());
            count += 1;
        }
    }
    (worst, count)
}

#[test]
fn a_scene_plane_shortens_the_path_through_a_constant_box_per_pixel() {
    let r = shared_renderer();
    let mut s = analytic_scene(16);
    let sigma = constant_box(&mut s, 0.2);
    // Keep x + z >= 0: the ray at x crosses z in [max(-1, -x), 1], L = 1 + x (|x| <= 1).
    s.clip_planes = vec![plane([0.0; 3], [1.0, 0.0, 1.0], false)];
    let img = render_color(r, &s);
    let (worst, count) = worst_transmittance_error(&s, &img, sigma, |x, _| 1.0 + x);
    assert!(count >= 100, "{count} pixels");
    assert!(worst < 1e-3, "scene plane: worst transmittance error {worst}");
}

#[test]
fn a_scene_plane_and_an_instance_plane_clip_to_their_intersection() {
    let r = shared_renderer();
    let mut s = analytic_scene(16);
    let sigma = constant_box(&mut s, 0.2);
    // Scene: keep z <= 0.3 (also clipping surfaces, of which there are none); instance: keep
    // x + z >= 0. The ray at x crosses z in [max(-1, -x), 0.3].
    s.clip_planes = vec![plane([0.0, 0.0, 0.3], [0.0, 0.0, -1.0], true)];
    s.volume_instances[0].display.clip_planes = vec![ClipPlane { point: [0.0; 3], normal: [1.0, 0.0, 1.0] }];
    let img = render_color(r, &s);
    let (worst, _) = worst_transmittance_error(&s, &img, sigma, |x, _| (0.3 - (-x).max(-1.0)).max(0.0));
    assert!(worst < 1e-3, "scene and instance planes: worst transmittance error {worst}");
    // The scene plane alone: L = 1.3 everywhere.
    s.volume_instances[0].display.clip_planes.clear();
    let img = render_color(r, &s);
    let (worst, _) = worst_transmittance_error(&s, &img, sigma, |_, _| 1.3);
    assert!(worst < 1e-3, "scene plane alone: worst transmittance error {worst}");
}

fn white_sphere(radius: f32) -> Representation {
    let mut r = Representation::new(Style::Licorice);
    r.color = ColorBy::Uniform([1.0, 1.0, 1.0]);
    r.selection = Selection::parse("all").unwrap();
    r.material.specular = [0.0; 3];
    r.bond_radius = radius;
    r
}

const RED: [f32; 3] = [1.0, 0.0, 0.0];
const GREEN: [f32; 3] = [0.0, 1.0, 0.0];

/// The plane of the surface tests: keep x - z + 0.5 >= 0. It cuts z = 0.5 at x = 0 and keeps
/// all of z = -0.5 inside |x| < 1.
fn cut() -> SceneClipPlane {
    plane([0.0, 0.0, 0.5], [1.0, 0.0, -1.0], true)
}
fn kept(p: Vec3) -> f32 {
    p.x - p.z + 0.5
}

#[test]
fn a_surface_plane_opens_a_quad_onto_what_lies_behind() {
    let r = shared_renderer();
    let mut s = analytic_scene(32);
    // Red quad at z = 0.5 in front of a green one at z = -0.5 (both 2 x 2; ambient 1, no lights).
    s.add_mesh(quad(flat(RED, 1.0)), Mat4::from_translation(Vec3::new(0.0, 0.0, 0.5)));
    s.add_mesh(quad(flat(GREEN, 1.0)), Mat4::from_translation(Vec3::new(0.0, 0.0, -0.5)));
    let basis = s.camera.basis(1.0);
    let px = 3.0 / 32.0;
    let check = |img: &[[f32; 4]], clipped: bool| {
        let (mut red, mut green) = (0, 0);
        for y in 0..32 {
            for x in 0..32 {
                let (o, _) = basis.ray(x as f32, y as f32, 32, 32);
                if o.x.abs() > 1.0 - px || o.y.abs() > 1.0 - px || (clipped && o.x.abs() < 1.5 * px) {
                    continue; // off the quads, or within a pixel and a half of the cut
                }
                let c = img[y as usize * 32 + x as usize];
                let want = if clipped && o.x < 0.0 { GREEN } else { RED };
                assert!((0..3).all(|k| (c[k] - want[k]).abs() < 1e-4) && c[3] == 1.0, "pixel {x},{y} (x = {}): {c:?}, expected {want:?}", o.x);
                if want == RED {
                    red += 1;
                } else {
                    green += 1;
                }
            }
        }
        (red, green)
    };
    // Without clipping (and with a plane that clips volumes only) the front quad is whole.
    let whole = render_color(r, &s);
    assert_eq!(check(&whole, false).1, 0);
    s.clip_planes = vec![SceneClipPlane { surfaces: false, ..cut() }];
    assert_eq!(render_color(r, &s), whole, "a plane without `surfaces` changed a mesh");
    // Clipping surfaces: left of x = 0 the red quad is gone and the green one shows.
    s.clip_planes = vec![cut()];
    let (red, green) = check(&render_color(r, &s), true);
    assert!(red > 150 && green > 150, "{red} red and {green} green pixels");
}

#[test]
fn a_surface_plane_opens_a_sphere_onto_its_inside_and_what_lies_behind() {
    let r = shared_renderer();
    let n = 32u32;
    let mut s = analytic_scene(n);
    let (c, radius) = (Vec3::new(0.0, 0.0, 0.5), 0.95f32);
    let mol = Molecule::from_atoms("ball", vec![Atom::new(c, Element::C)], vec![]);
    s.add_molecule(mol, Mat4::IDENTITY, vec![white_sphere(radius)]);
    s.add_mesh(quad(flat(GREEN, 1.0)), Mat4::from_translation(Vec3::new(0.0, 0.0, -0.5)));
    s.clip_planes = vec![cut()];
    let img = render_color(r, &s);
    let basis = s.camera.basis(1.0);
    let px = 3.0 / n as f32;
    // Each pixel's ray is the exact one (`RayBasis::ray`), so only crossings within a fifth of a
    // pixel of the plane or the silhouette are left out.
    let margin = 0.2 * px;
    let (mut front, mut inside, mut behind) = (0, 0, 0);
    for y in 0..n {
        for x in 0..n {
            let (o, _) = basis.ray(x as f32, y as f32, n, n);
            let q2 = radius * radius - (o.x - c.x).powi(2) - (o.y - c.y).powi(2);
            if q2.abs() < 2.0 * radius * margin || o.x.abs() > 1.0 - px || o.y.abs() > 1.0 - px {
                continue; // the silhouette, or off the quad
            }
            // The ray along -z enters the sphere at z_in and leaves at z_out; a crossing
            // counts only on the kept side of the plane.
            let want = if q2 > 0.0 {
                let h = q2.sqrt();
                let (p_in, p_out) = (Vec3::new(o.x, o.y, c.z + h), Vec3::new(o.x, o.y, c.z - h));
                let (k_in, k_out) = (kept(p_in) / 2f32.sqrt(), kept(p_out) / 2f32.sqrt());
                if k_in.abs() < margin || k_out.abs() < margin {
                    continue;
                }
                if k_in > 0.0 {
                    front += 1;
                    [1.0; 3]
                } else if k_out > 0.0 {
                    inside += 1; // the far side of the sphere, seen from inside
                    [1.0; 3]
                } else {
                    behind += 1;
                    GREEN
                }
            } else {
                GREEN
            };
            let got = img[(y * n + x) as usize];
            assert!((0..3).all(|k| (got[k] - want[k]).abs() < 1e-4), "pixel {x},{y} ({}, {}): {got:?}, expected {want:?}", o.x, o.y);
        }
    }
    assert!(front > 10 && inside > 30 && behind > 10, "{front} front, {inside} inside, {behind} behind");
}

#[test]
fn clipped_surfaces_cast_no_shadow() {
    let r = shared_renderer();
    let n = 48u32;
    let mut s = analytic_scene(n);
    s.settings.shadows = true;
    s.settings.ambient = 0.2;
    // White ground z = 0 (3 x 3); an occluder 0.8 x 0.8 at z = 1; an oblique light shifts its
    // shadow by tan(theta) in x, to x in [0.146, 0.946], partly beside the occluder's image.
    s.add_mesh(quad(flat([1.0; 3], 1.0)), scale(1.5));
    s.add_mesh(quad(flat([1.0; 3], 1.0)), Mat4::from_translation(Vec3::new(0.0, 0.0, 1.0)) * scale(0.4));
    let theta = 0.5f32;
    s.lights.push(Light::Directional { direction: Vec3::new(theta.sin(), 0.0, -theta.cos()), color: [1.0; 3], intensity: 1.0 });
    let lit = 0.2 + theta.cos();
    let shift = theta.tan();
    let basis = s.camera.basis(1.0);
    let px = 3.0 / n as f32;
    // The ground pixels beside the occluder's image: (x, y, in its shadow?).
    let mut ground = Vec::new();
    for y in 0..n {
        for x in 0..n {
            let (o, _) = basis.ray(x as f32, y as f32, n, n);
            let near = |a: f32, b: f32| (a - b).abs() < 1.5 * px;
            if o.x.abs() > 1.4 || o.y.abs() > 1.4 || (o.x.abs() < 0.4 + 1.5 * px && o.y.abs() < 0.4 + 1.5 * px) {
                continue; // off the ground, or the occluder's image
            }
            if near(o.x, -0.4 + shift) || near(o.x, 0.4 + shift) || near(o.y.abs(), 0.4) {
                continue; // the shadow's edge
            }
            let shadowed = o.x > -0.4 + shift && o.x < 0.4 + shift && o.y.abs() < 0.4;
            ground.push(((y * n + x) as usize, shadowed));
        }
    }
    assert!(ground.iter().filter(|g| g.1).count() > 30);
    let check = |img: &[[f32; 4]], occluded: bool, what: &str| {
        for &(i, shadowed) in &ground {
            let want = if shadowed && occluded { 0.2 } else { lit };
            assert!((img[i][0] - want).abs() < 1e-3, "{what}: ground pixel {i}: {}, expected {want}", img[i][0]);
        }
    };
    check(&render_color(r, &s), true, "no clipping");
    // Keep z <= 0.75: the occluder is gone for every ray, its shadow too; the ground is whole.
    s.clip_planes = vec![plane([0.0, 0.0, 0.75], [0.0, 0.0, -1.0], true)];
    check(&render_color(r, &s), false, "occluder clipped");
    // The same plane for volumes only leaves the shadow.
    s.clip_planes[0].surfaces = false;
    check(&render_color(r, &s), true, "volumes-only plane");
}

#[test]
fn moving_toggling_adding_and_removing_planes_rewrites_only_the_clips() {
    let r = shared_renderer();
    let g = gpu();
    let mut s = analytic_scene(16);
    constant_box(&mut s, 0.2);
    s.add_mesh(quad(flat(RED, 1.0)), Mat4::IDENTITY);
    s.clip_planes = vec![plane([0.0; 3], [1.0, 0.0, 0.0], true)];
    let mut p = r.prepare(&s).unwrap();
    let render = |p: &vrt::PreparedScene, s: &Scene| {
        let mut t = r.create_target(16, 16).unwrap();
        r.render(p, &mut t, &s.camera, &s.settings).unwrap();
        t.read_rgba8(&g.device, &g.queue).unwrap()
    };
    type Step = (&'static str, Box<dyn Fn(&mut Scene)>, Vec<GpuWrite>);
    let steps: Vec<Step> = vec![
        ("move", Box::new(|s: &mut Scene| s.clip_planes[0].point = [0.3, 0.0, 0.0]), vec![GpuWrite::Clips]),
        ("tilt", Box::new(|s: &mut Scene| s.clip_planes[0].normal = [1.0, 1.0, 0.2]), vec![GpuWrite::Clips]),
        ("toggle surfaces", Box::new(|s: &mut Scene| s.clip_planes[0].surfaces = false), vec![GpuWrite::Clips]),
        ("add a scene plane", Box::new(|s: &mut Scene| s.clip_planes.push(plane([0.0, 0.0, 0.2], [0.0, 0.0, -1.0], true))), vec![GpuWrite::Clips]),
        (
            "remove a scene plane",
            Box::new(|s: &mut Scene| {
                s.clip_planes.remove(0);
            }),
            vec![GpuWrite::Clips],
        ),
        (
            "add an instance plane",
            Box::new(|s: &mut Scene| s.volume_instances[0].display.clip_planes.push(ClipPlane { point: [0.0; 3], normal: [0.0, 1.0, 0.0] })),
            vec![GpuWrite::Clips, GpuWrite::VolumeInfo(0)],
        ),
        ("move the instance plane", Box::new(|s: &mut Scene| s.volume_instances[0].display.clip_planes[0].point = [0.0, -0.4, 0.0]), vec![GpuWrite::Clips]),
        (
            "add an instance box",
            Box::new(|s: &mut Scene| s.volume_instances[0].display.clip_box = Some(vrt::ClipBox { min: [1.0; 3], max: [5.0; 3] })),
            vec![GpuWrite::Clips, GpuWrite::VolumeInfo(0)],
        ),
    ];
    for (what, change, writes) in steps {
        change(&mut s);
        let u = r.update(&mut p, &s).unwrap();
        assert_eq!(u.writes, writes, "{what}");
        assert_eq!(render(&p, &s), render(&r.prepare(&s).unwrap(), &s), "{what}: the update draws what a fresh upload draws");
        assert!(r.update(&mut p, &s).unwrap().is_empty(), "{what}: a second update wrote something");
    }
    // Bad planes are errors, not panics, and leave the upload as it was.
    for (what, bad) in [
        ("nine planes", vec![plane([0.0; 3], [1.0, 0.0, 0.0], false); 9]),
        ("a zero normal", vec![plane([0.0; 3], [0.0; 3], false)]),
        ("a NaN point", vec![plane([f32::NAN, 0.0, 0.0], [1.0, 0.0, 0.0], false)]),
    ] {
        let mut bad_scene = s.clone();
        bad_scene.clip_planes = bad;
        let e = r.update(&mut p, &bad_scene).expect_err(what).to_string();
        assert!(e.contains("clipping plane") || e.contains("at most 8"), "{what}: {e}");
        assert!(r.prepare(&bad_scene).is_err(), "{what}: prepare accepted it");
    }
    assert!(r.update(&mut p, &s).unwrap().is_empty());
}

fn load(text: &str) -> Result<Scene, String> {
    vrt::scene_file::load_scene_str(text, std::path::Path::new("."), std::path::Path::new("clip.toml")).map_err(|e| e.to_string())
}

#[test]
fn scene_file_clip_planes_parse_round_trip_and_reject_bad_input() {
    let s =
        load("[[clip_planes]]\npoint = [0, 0, 0.5]\nnormal = [0, 0, -1]\nsurfaces = true\n\n[[clip_planes]]\npoint = [1, 2, 3]\nnormal = [1, 0, 0]\n").unwrap();
    assert_eq!(s.clip_planes, vec![plane([0.0, 0.0, 0.5], [0.0, 0.0, -1.0], true), plane([1.0, 2.0, 3.0], [1.0, 0.0, 0.0], false)]);
    // Saved and loaded again: the same planes (`surfaces = false` is the default, left out).
    let text = vrt::scene_file::scene_to_string(&s, std::path::Path::new("."), std::path::Path::new("clip.toml")).unwrap();
    assert_eq!(text.matches("surfaces").count(), 1, "{text}");
    assert_eq!(load(&text).unwrap().clip_planes, s.clip_planes);
    // Bad input: clear errors naming the problem.
    let nine = "[[clip_planes]]\npoint = [0, 0, 0]\nnormal = [0, 0, 1]\n".repeat(9);
    for (text, expect) in [
        (nine.as_str(), "9 scene clipping planes but at most 8"),
        ("[[clip_planes]]\npoint = [0, 0, 0]\nnormal = [0, 0, 0]\n", "non-zero normal"),
        ("[[clip_planes]]\npoint = [nan, 0, 0]\nnormal = [0, 0, 1]\n", "finite point"),
        ("[[clip_planes]]\npoint = [0, 0, 0]\nnormal = [0, inf, 1]\n", "finite, non-zero normal"),
        ("[[clip_planes]]\npoint = [0, 0, 0]\nnormal = [0, 0, 1]\nsurface = true\n", "unknown field `surface`"),
        ("[[clip_planes]]\npoint = [0, 0]\nnormal = [0, 0, 1]\n", "point"),
    ] {
        let e = load(text).expect_err(expect);
        assert!(e.contains(expect) && e.contains("clip.toml"), "expected {expect:?} in: {e}");
    }
}

#[test]
fn the_scene_clip_plane_flag_parses_and_rejects_bad_input() {
    use vrt::cli::render::parse_scene_clip_plane;
    assert_eq!(parse_scene_clip_plane("0,0,0.5,0,0,-1").unwrap(), plane([0.0, 0.0, 0.5], [0.0, 0.0, -1.0], false));
    assert_eq!(parse_scene_clip_plane("1, 2, 3, 1, 0, 0, surfaces").unwrap(), plane([1.0, 2.0, 3.0], [1.0, 0.0, 0.0], true));
    for (bad, expect) in
        [("0,0,0,0,0", "six numbers"), ("0,0,0,0,0,0", "non-zero normal"), ("0,0,0,1,0,0,meshes", "comma-separated numbers"), ("nan,0,0,1,0,0", "finite")]
    {
        let e = format!("{:#}", parse_scene_clip_plane(bad).expect_err(bad));
        assert!(e.contains(expect), "{bad}: expected {expect:?} in: {e}");
    }
}
