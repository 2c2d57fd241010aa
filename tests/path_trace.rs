//! The path-tracing integrator (`settings.integrator = "path"`) against closed forms, on one
//! pipeline variant (every scene holds a volume and a mesh, dense storage) so that llvmpipe
//! compiles the kernel once for the whole binary. Each check states its samples and the Monte
//! Carlo error bound it allows.
mod common;

use common::path::*;
use common::*;
use glam::{Mat4, Vec3};
use vrt::gpu::passes::path_trace_render::PathDebug;
use vrt::{Light, Renderer, Scene};

/// The constant box [-1, 1]^3 of opacity `alpha` per reference length (0.25) and colour `rgb`:
/// extinction sigma = -ln(1 - alpha) / 0.25.
fn add_box(s: &mut Scene, alpha: f32, rgb: [f32; 3]) -> f32 {
    s.add_volume(constant_volume(8, 1.0), scale(2.0), constant_tf(alpha, rgb));
    -(1.0 - alpha).ln() / 0.25
}

/// Ratio tracking through the constant box [-1, 1]^3 (central rays cross L = 2) estimates
/// exp(-sigma L); delta tracking's free paths (first collision t minus the entry at t = 4,
/// censored at L) give sigma back by the censored-exponential maximum likelihood estimate
/// (collisions / total distance travelled in the box): 64 frames of 16x16 rays (16384 each), with
/// the tight majorant and with majorants 4x too large. Bounds: 4 standard deviations
/// (transmittance: Bernoulli sqrt(T(1-T)/N) with the tight majorant; free paths: sigma /
/// sqrt(collisions)).
#[test]
fn ratio_and_delta_tracking_match_the_closed_form() {
    let mut r = renderer();
    r.path_debug = PathDebug::Media;
    let mut s = pt_scene(16);
    // Every pixel's ray crosses the box: a view 1.5 high.
    s.camera.projection = vrt::Projection::Orthographic { height: 1.5 };
    let sigma = add_box(&mut s, 0.2, [1.0; 3]);
    let len = 2.0f32;
    let t_exact = (-sigma * len).exp();
    for scale in [1.0f32, 4.0] {
        r.path_majorant_scale = scale;
        let g = gpu();
        let p = r.prepare(&s).expect("prepare");
        let mut t = r.create_target(16, 16).expect("target");
        let (mut tr_sum, mut n, mut hits, mut travelled) = (0.0f64, 0u32, 0u32, 0.0f64);
        for _ in 0..64 {
            r.render(&p, &mut t, &s.camera, &s.settings).expect("render");
            for px in t.read_color(&g.device, &g.queue).expect("read") {
                tr_sum += px[0] as f64;
                n += 1;
                if px[1] >= 0.0 {
                    let d = px[1] - 4.0;
                    assert!((-1e-4..=len + 1e-4).contains(&d), "collision at t = {} lies outside the box", px[1]);
                    hits += 1;
                    travelled += d as f64;
                } else {
                    travelled += len as f64;
                }
            }
        }
        let tr = tr_sum / n as f64;
        let tr_bound = 4.0 * (t_exact as f64 * (1.0 - t_exact as f64) / n as f64).sqrt();
        assert!((tr - t_exact as f64).abs() < tr_bound, "majorant x{scale}: transmittance {tr} vs exp(-sigma L) = {t_exact} (bound {tr_bound})");
        let sigma_hat = hits as f64 / travelled;
        let s_bound = 4.0 * sigma as f64 / (hits as f64).sqrt();
        assert!((sigma_hat - sigma as f64).abs() < s_bound, "majorant x{scale}: free paths give sigma {sigma_hat} vs {sigma} (bound {s_bound})");
        eprintln!("majorant x{scale}: T {tr:.4} (exact {t_exact:.4}), mean free path {:.4} (exact {:.4})", 1.0 / sigma_hat, 1.0 / sigma);
    }
}

/// White furnace: inside a uniform environment of radiance 1 (the background with no
/// environment light), a medium of albedo 1 renders 1 everywhere, for any g (each path's
/// estimate is exactly 1 unless it reaches max_bounces = 256: bound 1e-3 per pixel, 8 spp); a
/// diffuse square of albedo 0.4 renders 0.4 where it covers the pixel (one bounce, then the
/// environment; bound 1e-4), the background 1 around it.
#[test]
fn white_furnace() {
    let r = shared_renderer();
    for g in [0.0f32, 0.7, -0.5] {
        let mut s = pt_scene(16);
        s.settings.background = [1.0; 4];
        s.settings.path.max_bounces = 256;
        s.settings.path.spp = 8;
        s.settings.path.samples_per_frame = 8;
        s.settings.path.albedo = 1.0;
        s.settings.path.g = g;
        add_box(&mut s, 0.5, [1.0; 3]);
        for (i, px) in render_still(r, &s).iter().enumerate() {
            assert!((px[0] - 1.0).abs() < 1e-3 && (px[3] - 1.0).abs() < 1e-6, "g {g}: pixel {i} = {px:?}, not 1");
        }
    }
    // The environment light instead (constant radiance 1): white_furnace_with_environment_next_event_estimation,
    // on a renderer of its own (the environment is per renderer).
    let mut s = pt_scene(16);
    s.settings.background = [1.0; 4];
    s.settings.path.spp = 8;
    s.settings.path.samples_per_frame = 8;
    // ior 1: no coat reflection, a pure Lambert surface (lib/pt_bsdf.wgsl).
    s.add_mesh(quad(vrt::Material { ior: 1.0, ..flat([0.4; 3], 1.0) }), Mat4::IDENTITY);
    // A volume of zero extinction keeps the pipeline variant.
    s.add_volume(constant_volume(8, 1.0), Mat4::from_translation(Vec3::new(0.0, 0.0, -3.0)), constant_tf(0.0, [1.0; 3]));
    let img = render_still(r, &s);
    for y in 0..16 {
        for x in 0..16 {
            // Pixel centres at (x + 0.5) * 3 / 16 - 1.5: inside the square |x|, |y| < 1.
            let (wx, wy) = ((x as f32 + 0.5) * 3.0 / 16.0 - 1.5, 1.5 - (y as f32 + 0.5) * 3.0 / 16.0);
            let want = if wx.abs() < 1.0 && wy.abs() < 1.0 { 0.4 } else { 1.0 };
            let px = img[y * 16 + x];
            assert!((px[1] - want).abs() < 1e-4, "pixel ({x}, {y}) = {px:?}, want {want}");
        }
    }
}

