//! The built-in default scene: the thesis's small scene (a C60 density volume and the Spot cow
//! partly inside it), needing no files.

use glam::{Mat4, Quat, Vec3};

use crate::{bucky::bucky_ball, io::obj::parse_obj_str, Camera, Light, Material, Mesh, Scene, TransferFunction};

/// Spot the cow (Keenan Crane, public domain), 5856 triangles; see `assets/README.md`.
pub const SPOT_OBJ: &str = include_str!("../assets/spot_triangulated.obj");

/// The Spot cow mesh (public domain), with a grey material.
pub fn spot_cow() -> Mesh {
    let mut m = parse_obj_str("spot", SPOT_OBJ).expect("embedded Spot OBJ parses");
    for mat in &mut m.materials {
        *mat = Material { diffuse: [0.75, 0.75, 0.78], specular: [0.35, 0.35, 0.35], shininess: 40.0, opacity: 0.75, ..Default::default() };
    }
    m
}

/// Transfer function of the default bucky ball (u8 values 0..255).
pub fn bucky_transfer() -> TransferFunction {
    use crate::ControlPoint as P;
    TransferFunction::new(vec![
        P { value: 0.0, rgba: [0.0, 0.0, 0.0, 0.0], albedo: None },
        P { value: 40.0, rgba: [0.1, 0.3, 0.9, 0.0], albedo: None },
        P { value: 90.0, rgba: [0.2, 0.5, 1.0, 0.08], albedo: None },
        P { value: 160.0, rgba: [1.0, 0.6, 0.2, 0.35], albedo: None },
        P { value: 255.0, rgba: [1.0, 0.95, 0.8, 0.8], albedo: None },
    ])
}

/// The thesis's small scene: one bucky ball of `n^3` voxels in the unit cube at the origin,
/// scaled to 2 world units, and the cow (about 1.1 units tall) partly inside it.
pub fn thesis_scene(n: u32, cows: u32, volumes: u32) -> Scene {
    let mut s = Scene::default();
    let vol = bucky_ball(n);
    for i in 0..volumes.max(1) {
        let t = Mat4::from_translation(Vec3::new(-0.9 + 1.6 * i as f32, 0.1 * i as f32, -1.2 * i as f32)) * Mat4::from_scale(Vec3::splat(2.0));
        if i == 0 {
            s.add_volume(vol.clone(), t, bucky_transfer());
        } else {
            s.volume_instances.push(crate::VolumeInstance { volume: 0, transform: t, transfer: bucky_transfer(), visible: true, display: Default::default() });
        }
    }
    let cow = spot_cow();
    for i in 0..cows {
        let t = Mat4::from_scale_rotation_translation(
            Vec3::splat(1.1),
            Quat::from_rotation_y(2.2 + 1.2 * i as f32),
            Vec3::new(-0.15 + 1.3 * i as f32, -0.15, 0.2 - 1.4 * i as f32),
        );
        if i == 0 {
            s.add_mesh(cow.clone(), t);
        } else {
            s.mesh_instances.push(crate::MeshInstance { mesh: 0, transform: t, material_override: None, visible: true });
        }
    }
    s.lights.push(Light::default_key());
    s.camera = Camera::look_at(Vec3::new(0.3, 0.8, 4.6), Vec3::new(-0.2, 0.0, 0.0), Vec3::Y, 40.0);
    s
}

/// The default scene shown by `vrt render` and the viewer with no arguments. Ambient occlusion
/// is on (it stays interactive: see BENCHMARKS.md), at half strength and a 2-voxel volume radius,
/// so the dense C60 shell keeps its colour while its pentagon and hexagon rims and the cow's
/// folds and contact with the shell read darker.
pub fn default_scene() -> Scene {
    let mut s = thesis_scene(64, 1, 1);
    s.settings.width = 1024;
    s.settings.height = 768;
    s.settings.ao.enabled = true;
    s.settings.ao.strength = 0.5;
    s.settings.ao.radius_voxels = 2.0;
    s
}
