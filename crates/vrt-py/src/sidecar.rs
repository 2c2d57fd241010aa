//! Saving scenes that hold in-memory data (numpy volumes and meshes made from arrays).
//!
//! A scene file names its volumes and meshes by file, so a volume or mesh that came from Python
//! arrays is written beside the scene file first: volume `i` as `<stem>.volume<i>.raw`
//! (little-endian voxels of its own type, x fastest; the scene file records the raw layout and
//! the spacing) and mesh `i` as `<stem>.mesh<i>.obj` (positions, normals and faces; its material
//! goes into the scene file as the instance material). A raw file puts voxel 0 at the world
//! origin, so the volume's origin moves into its instance transforms
//! (`transform * translate(origin)`), which places every voxel where it was.

use std::io::Write;
use std::path::{Path, PathBuf};

use glam::{Mat4, Vec3};
use vrt_core::{Scene, SceneError, VoxelData};

/// Path of the sidecar file `<scene stem>.<what><index>.<ext>` beside `scene_path`.
pub fn sidecar_path(scene_path: &Path, what: &str, index: usize, ext: &str) -> PathBuf {
    let stem = scene_path.file_stem().map(|s| s.to_string_lossy().into_owned()).unwrap_or_else(|| "scene".into());
    scene_path.with_file_name(format!("{stem}.{what}{index}.{ext}"))
}

fn write_err(path: &Path, e: std::io::Error) -> SceneError {
    SceneError::SceneFile { path: path.to_path_buf(), msg: format!("cannot write: {e}") }
}

/// Little-endian bytes of the voxels.
fn voxel_bytes(d: &VoxelData) -> Vec<u8> {
    match d {
        VoxelData::U8(v) => v.clone(),
        VoxelData::I8(v) => v.iter().map(|&x| x as u8).collect(),
        VoxelData::U16(v) => v.iter().flat_map(|x| x.to_le_bytes()).collect(),
        VoxelData::I16(v) => v.iter().flat_map(|x| x.to_le_bytes()).collect(),
        VoxelData::F32(v) => v.iter().flat_map(|x| x.to_le_bytes()).collect(),
    }
}