/// Single scattering (max_bounces 1) in an optically thin slab (|x|, |y| < 4, thickness H = 0.2,
/// sigma H = 0.3, albedo 1) lit from below by a directional light of irradiance E = 2 at 45
/// degrees, seen from above: L = sigma E p(theta) int_0^H exp(-sigma s) exp(-sigma (H - s) /
/// cos 45) ds, with p the Henyey-Greenstein phase at the angle between the light's and the
/// view's travel directions (cos = cos 45). Mean of 32x32 pixels x 256 spp (262144 paths) within
/// 2% for g = 0 and g = 0.7 (the estimate's standard deviation is about 0.4% here).
#[test]
fn single_scattering_in_a_thin_slab() {
    let r = shared_renderer();
    let (h, sigma, e) = (0.2f32, 1.5f32, 2.0f32);
    let mut s = pt_scene(32);
    let transform = Mat4::from_scale(Vec3::new(8.0, 8.0, h));
    s.add_volume(constant_volume(8, 1.0), transform, constant_tf(0.0, [1.0; 3]));
    let reference = vrt::gpu::renderer::instance_reference_length(&s, 0);
    s.volume_instances[0].transfer = constant_tf(1.0 - (-sigma * reference).exp(), [1.0; 3]);
    let c = std::f32::consts::FRAC_1_SQRT_2;
    s.lights = vec![Light::Directional { direction: Vec3::new(c, 0.0, c), color: [1.0; 3], intensity: e }];
    s.settings.path.max_bounces = 1;
    s.settings.path.spp = 256;
    s.settings.path.samples_per_frame = 64;
    let k = sigma * (1.0 - 1.0 / c);
    let integral = (-sigma * h / c).exp() * (1.0 - (-k * h).exp()) / k;
    for g in [0.0f32, 0.7] {
        s.settings.path.g = g;
        let hg = (1.0 - g * g) / (4.0 * std::f32::consts::PI * (1.0 + g * g - 2.0 * g * c).powf(1.5));
        let want = sigma * e * hg * integral;
        let img = render_still(r, &s);
        let mean = img.iter().map(|p| p[0] as f64).sum::<f64>() / img.len() as f64;
        let rel = (mean / want as f64 - 1.0).abs();
        eprintln!("g {g}: single scattering {mean:.5} vs analytic {want:.5} ({:.2}%)", rel * 100.0);
        assert!(rel < 0.02, "g {g}: {mean} vs analytic {want}");
    }
}

/// Convergence: the RMSE against a 2048-spp reference (another seed) of 4, 16 and 64 spp
/// renders of a lit scattering box (albedo 0.8, up to 4 bounces) falls as spp^-0.5: fitted
/// log-log slope in -0.5 +- 0.1. Also: the same seed gives the same picture bit for bit, another
/// seed does not.
#[test]
fn convergence_and_reproducibility() {
    let r = shared_renderer();
    let mut s = pt_scene(16);
    s.settings.background = [0.2, 0.2, 0.2, 1.0];
    s.settings.path.max_bounces = 4;
    s.settings.path.rr_start = 2;
    s.settings.path.albedo = 0.8;
    s.settings.path.jitter = true;
    s.lights = vec![Light::Directional { direction: Vec3::new(-0.3, -0.5, -0.8).normalize(), color: [1.0; 3], intensity: 3.0 }];
    add_box(&mut s, 0.3, [1.0, 0.8, 0.6]);
    let mut reference = s.clone();
    reference.settings.path.seed = 12345;
    reference.settings.path.spp = 2048;
    reference.settings.path.samples_per_frame = 64;
    let ref_img = render_still(r, &reference);
    let mut pts = Vec::new();
    for spp in [4u32, 16, 64] {
        s.settings.path.spp = spp;
        s.settings.path.samples_per_frame = spp.min(16);
        let img = render_still(r, &s);
        let mse = img.iter().zip(&ref_img).map(|(a, b)| (0..3).map(|k| ((a[k] - b[k]) as f64).powi(2)).sum::<f64>() / 3.0).sum::<f64>() / img.len() as f64;
        pts.push(((spp as f64).ln(), mse.sqrt().ln()));
        eprintln!("{spp} spp: RMSE {:.5}", mse.sqrt());
        if spp == 16 {
            let again = render_still(r, &s);
            assert!(img.iter().flatten().zip(again.iter().flatten()).all(|(a, b)| a.to_bits() == b.to_bits()), "same seed, different picture");
            let mut other = s.clone();
            other.settings.path.seed = 7;
            assert_ne!(render_still(r, &other), img, "another seed gave the same picture");
        }
    }
    let n = pts.len() as f64;
    let (mx, my) = (pts.iter().map(|p| p.0).sum::<f64>() / n, pts.iter().map(|p| p.1).sum::<f64>() / n);
    let slope = pts.iter().map(|p| (p.0 - mx) * (p.1 - my)).sum::<f64>() / pts.iter().map(|p| (p.0 - mx).powi(2)).sum::<f64>();
    eprintln!("fitted RMSE slope {slope:.3}");
    assert!((slope + 0.5).abs() < 0.1, "RMSE falls as spp^{slope}, not spp^-0.5");
}

