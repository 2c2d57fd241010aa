//! Isosurfaces on the GPU against closed forms and a CPU reference of the surface the renderer
//! defines (the crossing of the trilinearly interpolated field, as stored in the atlas).
//!
//! The field is the distance to a centre, in voxels, clamped to [R - 4, R + 4] (the clamp keeps
//! the R16Float atlas's rounding small and never touches the cells the surface passes through).

mod common;

use common::*;
use glam::{Mat3, Vec3};
use vrt::{Camera, Projection, Scene, TransferFunction, Volume, VolumeDisplay, VoxelData};

const N: u32 = 40;
const R: f32 = 11.0; // sphere radius in voxels
const CENTRE: Vec3 = Vec3::new(20.13, 19.71, 20.37); // voxel coordinates (voxel i's centre is at i)

/// World position of voxel coordinate p (the volume fills [-0.5, 0.5]^3).
fn world_of(p: Vec3) -> Vec3 {
    (p + Vec3::splat(0.5)) / N as f32 - Vec3::splat(0.5)
}
fn voxel_of(w: Vec3) -> Vec3 {
    (w + Vec3::splat(0.5)) * N as f32 - Vec3::splat(0.5)
}

fn sphere_volume() -> Volume {
    let mut d = Vec::with_capacity((N * N * N) as usize);
    for z in 0..N {
        for y in 0..N {
            for x in 0..N {
                let r = (Vec3::new(x as f32, y as f32, z as f32) - CENTRE).length();
                d.push(r.clamp(R - 4.0, R + 4.0));
            }
        }
    }
    let voxel = 1.0 / N as f32;
    Volume::new("sphere", [N, N, N], VoxelData::F32(d), Vec3::splat(-0.5 + 0.5 * voxel), Mat3::from_diagonal(Vec3::splat(voxel)), "test")
}

/// The field as the atlas holds it (R16Float of the normalised value), back in data units.
struct StoredField {
    v: Vec<f32>,
}

impl StoredField {
    fn new(vol: &Volume) -> Self {
        let (lo, hi) = (vol.stats.min, vol.stats.max);
        let inv = 1.0 / (hi - lo);
        let mut v = Vec::new();
        vol.data.for_each(|x| v.push(lo + vrt::precision::f16_to_f32(vrt::precision::f32_to_f16(((x - lo) * inv).clamp(0.0, 1.0))) * (hi - lo)));
        Self { v }
    }
    fn at(&self, x: i32, y: i32, z: i32) -> f32 {
        let c = |i: i32| i.clamp(0, N as i32 - 1) as usize;
        self.v[c(x) + N as usize * (c(y) + N as usize * c(z))]
    }
    /// Trilinear interpolation at voxel coordinate p (clamped to the edge, as the sampler).
    fn sample(&self, p: Vec3) -> f32 {
        let p = p.clamp(Vec3::ZERO, Vec3::splat(N as f32 - 1.0));
        let i = p.floor();
        let f = p - i;
        let (x, y, z) = (i.x as i32, i.y as i32, i.z as i32);
        let l = |a: f32, b: f32, t: f32| a + (b - a) * t;
        let x00 = l(self.at(x, y, z), self.at(x + 1, y, z), f.x);
        let x10 = l(self.at(x, y + 1, z), self.at(x + 1, y + 1, z), f.x);
        let x01 = l(self.at(x, y, z + 1), self.at(x + 1, y, z + 1), f.x);
        let x11 = l(self.at(x, y + 1, z + 1), self.at(x + 1, y + 1, z + 1), f.x);
        l(l(x00, x10, f.y), l(x01, x11, f.y), f.z)
    }
    /// The first two crossings of R along the world ray (o, d): fine steps of 0.02 voxel, then bisection.
    fn crossings(&self, o: Vec3, d: Vec3) -> Vec<f32> {
        let voxel = 1.0 / N as f32;
        let (t0, t1) = box_hits(o, d);
        let mut out = Vec::new();
        if t1 <= t0 {
            return out;
        }
        let f = |t: f32| self.sample(voxel_of(o + d * t)) - R;
        let h = 0.02 * voxel;
        let mut a = t0;
        let mut fa = f(a);
        while a < t1 && out.len() < 2 {
            let b = (a + h).min(t1);
            let fb = f(b);
            if (fa >= 0.0) != (fb >= 0.0) {
                let (mut lo, mut hi, flo) = (a, b, fa);
                for _ in 0..40 {
                    let m = 0.5 * (lo + hi);
                    if (f(m) >= 0.0) == (flo >= 0.0) {
                        lo = m;
                    } else {
                        hi = m;
                    }
                }
                out.push(0.5 * (lo + hi));
            }
            a = b;
            fa = fb;
        }
        out
    }
}

