//! Scenes from files handed in as bytes: the page's drop, picker and `?url=` all end here. The
//! same rule as `vrt render FILES` (src/cli/render.rs `scene_from_inputs_with`): every file's
//! first picture (`vrt_core::first_picture`, `first_picture_molecule`), and the light and camera
//! of `first_picture::FirstView`. Plain Rust: built and tested natively as well.

use std::sync::Arc;

use glam::Mat4;
use vrt_core::molecule::{self, Style};
use vrt_core::{io, LoadError, Scene};

/// A file the page was given: its name (which picks the reader) and its bytes.
pub struct InputFile {
    pub name: String,
    pub bytes: Arc<Vec<u8>>,
}

/// A scene built from files, with one line per file saying how it is shown.
pub struct Built {
    pub scene: Scene,
    pub notes: Vec<String>,
}

/// Builds the scene of `files` for a `width x height` view, as `vrt render FILES --width W
/// --height H` does. The first file that fails to load is the error (naming it); nothing of
/// the batch is kept then.
pub fn scene_from_files(files: &[InputFile], width: u32, height: u32) -> Result<Built, LoadError> {
    let mut scene = Scene::default();
    let mut notes = Vec::new();
    let mut view = vrt_core::first_picture::FirstView::default();
    for f in files {
        let path = std::path::Path::new(&f.name);
        if molecule::is_molecule_path(path) {
            let m = molecule::load_molecule_from_bytes(&f.name, f.bytes.clone(), &Default::default())?;
            let auto = vrt_core::first_picture_molecule::auto_molecule_representation(&m, None);
            notes.push(format!("{}: {}", f.name, auto.reason));
            vrt_core::first_picture_molecule::apply_molecule_settings(&mut scene.settings);
            scene.add_molecule(m, Mat4::IDENTITY, auto.representations);
        } else if io::is_mesh_path(path) {
            let m = io::load_mesh_from_bytes(&f.name, f.bytes.clone())?;
            notes.push(format!("{}: a mesh of {} triangles", f.name, m.indices.len() / 3));
            scene.add_mesh(m, Mat4::IDENTITY);
        } else {
            let v = io::load_volume_from_bytes(&f.name, f.bytes.clone(), &Default::default())?;
            let (_, reason) = view.add_volume(&mut scene, v);
            notes.push(format!("{}: {reason}", f.name));
        }
    }
    scene.settings.width = width;
    scene.settings.height = height;
    view.frame(&mut scene);
    Ok(Built { scene, notes })
}

/// The built-in default scene (`vrt render` with no file) at `width x height`: its camera is
/// the default scene's own, as the CLI keeps it.
pub fn default_scene(width: u32, height: u32) -> Scene {
    let mut s = vrt_core::default_scene();
    s.settings.width = width;
    s.settings.height = height;
    s
}

/// The level control of a volume instance's first isosurface: the level in the data's units
/// and in standard deviations from the mean, and the data range for the slider.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct LevelInfo {
    pub level: f32,
    pub min: f32,
    pub max: f32,
    pub mean: f64,
    pub std: f64,
}

impl LevelInfo {
    /// The level in sigma (standard deviations above the mean; 0 for a constant map).
    pub fn sigma(&self) -> f64 {
        if self.std > 0.0 {
            (self.level as f64 - self.mean) / self.std
        } else {
            0.0
        }
    }
}

/// The level of the first isosurface of the first volume instance that has one.
pub fn level_info(scene: &Scene) -> Option<(usize, LevelInfo)> {
    scene.volume_instances.iter().enumerate().find_map(|(i, vi)| {
        let iso = vi.display.isosurfaces.first()?;
        let st = &scene.volumes.get(vi.volume)?.stats;
        Some((i, LevelInfo { level: iso.level, min: st.min, max: st.max, mean: st.mean, std: st.std }))
    })
}

/// Sets that isosurface's level (clamped to the data range); `false` when no volume has one.
pub fn set_level(scene: &mut Scene, level: f32) -> bool {
    let Some((i, info)) = level_info(scene) else { return false };
    if !level.is_finite() {
        return false;
    }
    scene.volume_instances[i].display.isosurfaces[0].level = level.clamp(info.min, info.max);
    true
}