/// Bad path settings are rejected before anything is dispatched, the message naming the key.
#[test]
fn bad_settings_name_the_key() {
    let r = shared_renderer();
    let mut s = pt_scene(8);
    add_box(&mut s, 0.2, [1.0; 3]);
    let p = r.prepare(&s).expect("prepare");
    let mut t = r.create_target(8, 8).expect("target");
    for (edit, key) in [
        (Box::new(|s: &mut Scene| s.settings.path.spp = 0) as Box<dyn Fn(&mut Scene)>, "settings.path.spp"),
        (Box::new(|s: &mut Scene| s.settings.path.g = 1.0), "settings.path.g"),
        (Box::new(|s: &mut Scene| s.settings.path.albedo = 1.2), "settings.path.albedo"),
    ] {
        let mut bad = s.clone();
        edit(&mut bad);
        let err = r.render(&p, &mut t, &bad.camera, &bad.settings).expect_err("bad settings rendered").to_string();
        assert!(err.contains(key), "{err:?} does not name {key}");
    }
}

/// A renderer of its own (the environment is per renderer: tests running in parallel on the
/// shared one would see it), with `env` set and next-event estimation on or off.
fn env_renderer(env: &vrt::Environment, nee: bool) -> Renderer {
    let mut r = renderer();
    r.path_nee = nee;
    r.set_environment(Some(env)).expect("environment");
    r
}

/// White furnace under a constant environment light of radiance 1 with next-event estimation of
/// the environment and MIS on (path_trace.wgsl PT_ENV_NEE): an albedo-1 medium renders 1. Each
/// path's estimate is no longer exactly 1 (part of the environment comes through ratio-tracked
/// shadow rays; g = 0 weights both strategies 1/2), so the bound is on the image mean: 5
/// standard errors of the image's pixels (measured 0.0022 and 0.0016 at 16x16 x 128 spp, i.e.
/// about +-0.01; a bound of 1e-3 would take about 25 times the paths). 8 samples per dispatch: llvmpipe's
/// loop limiter (65535 loop iterations per shader invocation, path_trace.wgsl render_pixel)
/// cuts 64-sample dispatches of these long paths short (printed, not asserted: a real GPU has no
/// such limit). With NEE off (phase sampling alone) every pixel is 1 within 1e-3.
#[test]
fn white_furnace_with_environment_next_event_estimation() {
    let r = env_renderer(&vrt::Environment::Constant { color: [1.0; 3], intensity: 1.0 }, true);
    for g in [0.0f32, 0.7] {
        let mut s = pt_scene(16);
        s.settings.background = [1.0; 4];
        s.settings.path.max_bounces = 256;
        s.settings.path.spp = 128;
        s.settings.path.samples_per_frame = 8;
        s.settings.path.g = g;
        add_box(&mut s, 0.5, [1.0; 3]);
        let img = render_still(&r, &s);
        let (mean, se) = mean_se(&img.iter().map(|p| p[0] as f64).collect::<Vec<_>>());
        let worst = img.iter().map(|p| (p[0] - 1.0).abs()).fold(0.0f32, f32::max);
        eprintln!("furnace, environment NEE + MIS, g {g}: mean {mean:.5} +- {se:.5}, worst pixel off by {worst:.4}");
        assert!((mean - 1.0).abs() < 5.0 * se && se < 3e-3, "g {g}: environment-lit furnace mean {mean} +- {se} with NEE");
        if g == 0.0 {
            s.settings.path.samples_per_frame = 64;
            let cut = render_still(&r, &s);
            let m = cut.iter().map(|p| p[0] as f64).sum::<f64>() / cut.len() as f64;
            eprintln!("furnace, 64 samples per dispatch: mean {m:.4} (below 1 on llvmpipe: its loop limiter)");
        }
    }
    // Next-event estimation off: the environment is reached by phase sampling alone at full
    // weight, and every path estimates exactly 1 again: every pixel within 1e-3 (64 spp).
    let r = env_renderer(&vrt::Environment::Constant { color: [1.0; 3], intensity: 1.0 }, false);
    let mut s = pt_scene(16);
    s.settings.background = [1.0; 4];
    s.settings.path.max_bounces = 256;
    s.settings.path.spp = 64;
    s.settings.path.samples_per_frame = 16;
    add_box(&mut s, 0.5, [1.0; 3]);
    let img = render_still(&r, &s);
    assert!(img.iter().all(|p| (p[0] - 1.0).abs() < 1e-3), "a pixel of the phase-sampled environment furnace is off by more than 1e-3");
}

