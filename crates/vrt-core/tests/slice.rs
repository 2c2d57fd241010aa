//! Slices against closed forms: a ramp's slice through a two-point transfer function gives the
//! ramp's values through that map, pixel for pixel; medical orientation puts anterior up; slabs
//! take the maximum or the mean.

use glam::{Mat3, Vec3};
use vrt_core::slice::{extract, frame, SlabMode, SliceError, SliceSpec, View};
use vrt_core::{ControlPoint, TransferFunction, Volume, VolumeFileFormat, VoxelData};

fn ramp(dims: [u32; 3], axes: Mat3) -> Volume {
    let mut d = Vec::new();
    for z in 0..dims[2] {
        for y in 0..dims[1] {
            for x in 0..dims[0] {
                d.push(x as f32 + 10.0 * y as f32 + 100.0 * z as f32);
            }
        }
    }
    Volume::new("ramp", dims, VoxelData::F32(d), Vec3::ZERO, axes, "test")
}

fn nrrd(mut v: Volume, space: &str) -> Volume {
    v.file_format = VolumeFileFormat::Nrrd;
    v.format = format!("NRRD float, 5x4x3, space {space}");
    v
}

fn spec(view: View, index: u32) -> SliceSpec {
    SliceSpec { view, index, thickness: 1, mode: SlabMode::Mean }
}

#[test]
fn a_ramps_slice_shows_the_ramp_through_the_colour_map() {
    let v = ramp([5, 4, 3], Mat3::IDENTITY);
    // Black at 0, (1, 0.5, 0.25) at 400: channel c of value x is 255 * c * x / 400.
    let tf = TransferFunction::new(vec![
        ControlPoint { value: 0.0, rgba: [0.0, 0.0, 0.0, 0.0], albedo: None },
        ControlPoint { value: 400.0, rgba: [1.0, 0.5, 0.25, 1.0], albedo: None },
    ]);
    for (view, index) in [(View::Axial, 2u32), (View::Coronal, 1), (View::Sagittal, 3)] {
        let s = extract(&v, &spec(view, index)).unwrap();
        let px = s.rgba8(&vrt_core::slice::Shading::Transfer(&tf));
        for row in 0..s.height {
            for col in 0..s.width {
                // Grid planes: right is the lower grid axis, up the higher one, row 0 at the top.
                let up = s.height - 1 - row;
                let (x, y, z) = match view {
                    View::Axial => (col, up, index),
                    View::Coronal => (col, index, up),
                    View::Sagittal => (index, col, up),
                };
                let value = x as f32 + 10.0 * y as f32 + 100.0 * z as f32;
                assert_eq!(s.values[(row * s.width + col) as usize], value, "{view:?} {col},{row}");
                let want = [1.0f32, 0.5, 0.25].map(|c| (255.0 * c * value / 400.0).round() as u8);
                let i = ((row * s.width + col) * 4) as usize;
                assert_eq!(&px[i..i + 4], &[want[0], want[1], want[2], 255], "{view:?} pixel {col},{row} of value {value}");
            }
        }
    }
    let grey = extract(&v, &spec(View::Axial, 0)).unwrap().rgba8(&vrt_core::slice::Shading::Window { level: 20.0, width: 40.0 });
    // Value 0 at level - width/2 is black, value 34 (top-right pixel... row 0 is y = 3) is 34/40.
    let top_right = &grey[(4 * 4)..(4 * 4 + 3)];
    assert_eq!(top_right, &[(255.0f32 * 34.0 / 40.0).round() as u8; 3]);
}

