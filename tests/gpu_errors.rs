//! Impossible settings and data that do not fit the GPU are clear errors, never panics.

mod common;

use common::*;
use glam::{Mat3, Vec3};
use vrt::{Volume, VoxelData};

/// Past the 3D-texture limit a volume is bricked (auto storage); with bricking off it is refused
/// with the limit and what to do.
#[test]
fn volume_larger_than_the_3d_texture_limit_is_bricked_or_refused_with_advice() {
    let r = shared_renderer();
    let max = gpu().device.limits().max_texture_dimension_3d;
    let n = max + 1;
    let v = Volume::new("long", [n, 1, 1], VoxelData::U8(vec![1; n as usize]), Vec3::ZERO, Mat3::IDENTITY, "test");
    let mut s = analytic_scene(8);
    s.add_volume(v, scale(1.0), constant_tf(0.5, [1.0; 3]));
    let p = r.prepare(&s).expect("bricked");
    assert!(p.atlas().grids[0].is_some());
    let never = vrt::StorageOptions { mode: vrt::BrickMode::Never, ..Default::default() };
    let e = r.prepare_with(&s, &never).err().unwrap_or_else(|| panic!("must not fit")).to_string();
    assert!(e.contains("largest 3D texture") && e.contains(&max.to_string()) && e.contains("downsample"), "message should say the limit and what to do: {e}");
}

