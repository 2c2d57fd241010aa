//! A numbered volume series in a movie (`[movie] series`): each frame's time step reads that
//! step's file into the keyed volume (its values, its source), keeps the instance's transfer
//! function and the volume's precision, skips a reread when the step is unchanged, and refuses a
//! file of another size naming it. CPU only (tiny MRC files written here).

use std::path::{Path, PathBuf};

use vrt_core::movie::{CameraPath, MoviePlan, MovieSpec, SeriesSpec, TimeTrack};

/// An MRC file (mode 2, float32) of `n`^3 voxels all `value`.
fn write_mrc(path: &Path, n: i32, value: f32) {
    let mut h = vec![0u8; 1024];
    let put_i = |h: &mut Vec<u8>, at: usize, v: i32| h[at..at + 4].copy_from_slice(&v.to_le_bytes());
    let put_f = |h: &mut Vec<u8>, at: usize, v: f32| h[at..at + 4].copy_from_slice(&v.to_le_bytes());
    for (k, v) in [n, n, n, 2, 0, 0, 0, n, n, n].iter().enumerate() {
        put_i(&mut h, 4 * k, *v);
    }
    for k in 0..3 {
        put_f(&mut h, 40 + 4 * k, n as f32); // cell: 1 Å voxels
        put_f(&mut h, 52 + 4 * k, 90.0);
        put_i(&mut h, 64 + 4 * k, k as i32 + 1); // mapc, mapr, maps
    }
    put_f(&mut h, 76, value);
    put_f(&mut h, 80, value);
    put_f(&mut h, 84, value);
    h[208..212].copy_from_slice(b"MAP ");
    h[212..216].copy_from_slice(&[0x44, 0x44, 0, 0]);
    for _ in 0..n * n * n {
        h.extend_from_slice(&value.to_le_bytes());
    }
    std::fs::write(path, h).unwrap();
}

#[test]
fn a_series_reads_each_steps_file_into_the_keyed_volume() {
    let d: PathBuf = std::env::temp_dir().join(format!("vrt-movie-series-{}", std::process::id()));
    std::fs::remove_dir_all(&d).ok();
    std::fs::create_dir_all(&d).unwrap();
    for i in 0..3 {
        write_mrc(&d.join(format!("map_{i:03}.mrc")), 4, 1.0 + i as f32);
    }
    let mut scene = vrt_core::Scene::default();
    let v = vrt_core::io::load_volume(&d.join("map_000.mrc")).unwrap();
    let tf = vrt_core::TransferFunction::constant(0.0, 4.0, [1.0, 1.0, 1.0, 0.5]);
    scene.add_volume(v, glam::Mat4::IDENTITY, tf.clone());
    scene.volumes[0].precision = vrt_core::precision::Precision::F32;
    let spec = MovieSpec {
        path: CameraPath::Still,
        time: TimeTrack::Linear,
        series: Some(SeriesSpec::Pattern(d.join("map_*.mrc").to_string_lossy().into_owned())),
        ..Default::default()
    };
    let plan = MoviePlan::new(&spec, &scene).unwrap();
    assert_eq!(plan.frames, 3, "one frame per file");
    for i in [2, 1, 1, 0] {
        plan.apply_time(i, &mut scene).unwrap();
        let v = &scene.volumes[0];
        assert_eq!((v.stats.min, v.stats.max), (1.0 + i as f32, 1.0 + i as f32), "step {i}'s values");
        assert_eq!(v.source.as_deref(), Some(d.join(format!("map_{i:03}.mrc")).as_path()));
        assert_eq!(v.precision, vrt_core::precision::Precision::F32);
        assert_eq!(scene.volume_instances[0].transfer, tf, "the transfer function stays");
    }
    // The same step again keeps the same data (no reread: the renderer uploads nothing new).
    let ptr = |s: &vrt_core::Scene| match &s.volumes[0].data {
        vrt_core::VoxelData::F32(v) => v.as_ptr() as usize,
        _ => panic!("float data"),
    };
    let p0 = ptr(&scene);
    plan.apply_time(0, &mut scene).unwrap();
    assert_eq!(ptr(&scene), p0, "not read again");
    // A file of another size is refused, naming it.
    write_mrc(&d.join("map_002.mrc"), 5, 3.0);
    let e = plan.apply_time(2, &mut scene).unwrap_err().to_string();
    assert!(e.contains("map_002.mrc") && e.contains("[5, 5, 5]"), "{e}");
    std::fs::remove_dir_all(&d).ok();
}