/// `width` x `height` equirectangular texels: a dim sky of 0.2 and one bright texel (column 0,
/// row 2: towards +Z, 22.5 to 33.75 degrees from +Y) of 300, written as a Radiance .hdr.
fn write_sun_sky(path: &std::path::Path, width: usize, height: usize) {
    let mut px = vec![image::Rgb([0.2f32, 0.2, 0.2]); width * height];
    px[2 * width] = image::Rgb([300.0, 280.0, 250.0]);
    let file = std::io::BufWriter::new(std::fs::File::create(path).expect("create .hdr"));
    image::codecs::hdr::HdrEncoder::new(file).encode(&px, width, height).expect("write .hdr");
}

/// Closed form for a Lambert square facing +Z under an equirectangular map (nearest texels,
/// rotation 0): L = a / pi * sum over texels of L_t * int_t max(0, n . d) dw, with n . d =
/// sin(theta) cos(phi), so int_t = int sin^2(theta) dtheta * int max(0, cos phi) dphi over the
/// texel's rectangle (columns never straddle phi = +-pi/2 when the width is a multiple of 4).
fn lambert_under_map(map: &vrt_core::environment::EnvironmentMap, albedo: f64) -> [f64; 3] {
    use std::f64::consts::PI;
    let (w, h) = (map.width as usize, map.height as usize);
    let mut e = [0.0f64; 3];
    for j in 0..h {
        let (t0, t1) = (PI * j as f64 / h as f64, PI * (j + 1) as f64 / h as f64);
        let st = |t: f64| t / 2.0 - (2.0 * t).sin() / 4.0;
        let theta_part = st(t1) - st(t0);
        for i in 0..w {
            let (p0, p1) = (2.0 * PI * i as f64 / w as f64, 2.0 * PI * (i + 1) as f64 / w as f64);
            let phi_part = (p1.sin() - p0.sin()).max(0.0) * if ((p0 + p1) / 2.0).cos() > 0.0 { 1.0 } else { 0.0 };
            for (c, ec) in e.iter_mut().enumerate() {
                *ec += map.texels[j * w + i][c] as f64 * theta_part * phi_part;
            }
        }
    }
    e.map(|x| albedo / PI * x)
}

/// A Lambert square (albedo 0.5, one bounce) under an HDR map with a small bright sun: next-event
/// estimation of the environment with MIS and BSDF sampling alone both render the closed form
/// (every pixel on the square has the same expectation: orthographic view, light at infinity),
/// the image means within 5 standard errors of it; NEE's per-pixel variance is lower (both
/// printed; asserted at most half). 16x16, 64 spp, 196 pixels on the square.
#[test]
fn environment_map_nee_matches_bsdf_sampling() {
    let dir = std::env::temp_dir().join(format!("vrt-pt-env-{}", std::process::id()));
    std::fs::create_dir_all(&dir).expect("temp dir");
    let path = dir.join("sun_sky.hdr");
    write_sun_sky(&path, 16, 8);
    let map = vrt_core::environment::EnvironmentMap::load(&path).expect("load the .hdr");
    let albedo = 0.5;
    let want = lambert_under_map(&map, albedo as f64);
    let env = vrt::Environment::Map { path: path.clone(), intensity: 1.0, rotation_deg: 0.0 };
    let mut s = pt_scene(16);
    s.settings.path.max_bounces = 1;
    s.settings.path.spp = 64;
    s.settings.path.samples_per_frame = 16;
    s.add_mesh(quad(vrt::Material { ior: 1.0, ..flat([albedo; 3], 1.0) }), Mat4::IDENTITY);
    s.add_volume(constant_volume(8, 1.0), Mat4::from_translation(Vec3::new(0.0, 0.0, -3.0)), constant_tf(0.0, [1.0; 3]));
    let mut stats = Vec::new();
    for nee in [true, false] {
        let r = env_renderer(&env, nee);
        let img = render_still(&r, &s);
        let mut on_square = Vec::new();
        for y in 0..16 {
            for x in 0..16 {
                let (wx, wy) = ((x as f32 + 0.5) * 3.0 / 16.0 - 1.5, 1.5 - (y as f32 + 0.5) * 3.0 / 16.0);
                if wx.abs() < 1.0 && wy.abs() < 1.0 {
                    on_square.push(img[y * 16 + x]);
                }
            }
        }
        for c in 0..3 {
            let (m, se) = mean_se(&on_square.iter().map(|p| p[c] as f64).collect::<Vec<_>>());
            assert!((m - want[c]).abs() < 5.0 * se + 1e-4, "NEE {nee}, channel {c}: mean {m} vs closed form {} (se {se})", want[c]);
            if c == 1 {
                let var = se * se * on_square.len() as f64;
                eprintln!("environment map, NEE {nee}: green mean {m:.5} +- {se:.5} vs closed form {:.5}; per-pixel variance at 64 spp {var:.3e}", want[1]);
                stats.push((m, var));
            }
        }
    }
    let _ = std::fs::remove_dir_all(&dir);
    assert!(stats[0].1 < 0.5 * stats[1].1, "NEE variance {} not below half of BSDF sampling's {}", stats[0].1, stats[1].1);
}