#[test]
fn all_nan_volume_is_an_error() {
    let r = renderer();
    let mut s = analytic_scene(8);
    let v = Volume::new("nan", [4, 4, 4], VoxelData::F32(vec![f32::NAN; 64]), Vec3::ZERO, Mat3::IDENTITY, "test");
    s.add_volume(v, scale(1.0), constant_tf(0.5, [1.0; 3]));
    let e = r.prepare(&s).err().unwrap_or_else(|| panic!("all-NaN volume")).to_string();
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

/// An injected GPU error (a buffer over `max_buffer_size`, a validation error that wgpu's
/// default handler turns into a panic) comes back from an error scope as a `GpuError` that names
/// what was created and its size; the renderer on the same device still renders afterwards.
#[test]
fn injected_gpu_error_is_returned_and_the_renderer_stays_usable() {
    let r = renderer();
    let device = &gpu().device;
    let size = device.limits().max_buffer_size.saturating_add(4).next_multiple_of(4);
    let scope = vrt::gpu::ErrorScope::push(device);
    let _buf = device.create_buffer(&wgpu::BufferDescriptor {
        label: Some("oversized test buffer"),
        size,
        usage: wgpu::BufferUsages::STORAGE,
        mapped_at_creation: false,
    });
    let e = scope.pop(|| format!("the oversized test buffer ({size} bytes)")).expect_err("over max_buffer_size must fail");
    assert!(matches!(e, vrt::GpuError::Validation { .. } | vrt::GpuError::OutOfMemory { .. }), "{e:?}");
    let msg = e.to_string();
    assert!(msg.contains("oversized test buffer") && msg.contains(&size.to_string()), "names what and how big: {msg}");
    // No error escaped to the uncaptured handler, and the renderer works.
    assert!(r.health().take_uncaptured().is_empty());
    let mut s = analytic_scene(16);
    s.settings.background = [0.2, 0.3, 0.4, 1.0];
    let img = render_color(&r, &s);
    assert!(img.iter().all(|p| *p == [0.2, 0.3, 0.4, 1.0]), "renders the background after the error");
}

/// 10,000 volume instances with distinct transfer functions need 160 MiB of LUTs, over
/// lavapipe's 128 MiB storage binding limit (instances with the same one share it,
/// `tests/many_instances.rs`): before, `create_bind_group` panicked (exit 101); now a limits
/// error says what is needed, what the GPU has, and what to do.
#[test]
fn too_many_volume_instances_is_a_limits_error() {
    let r = renderer();
    let max = gpu().device.limits().max_storage_buffer_binding_size.min(gpu().device.limits().max_buffer_size);
    let n = (max / (1024 * 16) + 1) as usize;
    if n > 40_000 {
        eprintln!("skipped: this GPU binds {max} bytes, {n} instances would be needed");
        return;
    }
    let mut s = analytic_scene(8);
    s.volumes.push(constant_volume(2, 1.0));
    for k in 0..n {
        s.volume_instances.push(vrt::VolumeInstance {
            volume: 0,
            transform: scale(1.0),
            transfer: constant_tf(0.5, [k as f32 / n as f32, 1.0, 1.0]),
            visible: true,
            display: Default::default(),
        });
    }
    let e = r.prepare(&s).err().unwrap_or_else(|| panic!("over the binding limit"));
    let msg = e.to_string();
    assert!(matches!(e, vrt::GpuError::Limits(_)), "{e:?}");
    assert!(msg.contains("LUTs") && msg.contains(&max.to_string()) && msg.contains("fewer volume instances"), "{msg}");
    let mut s = analytic_scene(8);
    s.add_volume(constant_volume(4, 1.0), scale(1.0), constant_tf(0.5, [1.0; 3]));
    assert!(r.prepare(&s).is_ok(), "the renderer still prepares a small scene");
}

/// After the device is lost every renderer call returns `GpuError::DeviceLost` (the viewer
/// then opens a new device and prepares its scene again).
#[test]
fn device_loss_is_reported() {
    let r = renderer();
    let mut s = analytic_scene(8);
    s.add_volume(constant_volume(4, 1.0), scale(1.0), constant_tf(0.5, [1.0; 3]));
    let p = r.prepare(&s).unwrap();
    let mut t = r.create_target(8, 8).unwrap();
    r.health().mark_lost("test: simulated loss");
    let e = r.render(&p, &mut t, &s.camera, &s.settings).expect_err("lost");
    assert!(matches!(e, vrt::GpuError::DeviceLost { .. }) && e.to_string().contains("simulated loss"), "{e}");
    assert!(matches!(r.prepare(&s), Err(vrt::GpuError::DeviceLost { .. })));
    assert!(matches!(r.create_target(8, 8), Err(vrt::GpuError::DeviceLost { .. })));
}

/// A real out-of-memory error: 16 GiB volume-atlas-sized textures (2048^3 R16Float) are created
/// under error scopes until the GPU refuses one; the error must come back as a value (wgpu's
/// default handler panics: the "write_texture out-of-memory, exit 101" of issue 14), and the
/// renderer must render after the textures are freed. Ignored by default (it fills the GPU's
/// memory; on lavapipe that is host memory): run with `VRT_OOM_TEST=1 cargo test --release
/// --test gpu_errors -- --ignored real_out_of_memory`. Not yet run on a real GPU (2026-12-15:
/// the GPU machine could not be reached with this branch's build); run it there before relying on it.
#[test]
#[ignore]
fn real_out_of_memory_is_an_error_and_the_renderer_recovers() {
    if std::env::var("VRT_OOM_TEST").is_err() {
        eprintln!("skipped: set VRT_OOM_TEST=1");
        return;
    }
    let r = renderer();
    let device = &gpu().device;
    let n = device.limits().max_texture_dimension_3d.min(2048);
    let bytes = n as u64 * n as u64 * n as u64 * 2;
    let mut held = Vec::new();
    let mut failure = None;
    for i in 0..64 {
        let scope = vrt::gpu::ErrorScope::push(device);
        let t = device.create_texture(&wgpu::TextureDescriptor {
            label: Some("oom test texture"),
            size: wgpu::Extent3d { width: n, height: n, depth_or_array_layers: n },
            mip_level_count: 1,
            sample_count: 1,
            dimension: wgpu::TextureDimension::D3,
            format: wgpu::TextureFormat::R16Float,
            usage: wgpu::TextureUsages::TEXTURE_BINDING | wgpu::TextureUsages::COPY_DST,
            view_formats: &[],
        });
        match scope.pop(|| format!("oom test texture {i} ({n}^3 R16Float, {bytes} bytes)")) {
            Ok(()) => held.push(t),
            Err(e) => {
                failure = Some(e);
                break;
            }
        }
    }
    let e = failure.expect("64 textures of 16 GiB cannot all fit");
    eprintln!("after {} textures ({} GiB): {e}", held.len(), (held.len() as u64 * bytes) >> 30);
    assert!(matches!(e, vrt::GpuError::OutOfMemory { .. }), "{e:?}");
    assert!(e.to_string().contains("oom test texture"));
    drop(held);
    let mut s = analytic_scene(16);
    s.add_volume(constant_volume(8, 1.0), scale(1.0), constant_tf(0.5, [1.0; 3]));
    let img = render_color(&r, &s);
    assert!(img.iter().any(|p| p[3] > 0.1), "renders after the out-of-memory error");
}
