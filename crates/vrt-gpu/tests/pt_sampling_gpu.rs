//! The path tracer's sampling libraries on the GPU (shaders/lib/pt_bsdf.wgsl, pt_env.wgsl,
//! pt_light_functions.wgsl) through the test-only entries of shaders/pt_sampling_test.wgsl:
//! one invocation per sample, statistics on the CPU. Every Monte Carlo comparison allows
//! `Z` standard errors (computed from the samples themselves) plus a stated absolute slack.
//! Shared harness: tests/support/pt_harness.rs.

mod support;

use glam::Vec3;
use support::pt_harness::{cos_weighted_rect_irradiance, light_record, Harness, Rng, Stats, Z};
use vrt_core::environment::{EnvironmentLight, EnvironmentMap, EnvironmentSampler};
use vrt_core::Light;

/// Samples per (material, wo) pair.
const N_BSDF: usize = 32768;

struct MatCase {
    name: &'static str,
    base: [f32; 3],
    roughness: f32,
    metalness: f32,
    transmission: f32,
    ior: f32,
    thin: bool,
}

const fn case(name: &'static str, base: [f32; 3], roughness: f32, metalness: f32, transmission: f32, ior: f32, thin: bool) -> MatCase {
    MatCase { name, base, roughness, metalness, transmission, ior, thin }
}

const CASES: &[MatCase] = &[
    case("white lambert (ior 1)", [1.0; 3], 0.5, 0.0, 0.0, 1.0, true),
    case("plastic r0.3", [0.8, 0.5, 0.3], 0.3, 0.0, 0.0, 1.5, true),
    case("gold r0.7", [0.9, 0.6, 0.2], 0.7, 1.0, 0.0, 1.5, true),
    case("half metal r0.4", [0.7; 3], 0.4, 0.5, 0.0, 1.5, true),
    case("rough glass r0.4", [1.0; 3], 0.4, 0.0, 1.0, 1.5, false),
    case("tinted glass r0.6 t0.7", [0.9, 0.8, 0.6], 0.6, 0.0, 0.7, 1.33, false),
    case("thin translucent t0.5", [0.6, 0.7, 0.8], 0.5, 0.0, 0.5, 1.5, true),
    case("white metal r1", [1.0; 3], 1.0, 1.0, 0.0, 1.5, true),
    case("white coat r0.25", [1.0; 3], 0.25, 0.0, 0.0, 1.5, true),
    case("white coat r1", [1.0; 3], 1.0, 0.0, 0.0, 1.5, true),
];