/// Entry and exit t of the ray in the box [-0.5, 0.5]^3.
fn box_hits(o: Vec3, d: Vec3) -> (f32, f32) {
    let (mut t0, mut t1) = (0.0f32, f32::INFINITY);
    for a in 0..3 {
        if d[a].abs() < 1e-12 {
            if o[a].abs() > 0.5 {
                return (1.0, 0.0);
            }
            continue;
        }
        let (mut x, mut y) = ((-0.5 - o[a]) / d[a], (0.5 - o[a]) / d[a]);
        if x > y {
            std::mem::swap(&mut x, &mut y);
        }
        t0 = t0.max(x);
        t1 = t1.min(y);
    }
    (t0, t1)
}

fn iso_scene(perspective: bool, ess: bool, size: u32) -> Scene {
    let mut s = analytic_scene(size);
    let vol = sphere_volume();
    let tf = TransferFunction::constant(vol.stats.min, vol.stats.max, [0.0; 4]);
    let k = s.add_volume(vol, glam::Mat4::IDENTITY, tf);
    s.volume_instances[k].display = VolumeDisplay::isosurfaces(&[R]);
    s.settings.empty_space_skipping = ess;
    s.camera = if perspective {
        Camera::look_at(Vec3::new(0.25, 0.3, 1.0), Vec3::new(0.02, -0.01, 0.0), Vec3::Y, 40.0)
    } else {
        Camera { eye: Vec3::new(0.0, 0.0, 3.0), target: Vec3::ZERO, up: Vec3::Y, projection: Projection::Orthographic { height: 0.75 } }
    };
    s
}

