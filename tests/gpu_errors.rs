//! Impossible settings and data that do not fit the GPU are clear errors, never panics.

mod common;

use common::*;
use glam::{Mat3, Vec3};
use vrt::{Volume, VoxelData};

#[test]
fn volume_larger_than_the_3d_texture_limit_is_refused_with_advice() {
    let r = renderer();
    let max = gpu().device.limits().max_texture_dimension_3d;
    let n = max + 1;
    let v = Volume::new("long", [n, 1, 1], VoxelData::U8(vec![1; n as usize]), Vec3::ZERO, Mat3::IDENTITY, "test");
    let mut s = analytic_scene(8);
    s.add_volume(v, scale(1.0), constant_tf(0.5, [1.0; 3]));
    let e = r.prepare(&s).err().expect("must not fit").to_string();
    assert!(e.contains("largest 3D texture") && e.contains(&max.to_string()) && e.contains("downsample"), "message should say the limit and what to do: {e}");
}

#[test]
fn all_nan_volume_is_an_error() {
    let r = renderer();
    let mut s = analytic_scene(8);
    let v = Volume::new("nan", [4, 4, 4], VoxelData::F32(vec![f32::NAN; 64]), Vec3::ZERO, Mat3::IDENTITY, "test");
    s.add_volume(v, scale(1.0), constant_tf(0.5, [1.0; 3]));
    let e = r.prepare(&s).err().expect("all-NaN volume").to_string();
    assert!(e.contains("no finite value"), "{e}");
}

#[test]
fn impossible_settings_and_targets_are_errors() {
    let r = renderer();
    assert!(r.create_target(0, 16).is_err());
    let max2d = gpu().device.limits().max_texture_dimension_2d;
    assert!(r.create_target(max2d + 1, 4).is_err());
    let mut s = analytic_scene(8);
    s.add_volume(constant_volume(4, 1.0), scale(1.0), constant_tf(0.5, [1.0; 3]));
    let p = r.prepare(&s).unwrap();
    let mut t = r.create_target(8, 8).unwrap();
    for bad in [
        |st: &mut vrt::RenderSettings| st.step_size = 0.0,
        |st: &mut vrt::RenderSettings| st.step_size = f32::NAN,
        |st: &mut vrt::RenderSettings| st.max_layers = 0,
        |st: &mut vrt::RenderSettings| st.early_termination = 0.0,
        |st: &mut vrt::RenderSettings| {
            st.ao.enabled = true;
            st.ao.directions = 0
        },
    ] {
        let mut st = s.settings;
        bad(&mut st);
        let e = r.render(&p, &mut t, &s.camera, &st).expect_err("invalid setting must be refused");
        assert!(e.to_string().contains("invalid setting"), "{e}");
    }
    let mut cam = s.camera;
    cam.target = cam.eye;
    assert!(r.render(&p, &mut t, &cam, &s.settings).is_err(), "degenerate camera");
    // A singular instance transform is refused at prepare.
    s.volume_instances[0].transform = glam::Mat4::ZERO;
    assert!(r.prepare(&s).is_err());
}