/// Area lights through the whole path tracer: a Lambert square (albedo 0.5, z = 0, one bounce)
/// lit by a sphere light and, separately, by a rect light (both outside the view, wholly above
/// the square's plane) renders a / pi * E per pixel, with E the closed form: a sphere of radiance
/// L above the horizon gives E = pi L r^2 cos(theta) / D^2 (its centre at distance D, angle
/// theta from the normal); a rectangle gives L times Lambert's polygon formula. With MIS (NEE
/// plus paths that hit the light, power heuristic) and with NEE off (hits alone, full weight):
/// each strategy alone is unbiased, so a wrong MIS weight pair (not summing to 1) shows as a
/// biased MIS image. Bound: the image's mean residual within 5 standard errors, and with MIS
/// within 2% (hits alone are too noisy for 2% at 128 spp: about 4% standard error on the
/// sphere). 16x16, 128 spp.
#[test]
fn area_lights_match_closed_form_irradiance() {
    use std::f64::consts::PI;
    let albedo = 0.5f64;
    let radiance = 5.0f32;
    let (c, radius) = (Vec3::new(2.6, 0.0, 1.2), 0.8f32);
    let (corner, eu, ev) = (Vec3::new(1.6, -1.5, 1.2), Vec3::new(0.0, 3.0, 0.0), Vec3::new(1.5, 0.0, 0.0));
    let sphere = Light::Sphere { position: c, radius, color: [1.0; 3], intensity: radiance };
    let rect = Light::Rect { corner, edge_u: eu, edge_v: ev, color: [1.0; 3], intensity: radiance };
    let sphere_e = |p: Vec3| {
        let d = (c - p).as_dvec3();
        PI * radiance as f64 * (radius as f64).powi(2) * (d.z / d.length()) / d.length_squared()
    };
    let rect_e = |p: Vec3| {
        let (p, c0, u, v) = (p.as_dvec3(), corner.as_dvec3(), eu.as_dvec3(), ev.as_dvec3());
        let r: Vec<glam::DVec3> = [c0, c0 + u, c0 + u + v, c0 + v].iter().map(|q| (*q - p).normalize()).collect();
        let sum: f64 = (0..4).map(|i| r[i].dot(r[(i + 1) % 4]).clamp(-1.0, 1.0).acos() * r[i].cross(r[(i + 1) % 4]).normalize().z).sum();
        radiance as f64 * 0.5 * sum.abs()
    };
    let mut base = pt_scene(16);
    base.settings.path.max_bounces = 1;
    base.settings.path.spp = 128;
    base.settings.path.samples_per_frame = 16;
    base.add_mesh(quad(vrt::Material { ior: 1.0, ..flat([albedo as f32; 3], 1.0) }), Mat4::IDENTITY);
    base.add_volume(constant_volume(8, 1.0), Mat4::from_translation(Vec3::new(0.0, 0.0, -3.0)), constant_tf(0.0, [1.0; 3]));
    for nee in [true, false] {
        let mut r = renderer();
        r.path_nee = nee;
        for (name, light, e) in [("sphere", sphere, &sphere_e as &dyn Fn(Vec3) -> f64), ("rect", rect, &rect_e)] {
            let mut s = base.clone();
            s.lights = vec![light];
            let img = render_still(&r, &s);
            let (mut resid, mut want_sum) = (Vec::new(), 0.0);
            for y in 0..16 {
                for x in 0..16 {
                    let (wx, wy) = ((x as f32 + 0.5) * 3.0 / 16.0 - 1.5, 1.5 - (y as f32 + 0.5) * 3.0 / 16.0);
                    if wx.abs() < 1.0 && wy.abs() < 1.0 {
                        let want = albedo / PI * e(Vec3::new(wx, wy, 0.0));
                        resid.push(img[y * 16 + x][0] as f64 - want);
                        want_sum += want;
                    }
                }
            }
            let want_mean = want_sum / resid.len() as f64;
            let (m, se) = mean_se(&resid);
            eprintln!("{name} light, NEE {nee}: mean {:.5} vs closed form {want_mean:.5} (residual {m:+.5} +- {se:.5})", want_mean + m);
            assert!(m.abs() < 5.0 * se + 1e-5 && (!nee || m.abs() < 0.02 * want_mean), "{name} light, NEE {nee}: residual {m} (se {se}) on {want_mean}");
        }
    }
}

