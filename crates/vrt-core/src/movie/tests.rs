use super::*;
use crate::{Camera, Scene};
use glam::Vec3;

fn scene() -> Scene {
    Scene { camera: Camera::look_at(Vec3::new(0.0, 0.0, 5.0), Vec3::ZERO, Vec3::Y, 30.0), ..Default::default() }
}

fn close(a: Vec3, b: Vec3) -> bool {
    (a - b).length() < 1e-4
}

#[test]
fn a_turntable_of_n_frames_starts_at_the_camera_and_ends_one_step_short_of_a_turn() {
    let spec = MovieSpec { frames: Some(36), ..Default::default() };
    let plan = MoviePlan::new(&spec, &scene()).unwrap();
    assert_eq!(plan.frames, 36);
    assert!(close(plan.camera(0).eye, Vec3::new(0.0, 0.0, 5.0)));
    // Frame 35 is 350 degrees about +y: eye at 5 (sin 350, 0, cos 350) (right-handed about y).
    let a = 350f32.to_radians();
    assert!(close(plan.camera(35).eye, Vec3::new(5.0 * a.sin(), 0.0, 5.0 * a.cos())), "{:?}", plan.camera(35).eye);
    // A half turn ends on 180 degrees.
    let half = MoviePlan::new(&MovieSpec { frames: Some(10), degrees: 180.0, ..Default::default() }, &scene()).unwrap();
    assert!(close(half.camera(9).eye, Vec3::new(0.0, 0.0, -5.0)), "{:?}", half.camera(9).eye);
    // Rock: back at the start after a whole cycle, at +amplitude a quarter of the way.
    let rock = MoviePlan::new(&MovieSpec { frames: Some(40), path: CameraPath::Rock, rock_degrees: 20.0, ..Default::default() }, &scene()).unwrap();
    assert!((rock.angle(10) - 20.0).abs() < 1e-4 && rock.angle(0) == 0.0);
}

#[test]
fn keyframed_values_follow_their_ease() {
    let k = |frame, iso_level, ease| Keyframe { frame, iso_level: Some(iso_level), ease, ..Default::default() };
    let spec = MovieSpec {
        path: CameraPath::Still,
        keyframes: vec![k(0, 1.0, Ease::Linear), k(10, 3.0, Ease::Linear), k(20, 2.0, Ease::InOut)],
        ..Default::default()
    };
    let mut s = scene();
    s.add_volume(crate::synthetic::gaussian_atoms(4, 1, 1), glam::Mat4::IDENTITY, crate::TransferFunction::constant(0.0, 1.0, [1.0; 4]));
    s.volume_instances[0].display.isosurfaces.push(crate::Isosurface::new(0.5));
    let plan = MoviePlan::new(&spec, &s).unwrap();
    assert_eq!(plan.frames, 21);
    assert_eq!(plan.iso_level(0), Some(1.0));
    assert_eq!(plan.iso_level(5), Some(2.0));
    // In-out: frame 12 is 0.2 of the segment; smoothstep(0.2) = 0.104 of the way from 3 to 2.
    assert!((plan.iso_level(12).unwrap() - (3.0 - 0.104)).abs() < 1e-6, "{:?}", plan.iso_level(12));
    assert_eq!(plan.iso_level(20), Some(2.0));
    plan.apply(5, &mut s);
    assert_eq!(s.volume_instances[0].display.isosurfaces[0].level, 2.0);
}

#[test]
fn keyframed_poses_pass_through_their_keys() {
    let kf = |frame, eye: [f32; 3]| Keyframe { frame, eye: Some(eye), ..Default::default() };
    let spec = MovieSpec { path: CameraPath::Keyframes, keyframes: vec![kf(0, [0.0, 0.0, 5.0]), kf(8, [5.0, 0.0, 0.0])], ..Default::default() };
    let plan = MoviePlan::new(&spec, &scene()).unwrap();
    assert!(close(plan.camera(0).eye, Vec3::new(0.0, 0.0, 5.0)));
    assert!(close(plan.camera(8).eye, Vec3::new(5.0, 0.0, 0.0)));
    // Half way (in-out ease: 0.5): on the great circle at 45 degrees, at distance 5.
    let a = 45f32.to_radians();
    assert!(close(plan.camera(4).eye, Vec3::new(5.0 * a.sin(), 0.0, 5.0 * a.cos())), "{:?}", plan.camera(4).eye);
}

