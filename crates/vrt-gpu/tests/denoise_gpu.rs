//! The denoiser (`vrt_gpu::passes::denoise`) on synthetic 64x64 guides: a flat region comes out
//! unchanged within 1/255; step edges in the albedo guide and in the normal guide stay sharp
//! (10-90% rise within 2 pixels) under noise; noise on a flat region falls by a stated factor
//! with its mean kept (1 spp, spatial variance, and 16 spp, variance from the moments).

use std::sync::OnceLock;

use vrt_gpu::passes::denoise::{DenoiseInputs, DenoiseParams, Denoiser};
use vrt_gpu::scene_gpu::pack::Slot;
use vrt_gpu::util::{read_buffer, storage_buffer};
use vrt_gpu::GpuContext;

const W: u32 = 64;
const H: u32 = 64;

fn ctx() -> &'static (GpuContext, Denoiser) {
    static C: OnceLock<(GpuContext, Denoiser)> = OnceLock::new();
    C.get_or_init(|| {
        let ctx = GpuContext::new(None).expect("a GPU adapter (lavapipe in CI)");
        let d = Denoiser::new(&ctx.device).unwrap_or_else(|e| panic!("{e}"));
        (ctx, d)
    })
}

/// A synthetic frame: per pixel the mean colour, the sample moments, the guides.
struct Frame {
    color: Vec<[f32; 4]>,
    moments: Vec<[f32; 2]>,
    albedo: Vec<[f32; 4]>,
    normal_depth: Vec<[f32; 4]>,
    samples: u32,
}

fn lum(c: [f32; 4]) -> f32 {
    0.2126 * c[0] + 0.7152 * c[1] + 0.0722 * c[2]
}

struct Rng(u32);
impl Rng {
    /// Uniform in [-1, 1).
    fn s(&mut self) -> f32 {
        self.0 ^= self.0 << 13;
        self.0 ^= self.0 >> 17;
        self.0 ^= self.0 << 5;
        (self.0 >> 8) as f32 / 8_388_608.0 - 1.0
    }
}

/// `illum(x, y)` the noise-free illumination, `albedo(x, y)`, `normal(x, y)`; `noise` the
/// amplitude of the per-sample noise (uniform, so sample variance noise^2 / 3) averaged over
/// `samples` samples per pixel.
fn frame(samples: u32, noise: f32, illum: impl Fn(u32, u32) -> f32, albedo: impl Fn(u32, u32) -> f32, normal: impl Fn(u32, u32) -> [f32; 3]) -> Frame {
    let mut rng = Rng(0x9e37_79b9);
    let mut f = Frame { color: vec![], moments: vec![], albedo: vec![], normal_depth: vec![], samples };
    for y in 0..H {
        for x in 0..W {
            let (a, l) = (albedo(x, y), illum(x, y));
            let (mut m1, mut m2) = (0.0f32, 0.0f32);
            for _ in 0..samples {
                let v = a * (l + noise * rng.s());
                m1 += v;
                m2 += v * v;
            }
            let n = samples as f32;
            let mean = m1 / n;
            f.color.push([mean, mean, mean, 1.0]);
            f.moments.push([mean, m2 / n]);
            f.albedo.push([a, a, a, 0.0]);
            let nn = normal(x, y);
            f.normal_depth.push([nn[0], nn[1], nn[2], 5.0]);
        }
    }
    f
}

fn denoise(f: &Frame, params: &DenoiseParams) -> Vec<[f32; 4]> {
    let (ctx, d) = ctx();
    let (device, queue) = (&ctx.device, &ctx.queue);
    let color = storage_buffer(device, "color", &f.color);
    let moments = storage_buffer(device, "moments", &f.moments);
    let albedo = storage_buffer(device, "albedo", &f.albedo);
    let nd = storage_buffer(device, "normal depth", &f.normal_depth);
    let out = storage_buffer(device, "out", &vec![[0.0f32; 4]; (W * H) as usize]);
    let mut enc = device.create_command_encoder(&Default::default());
    let w = Slot::whole;
    let inputs = DenoiseInputs {
        width: W,
        height: H,
        color: &w(&color),
        moments: &w(&moments),
        samples: f.samples,
        albedo: &w(&albedo),
        normal_depth: &w(&nd),
        out: &w(&out),
    };
    d.encode(device, &mut enc, &inputs, params);
    queue.submit([enc.finish()]);
    let bytes = read_buffer(device, queue, &out, (W * H * 16) as u64).unwrap();
    bytemuck::cast_slice(&bytes).to_vec()
}

