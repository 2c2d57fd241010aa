//! Per-volume precision: u8 and i8 volumes live in the 8-bit atlas (R8Unorm, one byte a voxel,
//! exact), the others in the 16-bit one (R16Float of normalised values), also in one scene; an
//! i8 map renders like the same values as f32 (the filtered 8-bit value may be rounded to 8 bits
//! by the texture unit: mean under 1/255, at most 6/255), and the GPU holds one byte per 8-bit
//! voxel next to a 16-bit volume.

mod common;

use common::*;
use glam::{Mat3, Vec3};
use vrt::{Volume, VoxelData};

const N: u32 = 16;

/// A field with structure (a ramp plus a bump), as i8 values -100..=100.
fn values() -> Vec<i8> {
    (0..N * N * N)
        .map(|i| {
            let (x, y, z) = ((i % N) as f32, ((i / N) % N) as f32, (i / (N * N)) as f32);
            let r2 = (x - 8.0).powi(2) + (y - 7.0).powi(2) + (z - 9.0).powi(2);
            (-100.0 + 12.0 * x + 100.0 * (-r2 / 12.0).exp()).clamp(-100.0, 100.0).round() as i8
        })
        .collect()
}

fn volume(data: VoxelData) -> Volume {
    let voxel = 1.0 / N as f32;
    Volume::new("field", [N, N, N], data, Vec3::splat(-0.5 + 0.5 * voxel), Mat3::from_diagonal(Vec3::splat(voxel)), "test")
}

fn scene(v: Volume) -> vrt::Scene {
    let mut s = analytic_scene(32);
    s.add_volume(v, scale(2.0), vrt::TransferFunction::grey(-60.0, 90.0, 0.25));
    s
}

#[test]
fn an_i8_map_renders_like_its_values_as_f32() {
    let v = values();
    let r = shared_renderer();
    let a = render_color(r, &scene(volume(VoxelData::I8(v.clone()))));
    let b = render_color(r, &scene(volume(VoxelData::F32(v.iter().map(|&x| x as f32).collect()))));
    let diffs: Vec<f32> = a.iter().zip(&b).flat_map(|(p, q)| (0..4).map(move |k| (p[k] - q[k]).abs())).collect();
    let worst = diffs.iter().fold(0.0f32, |m, &d| m.max(d));
    let mean = diffs.iter().sum::<f32>() / diffs.len() as f32;
    eprintln!("i8 (8-bit atlas) against f32 (16-bit atlas): mean {:.3}/255, max {:.2}/255", mean * 255.0, worst * 255.0);
    assert!(a.iter().filter(|p| p[3] > 0.05).count() > 100, "the field is visible");
    // The stored values are exact; what differs is the filtered value, which a texture unit may
    // round to the format's 8 bits (lavapipe does: one data unit of the i8 map).
    assert!(mean < 1.0 / 255.0 && worst < 6.0 / 255.0, "i8 against f32: mean {mean}, max {worst} (allowed 1/255 and 6/255)");
}

#[test]
fn eight_bit_volumes_keep_one_byte_a_voxel_next_to_a_sixteen_bit_one() {
    let mut s = scene(volume(VoxelData::I8(values())));
    let mut u8v = volume(VoxelData::U8(vec![7; (N * N * N) as usize]));
    u8v.name = "u8".into();
    s.add_volume(u8v, scale(1.0), constant_tf(0.1, [1.0; 3]));
    s.add_volume(volume(VoxelData::F32(vec![0.5; (N * N * N) as usize])), scale(1.0), constant_tf(0.1, [1.0; 3]));
    let r = shared_renderer();
    let p = r.prepare(&s).unwrap();
    let n = (N * N * N) as u64;
    assert_eq!(p.memory.voxel_bytes, n + n + 2 * n, "one byte for the i8 and u8 voxels, two for the f32 ones");
    use vrt::precision::Texels;
    let texels: Vec<Texels> = p.atlas().slots.iter().map(|s| s.unwrap().texels).collect();
    assert_eq!(texels, vec![Texels::Byte, Texels::Byte, Texels::Half]);
}

/// Precision f32 (R32Float, bricked): an isosurface of a ramp lies where the f32 field crosses
/// the level, within the refinement's 1e-3 voxel, where R16Float's rounding of the normalised
/// values moves it by several thousandths (its bound: half an f16 step of the range, 0.015
/// voxel here). Without FLOAT32_FILTERABLE the scene is refused with a message naming the volume.
#[test]
fn f32_precision_puts_an_isosurface_where_the_f32_field_crosses_the_level() {
    use vrt::precision::{Precision, Texels};
    const M: u32 = 64;
    const LEVEL: f32 = 40.3; // voxel z index of the crossing: the field is z itself
    let ramp = |precision: Precision| {
        let mut v = field("ramp", M, |_, _, z| z as f32);
        v.precision = precision;
        let mut s = analytic_scene(12);
        s.camera.projection = vrt::Projection::Orthographic { height: 0.9 };
        let tf = vrt::TransferFunction::constant(0.0, M as f32, [0.0; 4]);
        let k = s.add_volume(v, glam::Mat4::IDENTITY, tf);
        s.volume_instances[k].display = vrt::VolumeDisplay::isosurfaces(&[LEVEL]);
        s
    };
    let mut r = renderer();
    r.debug_iso = true;
    let f32_scene = ramp(Precision::F32);
    if !gpu().device.features().contains(wgpu::Features::FLOAT32_FILTERABLE) {
        let e = r.prepare(&f32_scene).err().expect("refused without FLOAT32_FILTERABLE").to_string();
        assert!(e.contains("ramp") && e.contains("f32") && e.contains("FLOAT32_FILTERABLE"), "{e}");
        eprintln!("skipped the f32 comparison: this adapter cannot filter R32Float ({e})");
        return;
    }
    let p = r.prepare(&f32_scene).expect("prepare f32");
    assert_eq!(p.atlas().slots[0].unwrap().texels, Texels::Float);
    assert!(p.atlas().slots[0].unwrap().bricks.is_some(), "f32 volumes are bricked");
    assert_eq!(p.memory.voxel_bytes, 4 * (M * M * M) as u64);
    // Worst distance (voxels) of the first hit from the plane z = LEVEL, over every pixel.
    let worst = |s: &vrt::Scene| {
        let img = render_color(&r, s);
        img.iter()
            .map(|c| {
                assert!(c[3] >= 0.0, "a ray missed the isosurface");
                let world_z = s.camera.eye.z - c[3];
                let z = (world_z + 0.5) * M as f32 - 0.5;
                (z - LEVEL).abs()
            })
            .fold(0.0f32, f32::max)
    };
    let exact = worst(&f32_scene);
    let half = worst(&ramp(Precision::Auto));
    eprintln!("isosurface off the f32 crossing: f32 {exact:.2e} voxel, f16 {half:.2e} voxel");
    assert!(exact <= 1e-3, "f32 storage: the surface is {exact} voxel off the crossing (allowed 1e-3)");
    let f16_bound = 0.5 * 2f32.powi(-11) * (M - 1) as f32 + 1e-3;
    assert!(half <= f16_bound, "f16 storage: {half} voxel, over its bound {f16_bound}");
    assert!(half > 2.0 * exact && half > 2e-3, "f16 storage should move this surface measurably: {half} voxel (f32: {exact})");
}
