//! The path tracer's single-scattering albedo per transfer-function point: its interpolation,
//! its LUT, validation, and scene files (points with and without `albedo`, errors naming the
//! volume and the point as written, save/load round trips).

use std::path::Path;

use vrt_core::scene_file::{load_scene_str, scene_to_string};
use vrt_core::transfer::TransferError;
use vrt_core::{ControlPoint, TransferFunction};

fn point(value: f32, albedo: Option<f32>) -> ControlPoint {
    ControlPoint { value, rgba: [1.0, 1.0, 1.0, 0.5], albedo }
}

/// Piecewise linear like colour; a point without an albedo takes the default there; clamped
/// outside the points; no albedo anywhere: the default everywhere, and no LUT.
#[test]
fn albedo_interpolates_between_points_with_the_default_where_none_is_given() {
    let tf = TransferFunction::new(vec![point(2.0, None), point(0.0, Some(0.2)), point(1.0, Some(1.0))]);
    assert!(tf.has_albedo());
    // Sorted by value: 0 (0.2), 1 (1.0), 2 (default).
    let cases = [
        (-1.0f32, 0.7f32, 0.2f32),
        (0.0, 0.7, 0.2),
        (0.25, 0.7, 0.4),
        (0.5, 0.0, 0.6),
        (1.0, 0.3, 1.0),
        (1.5, 0.3, 0.65),
        (1.5, 0.0, 0.5),
        (2.0, 0.3, 0.3),
        (9.0, 0.9, 0.9),
    ];
    for (v, d, want) in cases {
        let got = tf.albedo_at(v, d);
        assert!((got - want).abs() < 1e-6, "albedo at {v} (default {d}) = {got}, want {want}");
    }
    // The mix: (own, weight of the default).
    assert_eq!(tf.albedo_mix(1.5), [0.5, 0.5]);
    let none = TransferFunction::grey(0.0, 1.0, 0.5);
    assert!(!none.has_albedo() && none.albedo_lut(16).is_none());
    assert_eq!(none.albedo_mix(0.3), [0.0, 1.0]);
    assert_eq!(none.albedo_at(0.3, 0.42), 0.42);
}

/// The LUT samples the mix at the colour LUT's values: entry i at lo + (hi - lo) i / (n - 1).
#[test]
fn albedo_lut_samples_the_colour_luts_values() {
    let tf = TransferFunction::new(vec![point(-1.0, Some(0.0)), point(3.0, Some(0.8))]);
    let lut = tf.albedo_lut(5).expect("a LUT");
    assert_eq!(lut.len(), 5);
    for (i, e) in lut.iter().enumerate() {
        let want = 0.8 * i as f32 / 4.0;
        assert!((e[0] - want).abs() < 1e-6 && e[1] == 0.0, "entry {i}: {e:?}, want [{want}, 0]");
    }
    assert_eq!(tf.lut(5).len(), lut.len());
}

#[test]
fn bad_albedo_names_the_point() {
    for bad in [1.5f32, -0.1, f32::NAN] {
        let tf = TransferFunction::new(vec![point(0.0, Some(0.5)), point(1.0, Some(bad))]);
        match tf.validate() {
            Err(TransferError::Albedo { index: 1, albedo }) => assert!(albedo.is_nan() == bad.is_nan() && (bad.is_nan() || albedo == bad)),
            other => panic!("albedo {bad}: {other:?}"),
        }
        let msg = tf.validate().unwrap_err().to_string();
        assert!(msg.contains("point 1") && msg.contains("albedo"), "{msg}");
    }
    // The ends are allowed.
    TransferFunction::new(vec![point(0.0, Some(0.0)), point(1.0, Some(1.0))]).validate().expect("albedo 0 and 1");
}

const HEAD: &str = "[[volumes]]\nbuiltin = \"bucky\"\nsize = 8\n";

fn load(text: &str) -> Result<vrt_core::Scene, String> {
    load_scene_str(text, Path::new("."), Path::new("albedo.toml")).map_err(|e| e.to_string())
}

/// Points with `albedo` load; points without keep reading as before; a saved scene writes the
/// key back only where given and loads to the same function.
#[test]
fn scene_files_read_and_write_point_albedo() {
    let text = format!("{HEAD}transfer = {{ points = [{{ value = 0, rgba = [1, 1, 1, 0.2], albedo = 0.3 }}, {{ value = 255, rgba = [1, 0.5, 0, 0.9] }}] }}\n");
    let s = load(&text).expect("loads");
    let tf = &s.volume_instances[0].transfer;
    assert_eq!(tf.points[0].albedo, Some(0.3));
    assert_eq!(tf.points[1].albedo, None);
    let saved = scene_to_string(&s, Path::new("."), Path::new("albedo.toml")).expect("saves");
    assert_eq!(saved.matches("albedo = 0.3").count(), 1, "{saved}");
    let back = load(&saved).expect("saved scene loads");
    assert_eq!(&back.volume_instances[0].transfer, tf);
    // Without albedo: no key written, as before.
    let plain =
        load(&format!("{HEAD}transfer = {{ points = [{{ value = 0, rgba = [0, 0, 0, 0] }}, {{ value = 1, rgba = [1, 1, 1, 1] }}] }}\n")).expect("loads");
    assert!(!plain.volume_instances[0].transfer.has_albedo());
    let saved = scene_to_string(&plain, Path::new("."), Path::new("albedo.toml")).expect("saves");
    // Each point is a `[[volumes.transfer.points]]` table, up to the next blank line.
    let points: Vec<&str> = saved.split("[[volumes.transfer.points]]").skip(1).map(|t| t.split("\n\n").next().unwrap_or(t)).collect();
    assert!(points.len() == 2 && points.iter().all(|t| t.contains("rgba") && !t.contains("albedo")), "{saved}");
}

/// A bad albedo names the file, the volume, the key and the point's index as written (the
/// points are given out of order here: index 0 is the value-200 point).
#[test]
fn scene_file_albedo_errors_name_the_volume_and_point() {
    for bad in ["1.5", "-0.5", "nan"] {
        let text = format!(
            "{HEAD}transfer = {{ points = [{{ value = 200, rgba = [1, 1, 1, 1], albedo = {bad} }}, {{ value = 0, rgba = [0, 0, 0, 0], albedo = 0.5 }}] }}\n"
        );
        let e = load(&text).err().unwrap_or_else(|| panic!("albedo {bad} loaded"));
        assert!(e.contains("albedo.toml") && e.contains("volume 0") && e.contains("point 0") && e.contains("albedo"), "{e}");
    }
}
