//! The GPU path is alive: a wgpu device opens (lavapipe in CI) and a compute shader computes
//! what it should.

mod common;

#[test]
fn trivial_compute_shader_output_is_right() {
    let g = common::gpu();
    let input: Vec<u32> = (0..1000).map(|i| i * 7 + 3).collect();
    let out = vrt::gpu::run_trivial(&g.device, &g.queue, &input).unwrap();
    assert_eq!(out.len(), input.len());
    for (i, (&x, &y)) in input.iter().zip(&out).enumerate() {
        assert_eq!(y, x.wrapping_mul(x).wrapping_add(i as u32), "element {i}");
    }
}
