//! Shared helpers of the GPU tests: one device for the whole test binary (lavapipe in CI), and
//! small analytic scenes.
#![allow(dead_code)]

pub mod path;

use std::sync::OnceLock;

use glam::{Mat3, Mat4, Vec3};
use vrt::{Camera, Material, Mesh, Projection, Scene, TransferFunction, Volume, VoxelData};

pub struct Gpu {
    pub ctx: vrt::GpuContext,
}

pub fn gpu() -> &'static vrt::GpuContext {
    static G: OnceLock<vrt::GpuContext> = OnceLock::new();
    G.get_or_init(|| {
        let ctx = vrt::GpuContext::new(None).expect("a GPU adapter (CI installs lavapipe: mesa-vulkan-drivers)");
        eprintln!("test adapter: {}", vrt::gpu::describe_adapter(&ctx.info()));
        ctx
    })
}

/// A renderer that counts its work (`Renderer::work_counters`): the tests read the sample and
/// cell counts, and one pipeline per specialisation serves them all (tests/work_counters.rs
/// checks that the uncounted pipelines the viewer, the page and `vrt render` run draw the same).
pub fn renderer() -> vrt::Renderer {
    let g = gpu();
    let mut r = vrt::Renderer::new(&g.device, &g.queue).expect("renderer");
    r.work_counters = true;
    r
}

/// One renderer (default modes) for the whole test binary: lavapipe compiles each pipeline
/// variant once instead of once per test (the isosurface variants take it seconds each).
pub fn shared_renderer() -> &'static vrt::Renderer {
    static R: OnceLock<vrt::Renderer> = OnceLock::new();
    R.get_or_init(renderer)
}

/// Renders and returns the float colour buffer.
pub fn render_color(r: &vrt::Renderer, scene: &Scene) -> Vec<[f32; 4]> {
    let g = gpu();
    let p = r.prepare(scene).expect("prepare");
    let mut t = r.create_target(scene.settings.width, scene.settings.height).expect("target");
    r.render(&p, &mut t, &scene.camera, &scene.settings).expect("render");
    t.read_color(&g.device, &g.queue).expect("read back")
}

/// Renders once; returns the float colour buffer and the number of volume samples taken.
pub fn render_color_and_samples(r: &vrt::Renderer, scene: &Scene) -> (Vec<[f32; 4]>, u32) {
    let g = gpu();
    let p = r.prepare(scene).expect("prepare");
    let mut t = r.create_target(scene.settings.width, scene.settings.height).expect("target");
    t.clear_stats(&g.queue);
    r.render(&p, &mut t, &scene.camera, &scene.settings).expect("render");
    let samples = t.read_sample_count(&g.device, &g.queue).expect("samples");
    (t.read_color(&g.device, &g.queue).expect("read back"), samples)
}

/// A constant-valued f32 volume of n^3 voxels filling the unit cube [-0.5, 0.5]^3.
pub fn constant_volume(n: u32, value: f32) -> Volume {
    let voxel = 1.0 / n as f32;
    Volume::new(
        "const",
        [n, n, n],
        VoxelData::F32(vec![value; (n * n * n) as usize]),
        Vec3::splat(-0.5 + 0.5 * voxel),
        Mat3::from_diagonal(Vec3::splat(voxel)),
        "test",
    )
}

/// A field of n^3 voxels over [-0.5, 0.5]^3 whose value at voxel (x, y, z) is f(x, y, z).
pub fn field(name: &str, n: u32, f: impl Fn(u32, u32, u32) -> f32) -> Volume {
    let mut d = Vec::with_capacity((n * n * n) as usize);
    for z in 0..n {
        for y in 0..n {
            for x in 0..n {
                d.push(f(x, y, z));
            }
        }
    }
    let voxel = 1.0 / n as f32;
    Volume::new(name, [n, n, n], VoxelData::F32(d), Vec3::splat(-0.5 + 0.5 * voxel), Mat3::from_diagonal(Vec3::splat(voxel)), "test")
}

/// A square of side 2 in the z = 0 plane (two triangles) with one material.
pub fn quad(material: Material) -> Mesh {
    let p = vec![Vec3::new(-1.0, -1.0, 0.0), Vec3::new(1.0, -1.0, 0.0), Vec3::new(1.0, 1.0, 0.0), Vec3::new(-1.0, 1.0, 0.0)];
    Mesh::from_triangles("quad", p, vec![[0, 1, 2], [0, 2, 3]], material)
}

pub fn flat(rgb: [f32; 3], opacity: f32) -> Material {
    Material { diffuse: rgb, specular: [0.0; 3], shininess: 1.0, opacity, ..Default::default() }
}

/// An empty analytic scene: no lights, ambient 1 (surfaces show their diffuse colour exactly),
/// transparent black background, no AO, orthographic camera looking down -z.
pub fn analytic_scene(size: u32) -> Scene {
    let mut s = Scene::default();
    s.settings.width = size;
    s.settings.height = size;
    s.settings.ambient = 1.0;
    s.settings.background = [0.0; 4];
    s.settings.shadows = false;
    s.settings.early_termination = 1.0;
    s.camera = Camera { eye: Vec3::new(0.0, 0.0, 5.0), target: Vec3::ZERO, up: Vec3::Y, projection: Projection::Orthographic { height: 3.0 } };
    s
}

pub fn constant_tf(alpha: f32, rgb: [f32; 3]) -> TransferFunction {
    TransferFunction::constant(0.0, 2.0, [rgb[0], rgb[1], rgb[2], alpha])
}

pub fn scale(s: f32) -> Mat4 {
    Mat4::from_scale(Vec3::splat(s))
}

/// Two constant boxes [-1,1]^3 (alphas 0.1 red and 0.2 blue per voxel of 0.25), the second
/// shifted 0.5 along z, so that a central ray crosses the second alone for 0.5, both for 1.5 and
/// the first alone for 0.5; returns the scene (16x16) and that ray's closed-form colour
/// (extinctions add in the overlap, colours mix by them), front to back.
pub fn overlapping_boxes() -> (Scene, [f32; 4]) {
    let mut s = analytic_scene(16);
    let (a1, a2) = (0.1f32, 0.2f32);
    s.add_volume(constant_volume(8, 1.0), scale(2.0), constant_tf(a1, [1.0, 0.0, 0.0]));
    s.add_volume(constant_volume(8, 1.0), Mat4::from_translation(Vec3::new(0.0, 0.0, 0.5)) * scale(2.0), constant_tf(a2, [0.0, 0.0, 1.0]));
    let (s1, s2) = (-(1.0 - a1).ln() / 0.25, -(1.0 - a2).ln() / 0.25);
    let mut acc = [0.0f32; 4];
    let mut over = |rgb: [f32; 3], sigma: f32, l: f32| {
        let alpha = 1.0 - (-sigma * l).exp();
        let w = 1.0 - acc[3];
        for k in 0..3 {
            acc[k] += w * rgb[k] * alpha;
        }
        acc[3] += w * alpha;
    };
    over([0.0, 0.0, 1.0], s2, 0.5);
    over([s1 / (s1 + s2), 0.0, s2 / (s1 + s2)], s1 + s2, 1.5);
    over([1.0, 0.0, 0.0], s1, 0.5);
    (s, acc)
}