#[test]
fn bsdf_sampling_matches_evaluation() {
    let h = Harness::get();
    let mut rng = Rng(0x1234_5678);
    // The normal is tilted off +Z so that the basis code is exercised; wo at two angles, on
    // the normal's side (and for the glass also from inside).
    let n = Vec3::new(0.3, -0.2, 0.93).normalize();
    let t = n.any_orthonormal_vector();
    let mut jobs = Vec::new();
    for (ci, c) in CASES.iter().enumerate() {
        let mut wos = vec![(n * 0.8 + t * 0.6).normalize(), (n * 0.3 + t * 0.954).normalize()];
        if !c.thin {
            wos.push((-n * 0.7 + t * 0.714).normalize());
        }
        for wo in wos {
            jobs.push((ci, wo));
        }
    }
    let mut input = Vec::with_capacity(jobs.len() * N_BSDF * 6);
    for &(ci, wo) in &jobs {
        let c = &CASES[ci];
        for _ in 0..N_BSDF {
            let wi = rng.sphere();
            input.push([c.base[0], c.base[1], c.base[2], c.roughness]);
            input.push([c.metalness, c.transmission, c.ior, c.thin as u32 as f32]);
            input.push([n.x, n.y, n.z, 0.0]);
            input.push([wo.x, wo.y, wo.z, 0.0]);
            input.push([rng.f(), rng.f(), rng.f(), 0.0]);
            input.push([wi.x, wi.y, wi.z, 0.0]);
        }
    }
    let out = h.run("bsdf_main", &input, 5, None, &[]);
    let mut report = Vec::new();
    for (k, &(ci, wo)) in jobs.iter().enumerate() {
        let c = &CASES[ci];
        let outside = wo.dot(n) > 0.0;
        let rows = &out[k * N_BSDF * 5..(k + 1) * N_BSDF * 5];
        let inp = &input[k * N_BSDF * 6..(k + 1) * N_BSDF * 6];
        let (mut sampled, mut uniform, mut pdf_int) = (Stats::rgb(), Stats::rgb(), Stats::scalar());
        let (mut delta, mut invalid) = (0usize, 0usize);
        let (mut worst_pdf, mut pdf_off) = (0.0f32, 0usize);
        let mut worst_recip = 0.0f32;
        for s in 0..N_BSDF {
            let r = &rows[s * 5..s * 5 + 5];
            let wi_u = Vec3::from_slice(&inp[s * 6 + 5][..3]);
            let flags = r[1][3] as u32;
            let weight = [r[1][0], r[1][1], r[1][2]];
            assert!(weight.iter().chain(&r[0]).all(|x| x.is_finite()), "{}: non-finite sample {r:?}", c.name);
            sampled.add3(weight);
            if flags & 1 != 0 {
                delta += 1;
                assert_eq!(r[0][3], 0.0, "{}: a delta sample has pdf 0", c.name);
            } else if r[0][3] == 0.0 {
                invalid += 1;
                assert_eq!(weight, [0.0; 3], "{}: an invalid sample carries no weight", c.name);
            } else {
                // The pdf bsdf_sample returns is bsdf_eval's for the same direction.
                let e = r[3][3];
                let err = (r[0][3] - e).abs() / e.max(1e-6);
                worst_pdf = worst_pdf.max(err);
                pdf_off += (err > 1e-3) as usize;
            }
            let e = r[2];
            let four_pi = 4.0 * std::f32::consts::PI;
            uniform.add3([e[0] * four_pi, e[1] * four_pi, e[2] * four_pi]);
            pdf_int.add(e[3] as f64 * four_pi as f64);
            // Reciprocity of reflection: f(wo, wi) = f(wi, wo), f = eval / |cos|.
            let (ci_, co) = (wi_u.dot(n), wo.dot(n));
            if ci_ * co > 1e-2 {
                let (a, b) = ([e[0], e[1], e[2]], [r[4][0], r[4][1], r[4][2]]);
                for ch in 0..3 {
                    let fa = a[ch] / ci_.abs();
                    let fb = b[ch] / co.abs();
                    worst_recip = worst_recip.max((fa - fb).abs() / fa.abs().max(fb.abs()).max(1e-3));
                }
            }
        }
        let nf = N_BSDF as f64;
        let (p_delta, p_invalid) = (delta as f64 / nf, invalid as f64 / nf);
        // The delta lobe's expected weight: the thin pass transmits `transmission` untinted.
        let delta_albedo = if c.thin { c.transmission as f64 } else { 0.0 };
        let line = format!(
            "{:<24} cos_o {:+.2}: sampled {} uniform+delta {} | int pdf {:.4} +- {:.4} vs {:.4} (delta {:.3}, lost {:.4}) | pdf err {:.1e} ({} > 1e-3) recip {:.1e}",
            c.name,
            wo.dot(n),
            sampled.show(),
            uniform.show_offset(delta_albedo),
            pdf_int.mean(0),
            pdf_int.se(0),
            1.0 - p_delta - p_invalid,
            p_delta,
            p_invalid,
            worst_pdf,
            pdf_off,
            worst_recip
        );
        report.push(line.clone());
        for ch in 0..3 {
            let d = (sampled.mean(ch) - uniform.mean(ch) - delta_albedo).abs();
            let bound = Z * (sampled.se(ch).powi(2) + uniform.se(ch).powi(2)).sqrt() + 2e-3;
            assert!(d <= bound, "sampled mean of weight vs integral of eval, channel {ch}: diff {d:.4} > {bound:.4}\n{line}");
        }
        let want = 1.0 - p_delta - p_invalid;
        assert!((pdf_int.mean(0) - want).abs() <= Z * pdf_int.se(0) + 2e-3, "pdf does not integrate to 1 - delta - lost\n{line}");
        // The pdf bsdf_sample returns is bsdf_eval's at the returned direction (1e-3 relative
        // leaves room for f32 rounding of the direction between world and local frame).
        assert!(worst_pdf <= 1e-3, "sample pdf differs from eval pdf\n{line}");
        if outside || c.thin {
            assert!(worst_recip <= 2e-3, "reflection is not reciprocal\n{line}");
        }
        if outside {
            // Energy: no material reflects and transmits more than arrives (seen from outside).
            let e = (0..3).map(|ch| sampled.mean(ch) - Z * sampled.se(ch)).fold(f64::MIN, f64::max);
            assert!(e <= 1.0 + 1e-3, "directional albedo above 1\n{line}");
        }
        if ci == 0 {
            // The furnace of the material: white Lambert reflects everything, every sample's
            // weight is 1 (cosine sampling of a cosine lobe).
            for ch in 0..3 {
                assert!((sampled.mean(ch) - 1.0).abs() <= 1e-4 && sampled.se(ch) <= 1e-4, "white lambert albedo\n{line}");
                assert!((uniform.mean(ch) - 1.0).abs() <= Z * uniform.se(ch), "white lambert albedo by uniform sampling\n{line}");
            }
        }
    }
    println!("BSDF, {N_BSDF} samples per row (Z = {Z}):\n{}", report.join("\n"));
}