/// Shows every molecule instance as one representation of `style` coloured by `color` (both
/// by name, as `--style` and `--color-by` take them), or with `style == "auto"` as its first
/// picture again. Errors name the unknown style or scheme.
pub fn set_molecule_style(scene: &mut Scene, style: &str, color: &str) -> Result<(), String> {
    let color = molecule::ColorBy::parse(color).ok_or_else(|| format!("unknown colour scheme {color:?}"))?;
    let style = if style == "auto" { None } else { Some(Style::parse(style).ok_or_else(|| format!("unknown style {style:?}"))?) };
    for mi in &mut scene.molecule_instances {
        let Some(m) = scene.molecules.get(mi.molecule) else { continue };
        mi.representations = match style {
            None => vrt_core::first_picture_molecule::auto_molecule_representation(m, None).representations,
            Some(s) => {
                let mut r = molecule::Representation::new(s);
                r.color = color.clone();
                vec![r]
            }
        };
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;
    use glam::Vec3;
    use vrt_core::Camera;

    fn data(name: &str) -> InputFile {
        let p = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../../tests/data").join(name);
        InputFile { name: name.into(), bytes: Arc::new(std::fs::read(&p).unwrap()) }
    }

    #[test]
    fn a_map_from_bytes_is_the_map_from_its_file() {
        // The same loader behind both entries: voxels, placement, first picture and camera.
        let f = data("EMD-3197.map");
        let built = scene_from_files(&[f], 96, 72).unwrap();
        let file = io::load_volume(&std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../../tests/data/EMD-3197.map")).unwrap();
        let v = &built.scene.volumes[0];
        assert_eq!(v.dims, file.dims);
        assert_eq!(v.data.len(), file.data.len());
        assert_eq!(v.stats.mean, file.stats.mean);
        let auto = vrt_core::auto_representation(&file);
        assert_eq!(built.scene.volume_instances[0].display.isosurfaces[0].level, auto.display.isosurfaces[0].level);
        assert!(built.notes[0].starts_with("EMD-3197.map: "), "{:?}", built.notes);
        let (lo, hi) = auto.focus.unwrap();
        let mut cam = Camera::look_at(Vec3::new(0.0, 0.0, 1.0), Vec3::ZERO, Vec3::Y, 40.0);
        cam.fit_bounds(lo, hi, 96.0 / 72.0);
        assert_eq!(built.scene.camera.eye, cam.eye);
    }

    #[test]
    fn gzip_from_bytes_and_errors_name_the_file() {
        let built = scene_from_files(&[data("3pqr.ccp4.gz")], 64, 64).unwrap();
        assert_eq!(built.scene.volumes[0].name, "3pqr");
        // A truncated map: the loader's own message, naming the file, and no scene.
        let mut f = data("EMD-3197.map");
        let cut = f.bytes.len() / 2;
        f.bytes = Arc::new(f.bytes[..cut].to_vec());
        let e = scene_from_files(&[f], 64, 64).err().expect("a truncated map must fail").to_string();
        assert!(e.contains("EMD-3197.map") && e.to_lowercase().contains("truncated"), "{e}");
        let e = scene_from_files(&[InputFile { name: "notes.txt".into(), bytes: Arc::new(b"hello".to_vec()) }], 64, 64).err().unwrap().to_string();
        assert!(e.contains("notes.txt") && e.contains("unknown file format"), "{e}");
    }

    #[test]
    fn molecules_and_levels() {
        let mut built = scene_from_files(&[data("3pqr.pdb")], 64, 64).unwrap();
        assert_eq!(built.scene.molecules.len(), 1);
        set_molecule_style(&mut built.scene, "licorice", "element").unwrap();
        let r = &built.scene.molecule_instances[0].representations;
        assert_eq!((r.len(), r[0].style, &r[0].color), (1, Style::Licorice, &molecule::ColorBy::Element));
        assert!(set_molecule_style(&mut built.scene, "wireframe", "chain").unwrap_err().contains("wireframe"));
        let mut s = scene_from_files(&[data("EMD-3197.map")], 64, 64).unwrap().scene;
        let (_, info) = level_info(&s).unwrap();
        assert!(set_level(&mut s, info.max + 10.0));
        let (_, after) = level_info(&s).unwrap();
        assert_eq!(after.level, info.max);
        assert!(((after.sigma() * after.std + after.mean) - after.level as f64).abs() < 1e-3);
    }
}