/// A 32^3 field over the box [-1, 1]^3 whose value is the distance to the box centre in unit-cube
/// units (world distance / 2): its level 0.3 is a sphere of world radius 0.6 (the trilinear
/// field's level set lies within 1e-3 of it). `iso`: the isosurface's colour and opacity (a
/// pure Lambert surface: ior 1); `tf`: the transfer function (DVR off when `None`).
fn add_iso_sphere(s: &mut Scene, centre: Vec3, rgb: [f32; 3], opacity: f32, tf: Option<vrt::TransferFunction>) -> usize {
    let n = 32u32;
    let c = |i: u32| (i as f32 + 0.5) / n as f32 - 0.5;
    let v = field("radial", n, |x, y, z| (c(x) * c(x) + c(y) * c(y) + c(z) * c(z)).sqrt());
    let k = s.add_volume(v, Mat4::from_translation(centre) * scale(2.0), tf.clone().unwrap_or_else(|| constant_tf(0.0, [1.0; 3])));
    let iso = vrt::Isosurface { color: rgb, opacity, ior: 1.0, ..vrt::Isosurface::new(0.3) };
    s.volume_instances[k].display = vrt::VolumeDisplay { isosurfaces: vec![iso], dvr: tf.is_some(), ..Default::default() };
    k
}

/// World (x, y) of pixel (x, y)'s centre in a `size`^2 image of the orthographic view `height`.
fn pixel_xy(x: usize, y: usize, size: usize, height: f32) -> (f32, f32) {
    let p = height / size as f32;
    ((x as f32 + 0.5) * p - 0.5 * height, 0.5 * height - (y as f32 + 0.5) * p)
}