#[test]
fn bad_movies_are_refused() {
    let err = |spec: MovieSpec| spec.validate().unwrap_err();
    assert_eq!(err(MovieSpec { frames: Some(0), ..Default::default() }), MovieError::NoFrames);
    assert_eq!(err(MovieSpec::default()), MovieError::FrameCountMissing);
    let k = |frame| Keyframe { frame, opacity: Some(1.0), ..Default::default() };
    assert!(matches!(err(MovieSpec { keyframes: vec![k(5), k(3)], ..Default::default() }), MovieError::KeyframeOrder { index: 1, frame: 3, previous: 5 }));
    assert!(matches!(err(MovieSpec { frames: Some(4), keyframes: vec![k(5)], ..Default::default() }), MovieError::KeyframePastEnd { .. }));
    assert!(matches!(err(MovieSpec { frames: Some(4), codec: Some("mpeg9".into()), ..Default::default() }), MovieError::Codec(_)));
    let pose = Keyframe { frame: 0, eye: Some([1.0, 0.0, 0.0]), ..Default::default() };
    assert!(matches!(err(MovieSpec { frames: Some(4), keyframes: vec![pose], ..Default::default() }), MovieError::PoseWithoutKeyframePath { index: 0 }));
    assert_eq!(err(MovieSpec { frames: Some(4), path: CameraPath::Keyframes, ..Default::default() }), MovieError::NoPoses);
    // Needs the scene: no volume to key.
    let spec = MovieSpec { keyframes: vec![k(0), k(3)], ..Default::default() };
    assert!(matches!(MoviePlan::new(&spec, &scene()), Err(MovieError::Scene(_))));
}

#[test]
fn a_movie_table_reads_from_toml() {
    let text = r#"
frames = 12
path = "rock"
rock_degrees = 10
[[keyframes]]
frame = 0
opacity = 0.5
[[keyframes]]
frame = 11
opacity = 1.0
ease = "linear"
"#;
    let spec: MovieSpec = toml::from_str(text).unwrap();
    assert_eq!(spec.path, CameraPath::Rock);
    assert_eq!(spec.keyframes[1].ease, Ease::Linear);
    spec.validate().unwrap();
    assert!(toml::from_str::<MovieSpec>("frams = 3").is_err());
}

#[test]
fn time_steps_are_linear_or_keyed_and_stay_within_the_series() {
    let d = std::env::temp_dir().join(format!("vrt-movie-series-{}", std::process::id()));
    std::fs::create_dir_all(&d).unwrap();
    for i in [2, 0, 1, 3] {
        std::fs::write(d.join(format!("map_{i:03}.mrc")), b"").unwrap();
    }
    std::fs::write(d.join("other.mrc"), b"").unwrap();
    let mut s = scene();
    s.add_volume(crate::synthetic::gaussian_atoms(4, 1, 1), glam::Mat4::IDENTITY, crate::TransferFunction::constant(0.0, 1.0, [1.0; 4]));
    let series = Some(SeriesSpec::Pattern(d.join("map_*.mrc").to_string_lossy().into_owned()));
    // Linear without frames: one frame per step from time_start, every time_stride steps.
    let spec = MovieSpec { path: CameraPath::Still, time: TimeTrack::Linear, series: series.clone(), time_start: 1, ..Default::default() };
    let plan = MoviePlan::new(&spec, &s).unwrap();
    let t = plan.time.as_ref().unwrap();
    let names: Vec<String> = t.series.iter().map(|p| p.file_name().unwrap().to_string_lossy().into_owned()).collect();
    assert_eq!(names, ["map_000.mrc", "map_001.mrc", "map_002.mrc", "map_003.mrc"]);
    assert_eq!(plan.frames, 3);
    assert_eq!((0..3).map(|i| plan.time_step(i).unwrap()).collect::<Vec<_>>(), [1, 2, 3]);
    let plan = MoviePlan::new(&MovieSpec { time_start: 0, time_stride: 2, ..spec.clone() }, &s).unwrap();
    assert_eq!((plan.frames, plan.time_step(1)), (2, Some(2)));
    // Past the series: refused, naming the count.
    let e = MoviePlan::new(&MovieSpec { frames: Some(5), time_start: 0, ..spec.clone() }, &s).unwrap_err().to_string();
    assert!(e.contains("time step 4") && e.contains("4 files"), "{e}");
    // Keyed: linear between keys, rounded to the nearest step.
    let k = |frame, time| Keyframe { frame, time: Some(time), ease: Ease::Linear, ..Default::default() };
    let keyed = MovieSpec { path: CameraPath::Still, series, keyframes: vec![k(0, 0.0), k(6, 3.0)], ..Default::default() };
    let plan = MoviePlan::new(&keyed, &s).unwrap();
    assert_eq!((0..7).map(|i| plan.time_step(i).unwrap()).collect::<Vec<_>>(), [0, 1, 1, 2, 2, 3, 3]);
    // Time with nothing to move, and linear time beside keyed time, are refused.
    let e = MoviePlan::new(&MovieSpec { path: CameraPath::Still, time: TimeTrack::Linear, ..Default::default() }, &s).unwrap_err().to_string();
    assert!(e.contains("nothing moves"), "{e}");
    assert!(MovieSpec { time: TimeTrack::Linear, ..keyed }.validate().is_err());
    std::fs::remove_dir_all(&d).ok();
}