/// A small map with a bright spot, a coloured gradient and a black row.
fn test_map() -> EnvironmentMap {
    let (w, h) = (32u32, 16u32);
    let mut texels = Vec::new();
    for j in 0..h {
        for i in 0..w {
            let (u, v) = ((i as f32 + 0.5) / w as f32, (j as f32 + 0.5) / h as f32);
            let spot = if (i, j) == (5, 4) || (i, j) == (6, 4) { 40.0 } else { 0.0 };
            let black = j == 11;
            let c = [0.2 + u + spot, 0.5 * v + spot, 0.1 + 0.3 * (u * 9.0).sin().abs() + spot];
            texels.push(if black { [0.0; 3] } else { c });
        }
    }
    EnvironmentMap::from_texels(std::path::Path::new("test map"), w, h, texels).unwrap()
}

#[test]
fn environment_sampling_cpu_and_gpu() {
    let sampler = EnvironmentSampler::new(test_map(), 2.0, 0.7);
    let (w, h) = (sampler.map.width as usize, sampler.map.height as usize);
    let mut rng = Rng(99);
    // CPU histogram of texels against luminance * sin(theta).
    let n_hist = 400_000usize;
    let mut counts = vec![0f64; w * h];
    for _ in 0..n_hist {
        let s = sampler.sample([rng.f(), rng.f()]);
        let (u, v) = sampler.uv_of(s.wi);
        let (i, j) = (((u * w as f32) as usize).min(w - 1), ((v * h as f32) as usize).min(h - 1));
        counts[j * w + i] += 1.0;
    }
    let weights: Vec<f64> = (0..w * h)
        .map(|k| vrt_core::environment::luminance(sampler.map.texels[k]) as f64 * (std::f64::consts::PI * ((k / w) as f64 + 0.5) / h as f64).sin())
        .collect();
    let total: f64 = weights.iter().sum();
    let (mut chi2, mut dof, mut worst) = (0.0, 0usize, 0.0f64);
    for k in 0..w * h {
        let expect = weights[k] / total * n_hist as f64;
        if expect >= 20.0 {
            chi2 += (counts[k] - expect).powi(2) / expect;
            dof += 1;
            worst = worst.max((counts[k] - expect).abs() / expect.sqrt());
        } else if expect == 0.0 {
            assert_eq!(counts[k], 0.0, "texel {k} of zero weight was sampled");
        }
    }
    let chi2_per_dof = chi2 / dof as f64;
    println!("environment histogram: {n_hist} samples, {dof} texels: chi2/dof {chi2_per_dof:.3}, worst |obs - exp| / sqrt(exp) {worst:.2}");
    // chi2/dof of a correct sampler is 1 +- sqrt(2 / dof) = +-0.09 here: 1.35 is 4 sigma off.
    assert!(chi2_per_dof < 1.35 && worst < 5.0, "histogram does not follow luminance * sin(theta)");

    // env_pdf integrates to 1 over the sphere (uniform directions).
    let mut pdf_int = Stats::scalar();
    for _ in 0..200_000 {
        pdf_int.add(sampler.pdf(rng.sphere()) as f64 * 4.0 * std::f64::consts::PI);
    }
    println!("environment: int pdf = {:.4} +- {:.4}", pdf_int.mean(0), pdf_int.se(0));
    assert!((pdf_int.mean(0) - 1.0).abs() <= Z * pdf_int.se(0) + 1e-3, "env pdf does not integrate to 1");

    // The GPU functions against the CPU twin, for the same u and directions inside texels.
    let harness = Harness::get();
    let light = EnvironmentLight::Map(Box::new(sampler.clone()));
    let n = 4096;
    let mut input = Vec::new();
    let mut dirs = Vec::new();
    for _ in 0..n {
        let (i, j) = ((rng.f() * w as f32) as usize % w, (rng.f() * h as f32) as usize % h);
        let (u, v) = ((i as f32 + 0.1 + 0.8 * rng.f()) / w as f32, (j as f32 + 0.1 + 0.8 * rng.f()) / h as f32);
        let (theta, phi) = (std::f32::consts::PI * v, 2.0 * std::f32::consts::PI * u + 0.7);
        let d = Vec3::new(theta.sin() * phi.sin(), theta.cos(), theta.sin() * phi.cos());
        dirs.push(d);
        input.push([rng.f(), rng.f(), 0.0, 0.0]);
        input.push([d.x, d.y, d.z, 0.0]);
    }
    let out = harness.run("env_main", &input, 3, Some(&light), &[]);
    let (mut worst_dir, mut worst_pdf, mut worst_rad) = (0.0f32, 0.0f32, 0.0f32);
    for k in 0..n {
        let cpu = sampler.sample([input[2 * k][0], input[2 * k][1]]);
        let g = &out[3 * k..3 * k + 3];
        worst_dir = worst_dir.max((Vec3::from_slice(&g[0][..3]) - cpu.wi).length());
        worst_pdf = worst_pdf.max((g[0][3] - cpu.pdf).abs() / cpu.pdf.max(1e-6));
        worst_rad = worst_rad.max((0..3).map(|c| (g[1][c] - cpu.radiance[c]).abs() / cpu.radiance[c].max(1e-3)).fold(0.0, f32::max));
        assert_eq!(g[1][3], 1.0, "env_present");
        let (rad, pdf) = (sampler.radiance(dirs[k]), sampler.pdf(dirs[k]));
        worst_rad = worst_rad.max((0..3).map(|c| (g[2][c] - rad[c]).abs() / rad[c].max(1e-3)).fold(0.0, f32::max));
        worst_pdf = worst_pdf.max((g[2][3] - pdf).abs() / pdf.max(1e-6));
    }
    println!("environment GPU vs CPU ({n}): direction {worst_dir:.1e}, pdf {worst_pdf:.1e}, radiance {worst_rad:.1e} (relative)");
    assert!(worst_dir < 1e-3 && worst_pdf < 1e-3 && worst_rad < 1e-4, "GPU environment differs from the CPU twin");

    // On the GPU alone, what next-event estimation with MIS relies on: env_pdf of the direction
    // env_sample returned is the pdf env_sample gave it (the light-sampling pdf and the pdf the
    // miss's MIS weight looks up agree), and env_pdf integrates to 1 over the sphere (uniform
    // directions, Z standard errors). Directions that land within 1e-3 of a texel edge in u or v
    // may round into the neighbour (whose density differs): they are skipped and counted.
    let round_trip: Vec<[f32; 4]> = (0..n).flat_map(|k| [input[2 * k], [out[3 * k][0], out[3 * k][1], out[3 * k][2], 0.0]]).collect();
    let back = harness.run("env_main", &round_trip, 3, Some(&light), &[]);
    let (mut worst_rt, mut skipped) = (0.0f32, 0usize);
    for k in 0..n {
        let sampled_pdf = out[3 * k][3];
        let (u, v) = sampler.uv_of(Vec3::from_slice(&out[3 * k][..3]));
        let (fu, fv) = ((u * w as f32).fract(), (v * h as f32).fract());
        if fu.min(1.0 - fu) < 1e-3 || fv.min(1.0 - fv) < 1e-3 {
            skipped += 1;
            continue;
        }
        worst_rt = worst_rt.max((back[3 * k + 2][3] - sampled_pdf).abs() / sampled_pdf.max(1e-6));
    }
    println!("environment GPU env_pdf(env_sample(u).wi) vs its pdf ({n}, {skipped} at texel edges skipped): worst relative {worst_rt:.1e}");
    assert!(worst_rt < 1e-3 && skipped < n / 50, "GPU env_pdf of a sampled direction differs from env_sample's pdf");
    let n_int = 65536;
    let uniform: Vec<[f32; 4]> = (0..n_int)
        .flat_map(|_| {
            let d = rng.sphere();
            [[0.5, 0.5, 0.0, 0.0], [d.x, d.y, d.z, 0.0]]
        })
        .collect();
    let res = harness.run("env_main", &uniform, 3, Some(&light), &[]);
    let mut gpu_int = Stats::scalar();
    for k in 0..n_int {
        gpu_int.add(res[3 * k + 2][3] as f64 * 4.0 * std::f64::consts::PI);
    }
    println!("environment GPU: int env_pdf = {:.4} +- {:.4} ({n_int} uniform directions)", gpu_int.mean(0), gpu_int.se(0));
    assert!((gpu_int.mean(0) - 1.0).abs() <= Z * gpu_int.se(0), "GPU env_pdf does not integrate to 1");

    // A constant environment returns its colour everywhere, pdf 1 / 4 pi; none is black.
    let color = [0.3, 0.6, 1.2];
    let out = harness.run("env_main", &input, 3, Some(&EnvironmentLight::Constant { radiance: color }), &[]);
    let out_none = harness.run("env_main", &input, 3, None, &[]);
    for k in 0..n {
        let g = &out[3 * k..3 * k + 3];
        assert_eq!([g[1][0], g[1][1], g[1][2]], color);
        assert_eq!([g[2][0], g[2][1], g[2][2]], color);
        assert!((g[2][3] - 0.25 / std::f32::consts::PI).abs() < 1e-7 && (g[0][3] - 0.25 / std::f32::consts::PI).abs() < 1e-7);
        assert!((Vec3::from_slice(&g[0][..3]).length() - 1.0).abs() < 1e-5);
        let z = &out_none[3 * k..3 * k + 3];
        assert_eq!(z[1], [0.0; 4], "no environment: no radiance, not present");
        assert_eq!([z[2][0], z[2][1], z[2][2], z[2][3]], [0.0; 4]);
    }
}

