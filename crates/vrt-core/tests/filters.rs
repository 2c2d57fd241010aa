//! Filters against closed forms: a delta's Gaussian is the sampled normalised kernel, the median
//! removes a lone spike, invert swaps min and max, bin 2 of a ramp gives the ramp's block means,
//! and bad parameters are refused with a clear error.

use glam::{Mat3, Vec3};
use vrt_core::{Filter, FilterError, SigmaUnit, Volume, VoxelData};

fn volume(dims: [u32; 3], f: impl Fn(u32, u32, u32) -> f32, voxel: Vec3) -> Volume {
    let mut d = Vec::new();
    for z in 0..dims[2] {
        for y in 0..dims[1] {
            for x in 0..dims[0] {
                d.push(f(x, y, z));
            }
        }
    }
    Volume::new("t", dims, VoxelData::F32(d), Vec3::new(1.0, 2.0, 3.0), Mat3::from_diagonal(voxel), "test")
}

fn f32s(v: &Volume) -> &[f32] {
    match &v.data {
        VoxelData::F32(d) => d,
        _ => panic!("filters give f32 voxels"),
    }
}

/// The normalised Gaussian, sampled at integer offsets, computed here without truncation
/// (sum over +-60 sigma), so the library's truncated kernel must agree within its tail mass.
fn kernel(sigma: f64, i: i64) -> f64 {
    let g = |k: i64| (-(k * k) as f64 / (2.0 * sigma * sigma)).exp();
    let r = (60.0 * sigma).ceil() as i64;
    g(i) / (-r..=r).map(g).sum::<f64>()
}

#[test]
fn gaussian_of_a_delta_is_the_sampled_kernel() {
    let n = 25u32;
    let c = 12u32;
    let delta = volume([n, n, n], |x, y, z| if (x, y, z) == (c, c, c) { 1.0 } else { 0.0 }, Vec3::ONE);
    for sigma in [0.7f32, 1.5, 2.0] {
        let out = Filter::Gaussian { sigma, unit: SigmaUnit::Voxels }.apply(&delta).unwrap();
        let d = f32s(&out);
        let mut worst = 0f64;
        for z in 0..n {
            for y in 0..n {
                for x in 0..n {
                    let (i, j, k) = (x as i64 - c as i64, y as i64 - c as i64, z as i64 - c as i64);
                    let want = kernel(sigma as f64, i) * kernel(sigma as f64, j) * kernel(sigma as f64, k);
                    worst = worst.max((d[out.index(x, y, z)] as f64 - want).abs());
                }
            }
        }
        assert!(worst < 1e-4, "sigma {sigma}: largest difference from the sampled kernel {worst}");
        let sum: f64 = d.iter().map(|&v| v as f64).sum();
        assert!((sum - 1.0).abs() < 1e-4, "sigma {sigma}: the mass {sum} is not kept");
    }
}

#[test]
fn gaussian_sigma_in_world_units_divides_by_the_voxel_size() {
    // Voxels 2 units wide along x, 1 along y and z: sigma 3 units is 1.5 voxels along x and 3
    // along y and z; compare with the voxel-sigma filter of a volume of unit voxels per axis.
    let n = 31u32;
    let delta = |vs: Vec3| volume([n, n, n], |x, y, z| if (x, y, z) == (15, 15, 15) { 1.0 } else { 0.0 }, vs);
    let world = Filter::Gaussian { sigma: 3.0, unit: SigmaUnit::World }.apply(&delta(Vec3::new(2.0, 1.0, 1.0))).unwrap();
    let d = f32s(&world);
    for x in 10..21u32 {
        let want = kernel(1.5, x as i64 - 15) * kernel(3.0, 0) * kernel(3.0, 0);
        assert!((d[world.index(x, 15, 15)] as f64 - want).abs() < 1e-4, "x {x}");
    }
    for y in 5..26u32 {
        let want = kernel(1.5, 0) * kernel(3.0, y as i64 - 15) * kernel(3.0, 0);
        assert!((d[world.index(15, y, 15)] as f64 - want).abs() < 1e-4, "y {y}");
    }
}