/// Isosurfaces are surfaces for the paths (one pipeline variant with isosurface levels, shared by
/// the three scenes), with the sphere of `add_iso_sphere` (radius R = 0.6):
/// 1. White furnace (background radiance 1 as the environment): a Lambert sphere of albedo 0.45
///    renders 0.45 where the pixel's ray hits it (one bounce off a convex surface, then the
///    environment: every path's estimate is exactly 0.45; bound 1e-4), 1 around it; pixels
///    within 0.03 of the outline are skipped.
/// 2. The opaque sphere inside a constant medium of extinction sigma = 1 and albedo 0 (a pure
///    absorber, the volume's own albedo key over the default 1), lit by a directional light E = 2
///    shining down the view axis, black background: a pixel whose ray meets the sphere at height
///    z = sqrt(R^2 - r^2) sees exp(-sigma L) (L = 1 - z, the medium in front, delta tracking) of
///    the sphere's radiance (a / pi) E (z / R) exp(-sigma L) (its light crosses the same medium,
///    ratio tracking); pixels beside it see 0. Then the same scene without the light and with a
///    background of radiance 1: the rays beside the sphere see exp(-2 sigma) (the medium alone).
///    32x32, 256 spp (64 without the light); the sums over the pixels of each kind within 4
///    standard deviations of the closed form (bounded by a Bernoulli variance, stated below).
///    (With isosurfaces a frame takes one sample per dispatch: path_trace_render.rs.)
/// 3. Shadow rays: a Lambert square of albedo 0.5 at z = 0 under the sphere (centre z = 0.8), lit
///    from 45 degrees (E = 2): where the sphere stands between a point and the light, its
///    next-event estimate is 0 (opaque sphere) or 0.25 of the lit value (opacity 0.5: two
///    crossings, 0.5 each); elsewhere (a / pi) E cos 45. One vertex, black background: exact
///    per path (bound 1e-4); points within 0.03 of the shadow's edge are skipped.
#[test]
fn isosurfaces_are_hit_shaded_and_cast_shadows() {
    let r = shared_renderer();
    let radius = 0.6f32;
    // 1. The white furnace.
    let a = 0.45f32;
    let mut s = pt_scene(16);
    s.settings.background = [1.0; 4];
    s.settings.path.spp = 4;
    s.settings.path.samples_per_frame = 4;
    add_iso_sphere(&mut s, Vec3::ZERO, [a; 3], 1.0, None);
    let img = render_still(r, &s);
    let (mut on, mut off) = (0, 0);
    for y in 0..16 {
        for x in 0..16 {
            let (wx, wy) = pixel_xy(x, y, 16, 3.0);
            let rr = (wx * wx + wy * wy).sqrt();
            let px = img[y * 16 + x];
            if rr < radius - 0.03 {
                assert!((px[1] - a).abs() < 1e-4, "furnace: pixel ({x}, {y}) on the sphere = {px:?}, want {a}");
                on += 1;
            } else if rr > radius + 0.03 {
                assert!((px[1] - 1.0).abs() < 1e-4, "furnace: pixel ({x}, {y}) beside the sphere = {px:?}, want 1");
                off += 1;
            }
        }
    }
    assert!(on > 20 && off > 20, "furnace: {on} pixels on the sphere, {off} beside");

    // 3. Shadow rays stopped (or dimmed) by the isosurface.
    let e = 2.0f32;
    for opacity in [1.0f32, 0.5] {
        let mut s = pt_scene(32);
        s.settings.path.spp = 4;
        s.settings.path.samples_per_frame = 4;
        s.settings.path.max_bounces = 1;
        s.add_mesh(quad(vrt::Material { ior: 1.0, ..flat([0.5; 3], 1.0) }), Mat4::IDENTITY);
        let centre = Vec3::new(0.0, 0.0, 0.8);
        add_iso_sphere(&mut s, centre, [0.5; 3], opacity, None);
        let c = std::f32::consts::FRAC_1_SQRT_2;
        let l = Vec3::new(c, 0.0, c);
        s.lights = vec![Light::Directional { direction: -l, color: [1.0; 3], intensity: e }];
        let img = render_still(r, &s);
        let lit = 0.5 / std::f32::consts::PI * e * c;
        let shadowed = (1.0 - opacity) * (1.0 - opacity) * lit;
        let (mut n_lit, mut n_shadow) = (0, 0);
        for y in 0..32 {
            for x in 0..32 {
                let (wx, wy) = pixel_xy(x, y, 32, 3.0);
                if wx.abs() > 0.97 || wy.abs() > 0.97 || (wx * wx + wy * wy).sqrt() < radius + 0.03 {
                    continue; // off the square, or behind the sphere
                }
                // Distance from the sphere's centre to the shadow ray's line from the point.
                let p = Vec3::new(wx, wy, 0.0);
                let dc = centre - p;
                let dist = (dc - l * dc.dot(l)).length();
                let px = img[y * 32 + x];
                if dist < radius - 0.03 {
                    assert!((px[0] - shadowed).abs() < 1e-4, "opacity {opacity}: shadowed pixel ({x}, {y}) = {px:?}, want {shadowed}");
                    n_shadow += 1;
                } else if dist > radius + 0.03 {
                    assert!((px[0] - lit).abs() < 1e-4, "opacity {opacity}: lit pixel ({x}, {y}) = {px:?}, want {lit}");
                    n_lit += 1;
                }
            }
        }
        eprintln!("opacity {opacity}: {n_shadow} shadowed and {n_lit} lit pixels");
        assert!(n_shadow > 10 && n_lit > 100, "opacity {opacity}: {n_shadow} shadowed, {n_lit} lit pixels");
    }
    // 2. The sphere in a constant absorbing medium.
    let (size, height, sigma, e) = (32usize, 1.4f32, 1.0f32, 2.0f32);
    let spp = 256u32;
    let mut s = pt_scene(size as u32);
    s.camera.projection = vrt::Projection::Orthographic { height };
    s.settings.path.spp = spp;
    s.settings.path.samples_per_frame = 64;
    s.settings.path.max_bounces = 1;
    let k = add_iso_sphere(&mut s, Vec3::ZERO, [a; 3], 1.0, Some(constant_tf(0.0, [1.0; 3])));
    let reference = vrt::gpu::renderer::instance_reference_length(&s, k);
    s.volume_instances[k].transfer = constant_tf(1.0 - (-sigma * reference).exp(), [1.0; 3]);
    s.volume_instances[k].display.albedo = Some(0.0);
    s.lights = vec![Light::Directional { direction: Vec3::new(0.0, 0.0, -1.0), color: [1.0; 3], intensity: e }];
    let img = render_still(r, &s);
    let (mut got, mut want, mut var, mut n_on, mut beside_max) = (0.0f64, 0.0f64, 0.0f64, 0usize, 0.0f32);
    for y in 0..size {
        for x in 0..size {
            let (wx, wy) = pixel_xy(x, y, size, height);
            let rr = (wx * wx + wy * wy).sqrt();
            let px = img[y * size + x];
            if rr < radius - 0.03 {
                let z = (radius * radius - rr * rr).sqrt();
                let t = (-sigma * (1.0 - z)).exp() as f64;
                let k_px = (a / std::f32::consts::PI * e * z / radius) as f64;
                got += px[0] as f64;
                want += k_px * t * t;
                // The estimate is K * Bernoulli(T) * (ratio-tracking estimate <= 1 of T): its
                // variance is at most K^2 T^2 per sample.
                var += (k_px * t).powi(2) / spp as f64;
                n_on += 1;
            } else if rr > radius + 0.03 {
                beside_max = beside_max.max(px[0].abs());
            }
        }
    }
    let bound = 4.0 * var.sqrt();
    eprintln!("sphere in a medium: {n_on} pixels sum {got:.3} vs closed form {want:.3} (bound {bound:.3})");
    assert!(n_on > 300 && (got - want).abs() < bound, "sphere in a medium: {got} vs exp(-2 sigma L) closed form {want} (bound {bound})");
    assert_eq!(beside_max, 0.0, "pixels beside the sphere saw light in a black, absorbing scene");
    s.lights.clear();
    s.settings.background = [1.0; 4];
    let spp = 64u32;
    s.settings.path.spp = spp;
    let img = render_still(r, &s);
    let t_box = (-2.0 * sigma).exp() as f64;
    let (mut sum, mut n) = (0.0f64, 0usize);
    for y in 0..size {
        for x in 0..size {
            let (wx, wy) = pixel_xy(x, y, size, height);
            if (wx * wx + wy * wy).sqrt() > radius + 0.03 {
                sum += img[y * size + x][0] as f64;
                n += 1;
            }
        }
    }
    let mean = sum / n as f64;
    let bound = 4.0 * (t_box * (1.0 - t_box) / (n as f64 * spp as f64)).sqrt();
    eprintln!("beside the sphere: mean {mean:.4} over {n} pixels vs exp(-2 sigma) = {t_box:.4} (bound {bound:.4})");
    assert!(n > 200 && (mean - t_box).abs() < bound, "beside the sphere: {mean} vs exp(-2 sigma) {t_box}");
}