/// Writes the volumes `in_memory_volumes` and meshes `in_memory_meshes` (indices into
/// `scene.volumes` / `scene.meshes`) beside `scene_path` and returns a copy of the scene that
/// names them as its sources, ready for `vrt_core::scene_file::save_scene`.
pub fn with_sidecars(scene: &Scene, scene_path: &Path, in_memory_volumes: &[usize], in_memory_meshes: &[usize]) -> Result<Scene, SceneError> {
    let mut out = scene.clone();
    for &i in in_memory_volumes {
        let Some(v) = out.volumes.get_mut(i) else { continue };
        if v.source.is_some() {
            continue;
        }
        let a = v.axes;
        let diagonal = [a.x_axis.y, a.x_axis.z, a.y_axis.x, a.y_axis.z, a.z_axis.x, a.z_axis.y].iter().all(|&x| x == 0.0);
        if !diagonal || a.x_axis.x <= 0.0 || a.y_axis.y <= 0.0 || a.z_axis.z <= 0.0 {
            return Err(SceneError::Invalid(format!("volume {i} ({}): only axis-aligned grids with positive spacing can be saved as .raw", v.name)));
        }
        let path = sidecar_path(scene_path, "volume", i, "raw");
        let mut f = std::fs::File::create(&path).map_err(|e| write_err(&path, e))?;
        f.write_all(&voxel_bytes(&v.data)).map_err(|e| write_err(&path, e))?;
        // The raw reader places voxel 0 at the origin: carry the origin in the instance transforms.
        let shift = Mat4::from_translation(v.origin);
        v.origin = Vec3::ZERO;
        // The raw layout and the transforms now carry the whole placement.
        v.placement_override = Default::default();
        // The file holds the filtered voxels: reading it back must not filter them again.
        v.filters.clear();
        v.format = format!("raw {}, little-endian, 0-byte header", v.data.voxel_type().name());
        // What the scene file records to read it back.
        v.file_format = vrt_core::VolumeFileFormat::Raw(vrt_core::io::RawSpec {
            dims: v.dims,
            voxel_type: v.data.voxel_type(),
            big_endian: false,
            header_bytes: 0,
            spacing: [a.x_axis.x, a.y_axis.y, a.z_axis.z],
        });
        v.source = Some(path);
        for vi in out.volume_instances.iter_mut().filter(|vi| vi.volume == i) {
            vi.transform *= shift;
        }
    }
    for &i in in_memory_meshes {
        let Some(m) = out.meshes.get_mut(i) else { continue };
        if m.source.is_some() {
            continue;
        }
        let path = sidecar_path(scene_path, "mesh", i, "obj");
        let mut text = String::with_capacity(64 * (m.positions.len() + m.indices.len()));
        text.push_str(&format!("# {} (written by vrt for a scene file)\n", m.name));
        // `{}` prints the shortest text that reads back to the same f32.
        for p in &m.positions {
            text.push_str(&format!("v {} {} {}\n", p.x, p.y, p.z));
        }
        for n in &m.normals {
            text.push_str(&format!("vn {} {} {}\n", n.x, n.y, n.z));
        }
        for t in &m.indices {
            let [a, b, c] = t.map(|k| k + 1);
            text.push_str(&format!("f {a}//{a} {b}//{b} {c}//{c}\n"));
        }
        std::fs::write(&path, text).map_err(|e| write_err(&path, e))?;
        m.source = Some(path);
    }
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;
    use glam::Mat3;
    use vrt_core::{Material, Mesh, TransferFunction, Volume};

    fn temp_dir(tag: &str) -> PathBuf {
        let d = std::env::temp_dir().join(format!("vrt-py-sidecar-{tag}-{}", std::process::id()));
        std::fs::create_dir_all(&d).unwrap();
        d
    }

    #[test]
    fn in_memory_volume_and_mesh_round_trip_through_a_scene_file() {
        let dir = temp_dir("roundtrip");
        let mut s = Scene::default();
        let data: Vec<i16> = (0..4 * 3 * 2).map(|k| k as i16 * 37 - 300).collect();
        let vol = Volume::new(
            "blob",
            [4, 3, 2],
            VoxelData::I16(data.clone()),
            Vec3::new(-1.5, 0.25, 2.0),
            Mat3::from_diagonal(Vec3::new(0.5, 0.75, 1.25)),
            "numpy int16",
        );
        let tf = TransferFunction::grey(-300.0, 600.0, 0.5);
        s.add_volume(vol, Mat4::from_translation(Vec3::new(0.0, 1.0, 0.0)), tf.clone());
        let mesh = Mesh::from_triangles("tri", vec![Vec3::ZERO, Vec3::X, Vec3::new(0.1, 0.7, 0.3)], vec![[0, 1, 2]], Material::default());
        let mi = s.add_mesh(mesh, Mat4::IDENTITY);
        s.mesh_instances[mi].material_override = Some(Material { diffuse: [0.2, 0.4, 0.6], ..Default::default() });
        let path = dir.join("scene.toml");
        let saved = with_sidecars(&s, &path, &[0], &[0]).unwrap();
        vrt_core::scene_file::save_scene(&saved, &path).unwrap();
        let back = vrt_core::scene_file::load_scene(&path).unwrap();
        let v = &back.volumes[0];
        assert_eq!(v.dims, [4, 3, 2]);
        assert_eq!(v.data, VoxelData::I16(data));
        // Every voxel centre lands where it was: instance transform * (origin + axes * ijk).
        let orig = &s.volumes[0];
        for ijk in [Vec3::ZERO, Vec3::new(3.0, 2.0, 1.0), Vec3::new(1.0, 0.0, 1.0)] {
            let a = s.volume_instances[0].transform.transform_point3(orig.index_to_world(ijk));
            let b = back.volume_instances[0].transform.transform_point3(v.index_to_world(ijk));
            assert!((a - b).length() < 1e-5, "voxel {ijk}: {a} before, {b} after");
        }
        assert_eq!(back.volume_instances[0].transfer, tf);
        let m = &back.meshes[0];
        assert_eq!(m.positions, s.meshes[0].positions);
        assert_eq!(m.indices, s.meshes[0].indices);
        assert_eq!(back.mesh_instances[0].material_override.unwrap().diffuse, [0.2, 0.4, 0.6]);
        std::fs::remove_dir_all(&dir).ok();
    }

    #[test]
    fn skewed_grids_are_refused_with_a_message() {
        let dir = temp_dir("skew");
        let mut s = Scene::default();
        let mut axes = Mat3::IDENTITY;
        axes.y_axis.x = 0.3;
        s.add_volume(
            Volume::new("skew", [2, 2, 2], VoxelData::U8(vec![1; 8]), Vec3::ZERO, axes, "numpy"),
            Mat4::IDENTITY,
            TransferFunction::grey(0.0, 1.0, 0.5),
        );
        let e = with_sidecars(&s, &dir.join("s.toml"), &[0], &[]).unwrap_err().to_string();
        assert!(e.contains("axis-aligned"), "{e}");
        std::fs::remove_dir_all(&dir).ok();
    }
}