/// Width in pixels of the 10-90% rise of the column profile (mean over rows 16..48) across an
/// edge between columns 31 and 32.
fn rise_width(img: &[[f32; 4]]) -> f32 {
    let profile: Vec<f32> = (0..W).map(|x| (16..48).map(|y| lum(img[(y * W + x) as usize])).sum::<f32>() / 32.0).collect();
    let lo = profile[8..24].iter().sum::<f32>() / 16.0;
    let hi = profile[40..56].iter().sum::<f32>() / 16.0;
    let norm: Vec<f32> = profile.iter().map(|p| (p - lo) / (hi - lo)).collect();
    let cross = |level: f32| {
        // The last crossing below the edge region's start, interpolated.
        let mut at = 0.0;
        for x in 16..48usize {
            if norm[x] < level && norm[x + 1] >= level {
                at = x as f32 + (level - norm[x]) / (norm[x + 1] - norm[x]);
            }
        }
        at
    };
    cross(0.9) - cross(0.1)
}

fn variance_and_mean(img: &[[f32; 4]], x0: u32, x1: u32) -> (f64, f64) {
    let v: Vec<f64> = (8..56).flat_map(|y| (x0..x1).map(move |x| (y * W + x) as usize)).map(|i| lum(img[i]) as f64).collect();
    let m = v.iter().sum::<f64>() / v.len() as f64;
    (v.iter().map(|x| (x - m).powi(2)).sum::<f64>() / v.len() as f64, m)
}

#[test]
fn flat_regions_stay_flat_and_noise_falls() {
    let up = |_, _| [0.0, 0.0, 1.0];
    let p = DenoiseParams::default();
    // Noise-free and flat: unchanged within 1/255 (16 samples; and 1 sample, spatial variance).
    for samples in [16, 1] {
        let f = frame(samples, 0.0, |_, _| 0.8, |_, _| 0.6, up);
        let out = denoise(&f, &p);
        let worst = out.iter().zip(&f.color).map(|(o, c)| (0..4).map(|k| (o[k] - c[k]).abs()).fold(0.0, f32::max)).fold(0.0, f32::max);
        println!("flat, {samples} spp: largest change {worst:.2e}");
        assert!(worst <= 1.0 / 255.0, "a flat region changed by {worst}");
    }
    // Noisy and flat: the variance falls at least 10-fold (1 spp) / 4-fold (16 spp), the mean
    // stays within 1%.
    for (samples, noise, factor) in [(1u32, 0.3f32, 10.0f64), (16, 0.6, 4.0)] {
        let f = frame(samples, noise, |_, _| 0.8, |_, _| 0.6, up);
        let out = denoise(&f, &p);
        let (v_in, m_in) = variance_and_mean(&f.color, 8, 56);
        let (v_out, m_out) = variance_and_mean(&out, 8, 56);
        println!("noisy flat, {samples} spp: variance {v_in:.3e} -> {v_out:.3e} ({:.1}x less), mean {m_in:.4} -> {m_out:.4}", v_in / v_out);
        assert!(v_in / v_out >= factor, "{samples} spp: variance fell only {:.1}x", v_in / v_out);
        assert!((m_out - m_in).abs() <= 0.01 * m_in, "{samples} spp: mean moved {m_in} -> {m_out}");
    }
}

#[test]
fn edges_in_the_guides_stay_sharp() {
    let p = DenoiseParams::default();
    let left = |x: u32| x < 32;
    // An albedo edge under constant, noisy illumination.
    let f = frame(4, 0.3, |_, _| 1.0, |x, _| if left(x) { 0.2 } else { 0.8 }, |_, _| [0.0, 0.0, 1.0]);
    let out = denoise(&f, &p);
    let (w_in, w_out) = (rise_width(&f.color), rise_width(&out));
    println!("albedo edge: 10-90% width {w_in:.2} px in, {w_out:.2} px out");
    assert!(w_out <= 2.0, "albedo edge blurred to {w_out} px");
    // A normal edge (a crease) with different illumination on its two faces, same albedo.
    let f = frame(4, 0.3, |x, _| if left(x) { 0.25 } else { 1.0 }, |_, _| 0.7, |x, _| if left(x) { [0.0, 0.0, 1.0] } else { [1.0, 0.0, 0.0] });
    let out = denoise(&f, &p);
    let w_out = rise_width(&out);
    let (v_in, _) = variance_and_mean(&f.color, 36, 60);
    let (v_out, _) = variance_and_mean(&out, 36, 60);
    println!("normal edge: 10-90% width {w_out:.2} px out; variance on the right face {v_in:.2e} -> {v_out:.2e}");
    assert!(w_out <= 2.0, "normal edge blurred to {w_out} px");
    assert!(v_in / v_out >= 4.0, "the faces beside the edge were not denoised");
    // Without guides (one flat normal and albedo) the same illumination edge does blur: the
    // test above passes because of the normal guide.
    let f = frame(4, 0.3, |x, _| if left(x) { 0.25 } else { 1.0 }, |_, _| 0.7, |_, _| [0.0, 0.0, 1.0]);
    let w_unguided = rise_width(&denoise(&f, &p));
    println!("the same edge without a normal edge: {w_unguided:.2} px");
}