#[test]
fn median_removes_a_single_voxel_spike() {
    let v = volume([7, 6, 5], |x, y, z| if (x, y, z) == (3, 2, 2) { 1000.0 } else { 5.0 }, Vec3::ONE);
    let out = Filter::Median3.apply(&v).unwrap();
    assert!(f32s(&out).iter().all(|&x| x == 5.0), "the spike survived: max {}", out.stats.max);
    // A smooth ramp is its own median (a linear function's 3x3x3 neighbourhood is symmetric).
    let ramp = volume([6, 6, 6], |x, y, z| (x + 2 * y + 3 * z) as f32, Vec3::ONE);
    let out = Filter::Median3.apply(&ramp).unwrap();
    for (z, y, x) in [(2u32, 2u32, 2u32), (1, 3, 4), (4, 4, 1)] {
        assert_eq!(f32s(&out)[out.index(x, y, z)], (x + 2 * y + 3 * z) as f32);
    }
}

#[test]
fn invert_maps_min_to_max() {
    let v = volume([4, 3, 2], |x, y, z| x as f32 * 2.0 - y as f32 + 10.0 * z as f32 - 3.0, Vec3::ONE);
    let out = Filter::Invert.apply(&v).unwrap();
    assert_eq!((out.stats.min, out.stats.max), (v.stats.min, v.stats.max));
    let (lo, hi) = (v.stats.min, v.stats.max);
    for z in 0..2 {
        for y in 0..3 {
            for x in 0..4 {
                let a = v.value(x, y, z);
                let b = out.value(x, y, z);
                assert_eq!(b, lo + hi - a);
                if a == lo {
                    assert_eq!(b, hi);
                }
            }
        }
    }
}

#[test]
fn normalise_gives_mean_0_and_sd_1() {
    let v = volume([5, 4, 3], |x, y, z| (x * x + y + 7 * z) as f32, Vec3::ONE);
    let out = Filter::Normalise.apply(&v).unwrap();
    assert!(out.stats.mean.abs() < 1e-6 && (out.stats.std - 1.0).abs() < 1e-5, "{:?}", out.stats);
    let flat = volume([2, 2, 2], |_, _, _| 4.0, Vec3::ONE);
    assert!(matches!(Filter::Normalise.apply(&flat), Err(FilterError::NoSpread(_))));
}

#[test]
fn bin_2_of_a_ramp_is_the_ramps_means() {
    // 7 voxels along x: the 7th is left out (3 whole blocks).
    let v = volume([7, 4, 6], |x, y, z| x as f32 + 10.0 * y as f32 + 100.0 * z as f32, Vec3::new(0.5, 1.0, 2.0));
    let out = Filter::Bin(2).apply(&v).unwrap();
    assert_eq!(out.dims, [3, 2, 3]);
    for z in 0..3 {
        for y in 0..2 {
            for x in 0..3 {
                // The mean of a linear function over a block is its value at the block's centre.
                let want = (2 * x) as f32 + 0.5 + 10.0 * ((2 * y) as f32 + 0.5) + 100.0 * ((2 * z) as f32 + 0.5);
                assert_eq!(out.value(x, y, z), want, "block {x},{y},{z}");
            }
        }
    }
    // Placed at the blocks' centres: voxel (0,0,0) of the result sits between the first two.
    assert!((out.index_to_world(Vec3::ZERO) - v.index_to_world(Vec3::splat(0.5))).length() < 1e-6);
    assert!((out.index_to_world(Vec3::X) - v.index_to_world(Vec3::new(2.5, 0.5, 0.5))).length() < 1e-6);
    let b4 = Filter::Bin(4).apply(&v).unwrap();
    assert_eq!(b4.dims, [1, 1, 1]);
    assert_eq!(b4.value(0, 0, 0), 1.5 + 15.0 + 150.0);
}