/// Per-volume albedo and g (`[[volumes]] albedo`, `anisotropy`) over the frame's defaults:
/// - white furnace (background 1, 8 spp): the box of albedo 1 renders 1 at every pixel (bound
///   1e-3) although the default albedo is 0.3;
/// - two boxes side by side (albedo 1 and 0.5): the picture with the albedos given per volume is
///   bit for bit the one where the default supplies either (the same seed draws the same
///   numbers, so only which albedo a collision uses could differ), and the 0.5 box is darker
///   than the albedo-1 one (its mean below 0.9, the other's 1 within 1e-3);
/// - the thin slab of `single_scattering_in_a_thin_slab` with g = 0.7 given on the volume (the
///   default 0) matches the analytic single-scattering integral for g = 0.7 within 2%.
#[test]
fn per_volume_albedo_and_anisotropy() {
    let r = shared_renderer();
    let mut s = pt_scene(16);
    s.settings.background = [1.0; 4];
    s.settings.path.max_bounces = 256;
    s.settings.path.spp = 8;
    s.settings.path.samples_per_frame = 8;
    s.settings.path.albedo = 0.3;
    add_box(&mut s, 0.5, [1.0; 3]);
    s.volume_instances[0].display.albedo = Some(1.0);
    for (i, px) in render_still(r, &s).iter().enumerate() {
        assert!((px[0] - 1.0).abs() < 1e-3, "per-volume albedo 1: pixel {i} = {px:?}, not 1");
    }
    // Two boxes 1.2 wide, 0.4 apart, filling the left and right of the view.
    let two = |albedo: f32, own: [Option<f32>; 2]| {
        let mut s = pt_scene(16);
        s.settings.background = [1.0; 4];
        s.settings.path.max_bounces = 256;
        s.settings.path.spp = 8;
        s.settings.path.samples_per_frame = 8;
        s.settings.path.albedo = albedo;
        for (k, x) in [-0.8f32, 0.8].into_iter().enumerate() {
            s.add_volume(constant_volume(8, 1.0), Mat4::from_translation(Vec3::new(x, 0.0, 0.0)) * scale(1.2), constant_tf(0.5, [1.0; 3]));
            s.volume_instances[k].display.albedo = own[k];
        }
        render_still(r, &s)
    };
    let both = two(0.8, [Some(1.0), Some(0.5)]);
    assert_eq!(both, two(1.0, [None, Some(0.5)]), "the left box's albedo 1 from the default differs from its own");
    assert_eq!(both, two(0.5, [Some(1.0), None]), "the right box's albedo 0.5 from the default differs from its own");
    let side_mean = |img: &[[f32; 4]], left: bool| {
        let px: Vec<f32> = (0..16 * 16).filter(|i| ((i % 16) < 8) == left).map(|i| img[i][0]).collect();
        px.iter().sum::<f32>() / px.len() as f32
    };
    let (l, rt) = (side_mean(&both, true), side_mean(&both, false));
    eprintln!("two boxes: albedo 1 side {l:.4}, albedo 0.5 side {rt:.4}");
    assert!(rt < 0.9 && rt < l, "the albedo-0.5 box is not darker: {rt} vs {l}");

    // The slab, g on the volume.
    let (h, sigma, e) = (0.2f32, 1.5f32, 2.0f32);
    let mut s = pt_scene(32);
    s.add_volume(constant_volume(8, 1.0), Mat4::from_scale(Vec3::new(8.0, 8.0, h)), constant_tf(0.0, [1.0; 3]));
    let reference = vrt::gpu::renderer::instance_reference_length(&s, 0);
    s.volume_instances[0].transfer = constant_tf(1.0 - (-sigma * reference).exp(), [1.0; 3]);
    s.volume_instances[0].display.anisotropy = Some(0.7);
    let c = std::f32::consts::FRAC_1_SQRT_2;
    s.lights = vec![Light::Directional { direction: Vec3::new(c, 0.0, c), color: [1.0; 3], intensity: e }];
    s.settings.path.max_bounces = 1;
    s.settings.path.spp = 256;
    s.settings.path.samples_per_frame = 64;
    let k = sigma * (1.0 - 1.0 / c);
    let integral = (-sigma * h / c).exp() * (1.0 - (-k * h).exp()) / k;
    let g = 0.7f32;
    let hg = (1.0 - g * g) / (4.0 * std::f32::consts::PI * (1.0 + g * g - 2.0 * g * c).powf(1.5));
    let want = sigma * e * hg * integral;
    let img = render_still(r, &s);
    let mean = img.iter().map(|p| p[0] as f64).sum::<f64>() / img.len() as f64;
    let rel = (mean / want as f64 - 1.0).abs();
    eprintln!("per-volume g 0.7: single scattering {mean:.5} vs analytic {want:.5} ({:.2}%)", rel * 100.0);
    assert!(rel < 0.02, "per-volume g 0.7: {mean} vs analytic {want}");
    // A bad per-volume value is refused naming the key.
    let mut bad = s.clone();
    bad.volume_instances[0].display.anisotropy = Some(1.0);
    let err = r.prepare(&bad).err().expect("|g| = 1 prepared").to_string();
    assert!(err.contains("anisotropy"), "{err:?} does not name anisotropy");
    bad.volume_instances[0].display.anisotropy = None;
    bad.volume_instances[0].display.albedo = Some(-0.5);
    let err = r.prepare(&bad).err().expect("albedo -0.5 prepared").to_string();
    assert!(err.contains("albedo"), "{err:?} does not name albedo");
}