#[test]
fn area_light_sampling_gives_closed_form_irradiance() {
    let harness = Harness::get();
    let l_rgb = [2.0f32, 1.0, 0.5];
    let lights = [
        Light::Sphere { position: Vec3::new(0.2, -0.1, 0.3), radius: 0.5, color: l_rgb, intensity: 1.5 },
        Light::Rect { corner: Vec3::new(-0.4, 1.0, -0.3), edge_u: Vec3::new(0.8, 0.0, 0.0), edge_v: Vec3::new(0.0, 0.2, 0.6), color: l_rgb, intensity: 1.0 },
        Light::Point { position: Vec3::new(1.0, 2.0, 3.0), color: l_rgb, intensity: 2.0 },
        Light::Directional { direction: Vec3::new(0.0, -1.0, 0.0), color: l_rgb, intensity: 3.0 },
    ];
    let records: Vec<_> = lights.iter().map(light_record).collect();
    // Receivers: (point, normal, light).
    let sphere_c = Vec3::new(0.2, -0.1, 0.3);
    let to_p = Vec3::new(1.0, 2.0, -1.5).normalize();
    let rect_n = Vec3::new(0.8, 0.0, 0.0).cross(Vec3::new(0.0, 0.2, 0.6)).normalize();
    let rect_centre = Vec3::new(0.0, 1.1, 0.0);
    let receivers = [
        (sphere_c + 3.0 * to_p, -to_p, 0usize),
        (sphere_c + 1.2 * to_p, -to_p, 0),
        (rect_centre + 0.9 * rect_n + Vec3::new(0.3, 0.1, 0.0), (-rect_n + Vec3::new(0.2, 0.1, 0.0)).normalize(), 1),
        (rect_centre + 2.5 * rect_n, -rect_n, 1),
    ];
    let n = 65536;
    let mut rng = Rng(7);
    let mut input = Vec::new();
    for &(p, _, li) in &receivers {
        for _ in 0..n {
            input.push([p.x, p.y, p.z, li as f32]);
            input.push([rng.f(), rng.f(), 0.0, 0.0]);
        }
    }
    // Behind the rectangle and inside the sphere: no light.
    let behind = rect_centre - 0.7 * rect_n;
    let inside = sphere_c + Vec3::new(0.1, 0.0, 0.0);
    for (p, li) in [(behind, 1), (inside, 0)] {
        input.push([p.x, p.y, p.z, li as f32]);
        input.push([0.3, 0.6, 0.0, 0.0]);
    }
    let p_point = Vec3::new(0.0, 0.5, 1.0);
    for li in [2, 3] {
        input.push([p_point.x, p_point.y, p_point.z, li as f32]);
        input.push([0.5, 0.5, 0.0, 0.0]);
    }
    let out = harness.run("light_main", &input, 4, None, &records);
    for (r, &(p, nrm, li)) in receivers.iter().enumerate() {
        let rows = &out[r * n * 4..(r + 1) * n * 4];
        let mut e = Stats::rgb();
        let (mut worst_pdf, mut worst_t) = (0.0f32, 0.0f32);
        for s in 0..n {
            let g = &rows[s * 4..s * 4 + 4];
            let wi = Vec3::from_slice(&g[0][..3]);
            let (rad, pdf) = ([g[1][0], g[1][1], g[1][2]], g[1][3]);
            assert!(pdf > 0.0 && (wi.length() - 1.0).abs() < 1e-4, "receiver {r}: sample {g:?}");
            let c = nrm.dot(wi).max(0.0);
            e.add3(rad.map(|x| x * c / pdf));
            // The ray toward the sample hits the light there, and pt_light_pdf_record agrees.
            assert!(g[2][3] > 0.0, "receiver {r}: the sampled direction misses the light: {g:?}");
            worst_t = worst_t.max((g[2][3] - g[0][3]).abs() / g[0][3]);
            worst_pdf = worst_pdf.max((g[3][0] - pdf).abs() / pdf);
            assert_eq!([g[2][0], g[2][1], g[2][2]], rad, "receiver {r}: radiance seen along the ray");
        }
        let lum: [f64; 3] = [l_rgb[0] as f64, l_rgb[1] as f64, l_rgb[2] as f64].map(|x| x * if li == 0 { 1.5 } else { 1.0 });
        let exact: [f64; 3] = if li == 0 {
            // A sphere seen from distance d by a surface facing it: pi L (r / d)^2.
            let d = (p - sphere_c).length() as f64;
            lum.map(|x| std::f64::consts::PI * x * (0.5 / d).powi(2))
        } else {
            let g = cos_weighted_rect_irradiance(p, nrm, Vec3::new(-0.4, 1.0, -0.3), Vec3::new(0.8, 0.0, 0.0), Vec3::new(0.0, 0.2, 0.6));
            lum.map(|x| x * g)
        };
        println!(
            "light {li} receiver {r}: E = {} vs exact {:.5} {:.5} {:.5}; pdf err {worst_pdf:.1e}, t err {worst_t:.1e}",
            e.show(),
            exact[0],
            exact[1],
            exact[2]
        );
        for (ch, &ex) in exact.iter().enumerate() {
            let d = (e.mean(ch) - ex).abs();
            assert!(d <= Z * e.se(ch) + 1e-4 * ex, "receiver {r}, channel {ch}: E {} vs {ex}", e.mean(ch));
        }
        assert!(worst_pdf < 1e-3 && worst_t < 1e-3, "receiver {r}: pdf or hit distance disagree");
    }
    let tail = &out[receivers.len() * n * 4..];
    for (k, what) in ["behind the rect", "inside the sphere"].iter().enumerate() {
        let g = &tail[k * 4..k * 4 + 4];
        assert_eq!([g[1][0], g[1][1], g[1][2], g[1][3]], [0.0; 4], "{what}: no light");
    }
    // A point light: I / d^2, delta; a directional light: its irradiance, delta, far away.
    let gp = &tail[8..12];
    let d2 = (Vec3::new(1.0, 2.0, 3.0) - p_point).length_squared();
    for c in 0..3 {
        assert!((gp[1][c] - 2.0 * l_rgb[c] / d2).abs() < 1e-5, "point light radiance {gp:?}");
    }
    assert_eq!((gp[1][3], gp[3][1]), (1.0, 1.0), "point light: pdf 1, delta");
    let gd = &tail[12..16];
    assert_eq!([gd[0][0], gd[0][1], gd[0][2]], [0.0, 1.0, 0.0], "directional: toward the light");
    assert_eq!([gd[1][0], gd[1][1], gd[1][2], gd[1][3], gd[3][1]], [6.0, 3.0, 1.5, 1.0, 1.0]);
    assert!(gd[0][3] >= 1e29);
}

