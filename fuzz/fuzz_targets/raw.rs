#![no_main]
//! A `.raw` volume whose layout comes from the first 6 bytes (dims 1..=16 each, voxel type,
//! byte order, header bytes 0..=63) and whose file is the rest.
use libfuzzer_sys::fuzz_target;
use vrt_core::io::RawSpec;
use vrt_core::VoxelType;

fuzz_target!(|data: &[u8]| {
    if data.len() < 6 {
        return;
    }
    let dims = [data[0], data[1], data[2]].map(|d| (d % 16) as u32 + 1);
    let ty = [VoxelType::U8, VoxelType::I8, VoxelType::U16, VoxelType::I16, VoxelType::F32][(data[3] % 5) as usize];
    let mut spec = RawSpec::new(dims, ty);
    spec.big_endian = data[4] & 1 == 1;
    spec.header_bytes = (data[5] % 64) as u64;
    vrt_fuzz::volume("raw", &data[6..], Some(spec));
});
