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
    let wide: Vec<bool> = p.atlas.slots.iter().map(|s| s.unwrap().wide).collect();
    assert_eq!(wide, vec![false, false, true]);
}
