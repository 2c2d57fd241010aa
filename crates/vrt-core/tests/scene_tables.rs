//! The `[figure]` and `[movie]` tables round-trip through a scene file: load -> save -> load
//! gives the same tables, for every key (each set to a value other than its default, and the
//! written text checked to hold every key of both tables and of a keyframe), with a series' paths
//! rewritten relative to the new file; the scene beside them round-trips too.

use std::path::PathBuf;

use vrt_core::figure::FigureSettings;
use vrt_core::figure_tables::load_scene_tables;
use vrt_core::movie::{CameraPath, Ease, Keyframe, MovieSpec, SeriesSpec, TimeTrack};
use vrt_core::scene_file::{load_scene, save_scene_with, SceneTables};

fn dir(tag: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("vrt-scene-tables-{tag}-{}", std::process::id()));
    std::fs::remove_dir_all(&d).ok();
    std::fs::create_dir_all(&d).unwrap();
    d
}

/// Every key away from its default.
fn tables() -> SceneTables {
    let figure = FigureSettings {
        outline_width: 3,
        outline_color: [0.1, 0.2, 0.3],
        outline_depth_jump: 0.05,
        outline_crease_deg: 40.0,
        depth_cue: true,
        depth_cue_start: 0.25,
        depth_cue_end: 0.75,
        depth_cue_color: Some([0.9, 0.8, 0.7]),
        supersample: 3,
        transparent: true,
        png16: true,
        tile: 96,
    };
    let key = |frame, eye: [f32; 3]| Keyframe {
        frame,
        eye: Some(eye),
        target: Some([0.0, 0.5, 0.0]),
        up: Some([0.0, 0.0, 1.0]),
        fov: Some(35.0),
        iso_level: Some(0.5 + frame as f32),
        opacity: Some(0.25),
        clip: Some(-0.5),
        time: Some(frame as f32 / 2.0),
        ease: Ease::Out,
    };
    let movie = MovieSpec {
        frames: Some(12),
        fps: 24.0,
        path: CameraPath::Keyframes,
        axis: Some([0.0, 0.0, 1.0]),
        degrees: 180.0,
        rock_degrees: 20.0,
        cycles: 2.0,
        keyframes: vec![key(0, [0.0, 0.0, 5.0]), key(11, [5.0, 0.0, 0.0])],
        volume: 1,
        isosurface: 2,
        clip_plane: 3,
        codec: Some("vp9".into()),
        time: TimeTrack::None,
        time_start: 2,
        time_stride: 3,
        series: Some(SeriesSpec::Pattern("maps/map_*.mrc".into())),
    };
    SceneTables { figure: Some(figure), movie: Some(movie) }
}

/// The keys of a serialised table.
fn keys(v: &toml::Value) -> Vec<String> {
    let mut k: Vec<String> = v.as_table().unwrap().keys().cloned().collect();
    k.sort();
    k
}

#[test]
fn figure_and_movie_tables_round_trip_for_every_key() {
    let (a, b) = (dir("a"), dir("b/deeper"));
    let first = a.join("scene.toml");
    // The first file as a person writes it: the series relative to the scene file.
    let t = tables();
    let mut text = String::from("[[volumes]]\nbuiltin = \"bucky\"\nsize = 8\n");
    text += &format!("[figure]\n{}", toml::to_string(t.figure.as_ref().unwrap()).unwrap());
    text += &format!("[movie]\n{}", toml::to_string(t.movie.as_ref().unwrap()).unwrap().replace("[[keyframes]]", "[[movie.keyframes]]"));
    std::fs::write(&first, &text).unwrap();
    let loaded = load_scene_tables(&first).unwrap();
    let mut want = t.clone();
    want.movie.as_mut().unwrap().series = Some(SeriesSpec::Pattern(a.join("maps/map_*.mrc").to_string_lossy().into_owned()));
    assert_eq!(loaded, want, "the tables as read (the series resolved against the file)");

    let second = b.join("again.toml");
    let scene = load_scene(&first).unwrap();
    save_scene_with(&scene, &loaded, &second).unwrap();
    let again = load_scene_tables(&second).unwrap();
    assert_eq!(again.figure, loaded.figure);
    let (m1, m2) = (loaded.movie.as_ref().unwrap(), again.movie.as_ref().unwrap());
    let norm = |s: &Option<SeriesSpec>| match s {
        Some(SeriesSpec::Pattern(p)) => {
            let mut out = PathBuf::new();
            for c in std::path::Path::new(p).components() {
                match c {
                    std::path::Component::ParentDir => {
                        out.pop();
                    }
                    c => out.push(c),
                }
            }
            out
        }
        _ => panic!("a pattern"),
    };
    assert_eq!(norm(&m2.series), norm(&m1.series), "the series names the same files from the new folder");
    assert_eq!(MovieSpec { series: None, ..m2.clone() }, MovieSpec { series: None, ..m1.clone() });

    // Every key of both tables and of a keyframe is in the written text.
    let written: toml::Value = toml::from_str(&std::fs::read_to_string(&second).unwrap()).unwrap();
    assert!(written["movie"]["series"].as_str().unwrap().starts_with("../../vrt-scene-tables-a-"), "relative: {}", written["movie"]["series"]);
    assert_eq!(keys(&written["figure"]), keys(&toml::Value::try_from(t.figure.as_ref().unwrap()).unwrap()));
    assert_eq!(keys(&written["movie"]), keys(&toml::Value::try_from(t.movie.as_ref().unwrap()).unwrap()));
    assert_eq!(keys(&written["movie"]["keyframes"][0]), keys(&toml::Value::try_from(&t.movie.as_ref().unwrap().keyframes[0]).unwrap()));
    assert_eq!(keys(&written["figure"]).len(), 12, "FigureSettings has 12 keys");
    // The scene itself round-trips beside the tables.
    let scene2 = load_scene(&second).unwrap();
    assert_eq!((scene2.camera, scene2.settings, scene2.volumes.len()), (scene.camera, scene.settings, scene.volumes.len()));
    std::fs::remove_dir_all(&a).ok();
    std::fs::remove_dir_all(b.parent().unwrap()).ok();
}