#[test]
fn bad_parameters_give_clear_errors() {
    let v = volume([4, 4, 4], |x, _, _| x as f32, Vec3::ONE);
    for sigma in [0.0f32, -1.0, f32::NAN, f32::INFINITY] {
        let e = Filter::Gaussian { sigma, unit: SigmaUnit::Voxels }.apply(&v).unwrap_err();
        assert!(matches!(e, FilterError::BadSigma(_)), "{e}");
        assert!(e.to_string().contains("sigma must be a finite number > 0"), "{e}");
    }
    let e = Filter::Bin(0).apply(&v).unwrap_err();
    assert_eq!(e, FilterError::BadBin(0));
    assert!(e.to_string().contains("at least 1"), "{e}");
    assert!(matches!(Filter::Bin(5).apply(&v), Err(FilterError::BinTooLarge { factor: 5, .. })));
    for bad in ["gaussian", "gaussian:x", "gaussian:0", "gaussian:nan", "gaussian:1:parsec", "bin:0", "bin", "bin:2.5", "median:3", "blur"] {
        let e = Filter::parse(bad).unwrap_err();
        assert!(e.to_string().contains(bad) || matches!(e, FilterError::BadSigma(_) | FilterError::BadBin(_)), "{bad}: {e}");
    }
}

#[test]
fn text_forms_round_trip() {
    let chain = Filter::parse_list("gaussian:1.5, gaussian:2:world,median,bin:4,invert,normalize").unwrap();
    assert_eq!(
        chain,
        vec![
            Filter::Gaussian { sigma: 1.5, unit: SigmaUnit::Voxels },
            Filter::Gaussian { sigma: 2.0, unit: SigmaUnit::World },
            Filter::Median3,
            Filter::Bin(4),
            Filter::Invert,
            Filter::Normalise
        ]
    );
    for f in chain {
        assert_eq!(Filter::parse(&f.text()).unwrap(), f);
    }
}

/// Times each filter on a 256^3 volume (printed; run with `--nocapture`). Ignored by default:
/// it allocates about 200 MB and takes seconds on 2 cores.
#[test]
#[ignore]
fn filters_256_timing() {
    let n = 256u32;
    let v = volume([n, n, n], |x, y, z| ((x * 7 + y * 13 + z * 29) % 17) as f32, Vec3::ONE);
    for f in [
        Filter::Gaussian { sigma: 1.0, unit: SigmaUnit::Voxels },
        Filter::Gaussian { sigma: 2.0, unit: SigmaUnit::Voxels },
        Filter::Median3,
        Filter::Bin(2),
        Filter::Invert,
        Filter::Normalise,
    ] {
        let t = std::time::Instant::now();
        let out = f.apply(&v).unwrap();
        println!("{:>12} on 256^3: {:.2} s ({} threads), result {:?}", f.text(), t.elapsed().as_secs_f64(), rayon::current_num_threads(), out.dims);
    }
}

fn data(name: &str) -> std::path::PathBuf {
    std::path::PathBuf::from(concat!(env!("CARGO_MANIFEST_DIR"), "/../../tests/data/")).join(name)
}

#[test]
fn scene_file_filters_apply_in_order_and_save_back() {
    let dir = data("");
    let text = "[[volumes]]\nfile = \"BallBinary30x30x30.nrrd\"\nfilters = [\"bin:2\", \"invert\"]\n";
    let scene = vrt_core::scene_file::load_scene_str(text, &dir, std::path::Path::new("t.toml")).unwrap();
    let raw = vrt_core::io::load_volume(&data("BallBinary30x30x30.nrrd")).unwrap();
    let want = Filter::Invert.apply(&Filter::Bin(2).apply(&raw).unwrap()).unwrap();
    let got = &scene.volumes[0];
    assert_eq!(got.dims, [15, 15, 15]);
    assert_eq!(got.data, want.data);
    assert_eq!(got.filters, vec![Filter::Bin(2), Filter::Invert]);
    let saved = vrt_core::scene_file::to_scene_file(&scene, &dir, std::path::Path::new("t.toml")).unwrap();
    assert_eq!(saved.volumes[0].filters, Some(vec!["bin:2".to_string(), "invert".to_string()]));

    let bad = "[[volumes]]\nfile = \"BallBinary30x30x30.nrrd\"\nfilters = [\"gaussian:-1\"]\n";
    let e = vrt_core::scene_file::load_scene_str(bad, &dir, std::path::Path::new("t.toml")).unwrap_err().to_string();
    assert!(e.contains("t.toml") && e.contains("filters") && e.contains("sigma must be a finite number > 0"), "{e}");
}