#[test]
fn medical_axial_slices_show_anterior_up() {
    // LPS: anterior is -y, so the top row is y = 0; the patient's left (+x) is on the right.
    let lps = nrrd(ramp([5, 4, 3], Mat3::IDENTITY), "left-posterior-superior");
    let s = extract(&lps, &spec(View::Axial, 1)).unwrap();
    assert_eq!(frame(&lps, View::Axial).labels, ["R", "L", "A", "P"]);
    assert_eq!(s.values[0], 100.0, "top-left is x 0, y 0 (anterior, patient right)");
    assert_eq!(s.values[(s.width * s.height - 1) as usize], 4.0 + 30.0 + 100.0);
    // RAS: anterior is +y (top row y = 3) and the patient's left is -x (right column x = 0).
    let ras = nrrd(ramp([5, 4, 3], Mat3::IDENTITY), "right-anterior-superior");
    let s = extract(&ras, &spec(View::Axial, 1)).unwrap();
    assert_eq!(s.values[0], 4.0 + 30.0 + 100.0, "top-left is x 4 (patient right), y 3 (anterior)");
    assert_eq!(s.values[4], 30.0 + 100.0);
    // Coronal of LPS: superior (+z) up; sagittal: posterior (+y) on the right, superior up.
    let c = extract(&lps, &spec(View::Coronal, 2)).unwrap();
    assert_eq!((c.width, c.height), (5, 3));
    assert_eq!(c.values[0], 20.0 + 200.0, "top-left: x 0, z 2");
    let g = extract(&lps, &spec(View::Sagittal, 1)).unwrap();
    assert_eq!((g.width, g.height), (4, 3));
    assert_eq!(g.values[3], 1.0 + 30.0 + 200.0, "top-right: most posterior y 3, z 2");
}

#[test]
fn medical_planes_follow_permuted_space_directions() {
    // Grid axis 0 runs along world z (superior), axis 2 along -x (patient right in LPS): the
    // axial plane's normal is grid axis 0 and the screen's right (patient left, +x) runs
    // against grid axis 2.
    let axes = Mat3::from_cols(Vec3::Z, -Vec3::Y, -Vec3::X * 2.0);
    let v = nrrd(ramp([3, 4, 5], axes), "left-posterior-superior");
    let f = frame(&v, View::Axial);
    assert_eq!(f.normal, 0);
    assert_eq!((f.right.axis, f.right.flip), (2, true));
    // Up is anterior (-y); grid axis 1 runs along -y, so it runs up: row 0 is its far end.
    assert_eq!((f.up.axis, f.up.flip), (1, false));
    let s = extract(&v, &spec(View::Axial, 1)).unwrap();
    assert_eq!((s.width, s.height), (5, 4));
    assert_eq!(s.pixel_size, [2.0, 1.0]);
    // Top-left: grid axis 2 at its far end (4), axis 1 at its far end (3).
    assert_eq!(s.values[0], 1.0 + 30.0 + 400.0);
}

#[test]
fn thick_slabs_take_the_max_or_the_mean() {
    let v = ramp([5, 4, 6], Mat3::IDENTITY);
    let max = extract(&v, &SliceSpec { view: View::Axial, index: 2, thickness: 3, mode: SlabMode::Max }).unwrap();
    assert_eq!(max.slices, 1..4);
    let mean = extract(&v, &SliceSpec { view: View::Axial, index: 2, thickness: 3, mode: SlabMode::Mean }).unwrap();
    // Top-left pixel is x 0, y 3: slices 1, 2, 3 hold 130, 230, 330.
    assert_eq!(max.values[0], 330.0);
    assert_eq!(mean.values[0], 230.0);
    // Clipped at the grid's end: slices 4 and 5 only.
    let end = extract(&v, &SliceSpec { view: View::Axial, index: 5, thickness: 4, mode: SlabMode::Mean }).unwrap();
    assert_eq!(end.slices, 4..6);
    assert_eq!(end.values[0], 30.0 + 450.0);
    assert_eq!(
        extract(&v, &SliceSpec { view: View::Axial, index: 6, thickness: 1, mode: SlabMode::Max }).unwrap_err(),
        SliceError::OutOfRange { view: "axial", index: 6, count: 6 }
    );
    assert_eq!(extract(&v, &SliceSpec { view: View::Axial, index: 0, thickness: 0, mode: SlabMode::Max }).unwrap_err(), SliceError::ZeroThickness);
}