/// Hit points and normals of the first isosurface crossing per pixel against the CPU reference
/// (within 1e-3 voxel along the ray), the analytic sphere (within the trilinear interpolation
/// bound 1/(4R) voxel of a distance field plus the atlas's f16 rounding) and the analytic
/// normal (within 1 degree).
fn check_sphere(perspective: bool, ess: bool) {
    let size = 40;
    let s = iso_scene(perspective, ess, size);
    let r = debug_iso_renderer();
    let img = render_color(r, &s);
    let field = StoredField::new(&s.volumes[0]);
    let basis = s.camera.basis(1.0);
    let voxel = 1.0 / N as f32;
    let f16_err = 0.5 * 2f32.powi(-11) * (s.volumes[0].stats.max - s.volumes[0].stats.min);
    // Trilinear error of a distance field: (h^2 / 8) * trace of its Hessian (2 / r, at r >= R - 1 in
    // the cells the surface crosses) over a unit gradient; plus the f16 rounding and the 1e-3 refinement.
    let analytic_bound = 1.0 / (4.0 * (R - 1.0)) + f16_err + 1e-3;
    let (mut hits, mut grazing) = (0, 0);
    let (mut worst_t, mut worst_r, mut worst_deg) = (0.0f32, 0.0f32, 0.0f32);
    for y in 0..size {
        for x in 0..size {
            let (o, d) = basis.ray(x as f32, y as f32, size, size);
            let got = img[(y * size + x) as usize];
            let cpu = field.crossings(o, d);
            // Rays that cross the surface twice within two steps (1 voxel) graze it: the march may
            // step over both crossings (the documented limit); they are counted, not compared.
            if cpu.len() == 2 && (cpu[1] - cpu[0]) < 1.0 * voxel {
                grazing += 1;
                continue;
            }
            match cpu.first() {
                None => assert!(got[3] < 0.0, "pixel {x},{y}: a hit at t = {} where the CPU finds none", got[3]),
                Some(&t) => {
                    assert!(got[3] >= 0.0, "pixel {x},{y}: no hit, the CPU finds one at t = {t}");
                    hits += 1;
                    worst_t = worst_t.max((got[3] - t).abs() / voxel);
                    let p = voxel_of(o + d * got[3]);
                    worst_r = worst_r.max(((p - CENTRE).length() - R).abs());
                    let n_true = (p - CENTRE).normalize();
                    let n = Vec3::new(got[0], got[1], got[2]);
                    let deg = n.dot(n_true).abs().min(1.0).acos().to_degrees();
                    worst_deg = worst_deg.max(deg);
                }
            }
        }
    }
    eprintln!("perspective {perspective} skipping {ess}: {hits} hits, {grazing} grazing; worst |t - t_cpu| {worst_t:.2e} voxel, worst |r - R| {worst_r:.2e} voxel (bound {analytic_bound:.2e}), worst normal {worst_deg:.3} deg");
    assert!(hits > 300, "the sphere should cover many pixels, covered {hits}");
    assert!(grazing < hits / 20, "{grazing} grazing pixels of {hits}");
    assert!(worst_t <= 1e-3, "worst hit error along the ray {worst_t} voxel > 1e-3");
    assert!(worst_r <= analytic_bound, "worst distance to the analytic sphere {worst_r} voxel > {analytic_bound}");
    assert!(worst_deg <= 1.0, "worst normal error {worst_deg} degrees > 1");
}

#[test]
fn sphere_orthographic_skipping_on() {
    check_sphere(false, true);
}

#[test]
fn sphere_orthographic_skipping_off() {
    check_sphere(false, false);
}

#[test]
fn sphere_perspective_skipping_on() {
    check_sphere(true, true);
}

#[test]
fn sphere_perspective_skipping_off() {
    check_sphere(true, false);
}

/// Skipping must not change the surface: the same hits with and without it, and fewer samples.
#[test]
fn skipping_does_not_change_the_surface() {
    let r = debug_iso_renderer();
    let a = render_color_and_samples(r, &iso_scene(true, true, 32));
    let b = render_color_and_samples(r, &iso_scene(true, false, 32));
    let worst = a.0.iter().zip(&b.0).map(|(x, y)| (x[3] - y[3]).abs()).fold(0.0f32, f32::max);
    assert!(worst * N as f32 <= 1e-3, "hits differ by {} voxel with skipping on and off", worst * N as f32);
    assert!(a.1 < b.1, "skipping took {} samples, no skipping {}", a.1, b.1);
}