#[test]
fn the_path_tracer_libraries_compose_together() {
    // What PT's kernel imports, composed with the scene bindings: the names do not collide and
    // the scene-side library (pt_lights.wgsl) validates.
    let mut files = vrt_gpu::shader::all_files(vrt_gpu::FrameBlock::UniformBuffer);
    let entry = "#import \"lib/scene_bindings.wgsl\"\n#import \"lib/pt_bsdf.wgsl\"\n#import \"lib/pt_env.wgsl\"\n#import \"lib/pt_lights.wgsl\"\n\
        @compute @workgroup_size(1) fn main() {\n  let s = pt_sample_light(0u, vec3<f32>(0.0), vec2<f32>(0.5));\n\
          let h = pt_area_light_hit(vec3<f32>(0.0), vec3<f32>(0.0, 0.0, 1.0), 1e30);\n  let p = pt_area_light_pdf(vec3<f32>(0.0), vec3<f32>(0.0, 0.0, 1.0), h.a);\n\
          let e = env_sample(vec2<f32>(0.5));\n  let m = pbr_from_material(material_at(0u));\n  let b = bsdf_sample(m, vec3<f32>(0.0, 0.0, 1.0), e.wi, vec3<f32>(0.5));\n\
          let c = pbr_from_color(vec3<f32>(1.0), 1.0);\n  let f = bsdf_eval(c, vec3<f32>(0.0, 0.0, 1.0), e.wi, b.wi);\n\
          if s.pdf + p + f.a + env_pdf(b.wi) + f32(pt_light_count()) < 0.0 && env_present() { lights_used_marker(); }\n}\nfn lights_used_marker() {}\n";
    files.push(("pt_compose_check.wgsl", entry));
    let c = vrt_gpu::shader::compose_from("pt_compose_check.wgsl", &files).unwrap();
    if let Err(e) = vrt_gpu::shader::validate(&c) {
        panic!("the path tracer's libraries do not validate together:\n{e}");
    }
}