/// A translucent isosurface inside a constant-density box: the box in front, over the surface,
/// over the box inside the sphere, over the surface again, over the back part, per pixel within
/// 2/255 of the closed form.
#[test]
fn translucent_isosurface_inside_a_constant_box() {
    let size = 32;
    let mut s = iso_scene(false, true, size);
    let (lo, hi) = (s.volumes[0].stats.min, s.volumes[0].stats.max);
    let box_rgb = [0.2, 0.6, 1.0];
    let box_alpha = 0.04f32; // per voxel
    s.volume_instances[0].transfer = TransferFunction::constant(lo, hi, [box_rgb[0], box_rgb[1], box_rgb[2], box_alpha]);
    let iso_rgb = [1.0, 0.5, 0.2];
    let a = 0.4f32;
    s.volume_instances[0].display.dvr = true;
    s.volume_instances[0].display.isosurfaces[0].color = iso_rgb;
    s.volume_instances[0].display.isosurfaces[0].opacity = a;
    s.camera.projection = Projection::Orthographic { height: 1.2 };
    let r = shared_renderer();
    let img = render_color(r, &s);
    let basis = s.camera.basis(1.0);
    let voxel = 1.0 / N as f32;
    let sigma = -(1.0 - box_alpha).ln() / voxel;
    let mut worst = 0.0f32;
    let mut through = 0;
    for y in 0..size {
        for x in 0..size {
            let (o, d) = basis.ray(x as f32, y as f32, size, size);
            let (t0, t3) = box_hits(o, d);
            // Analytic sphere crossings; pixels within a voxel of the silhouette are left out.
            let c = world_of(CENTRE);
            let b = (o - c).dot(d);
            let q = (o - c).length_squared() - b * b;
            let rw = R * voxel;
            let disc = rw * rw - q;
            if (q.sqrt() - rw).abs() < 1.5 * voxel {
                continue;
            }
            // Layers front to back: (rgb, alpha) straight colours.
            let mut layers: Vec<([f32; 3], f32)> = Vec::new();
            let slab = |l: f32| (box_rgb, 1.0 - (-sigma * l).exp());
            if disc > 0.0 {
                let (t1, t2) = (-b - disc.sqrt(), -b + disc.sqrt());
                layers.push(slab(t1 - t0));
                layers.push((iso_rgb, a));
                layers.push(slab(t2 - t1));
                layers.push((iso_rgb, a));
                layers.push(slab(t3 - t2));
                through += 1;
            } else {
                layers.push(slab((t3 - t0).max(0.0)));
            }
            let mut acc = [0.0f32; 4];
            for (rgb, al) in layers {
                let w = (1.0 - acc[3]) * al;
                for k in 0..3 {
                    acc[k] += w * rgb[k];
                }
                acc[3] += w;
            }
            let got = img[(y * size + x) as usize];
            for k in 0..4 {
                worst = worst.max((got[k] - acc[k]).abs());
            }
        }
    }
    assert!(through > 100, "only {through} pixels see the sphere");
    assert!(worst <= 2.0 / 255.0, "worst per-pixel error {worst} > 2/255");
}

/// A convex isosurface cannot shadow itself where it is lit: with shadow rays on (through the
/// isosurface) the image equals the one without, and it is lit at all.
#[test]
fn a_sphere_does_not_shadow_itself() {
    let size = 32;
    let mut s = iso_scene(true, true, size);
    s.lights.push(vrt::Light::Directional { direction: Vec3::new(-0.3, -0.5, -1.0).normalize(), color: [1.0; 3], intensity: 1.0 });
    s.settings.ambient = 0.1;
    let r = shared_renderer();
    s.settings.shadows = true;
    let lit = render_color(r, &s);
    s.settings.shadows = false;
    let unshadowed = render_color(r, &s);
    let worst = lit.iter().zip(&unshadowed).map(|(a, b)| (a[0] - b[0]).abs()).fold(0.0f32, f32::max);
    let brightest = lit.iter().map(|c| c[0]).fold(0.0f32, f32::max);
    assert!(brightest > 0.5, "the lit sphere's brightest pixel is {brightest}");
    assert!(worst <= 1.0 / 255.0, "shadow rays darken the convex sphere by up to {worst}");
}

/// One renderer writing the first isosurface hit's normal and t (debug_iso) for the binary:
/// lavapipe compiles each pipeline variant once.
fn debug_iso_renderer() -> &'static vrt::Renderer {
    static R: std::sync::OnceLock<vrt::Renderer> = std::sync::OnceLock::new();
    R.get_or_init(|| {
        let mut r = renderer();
        r.debug_iso = true;
        r
    })
}
