//! vrt in the browser: vrt-core's loaders and first-picture rule and vrt-gpu's renderer on
//! WebGPU, driven by the page in `web/` (build it with `cargo run -p xtask -- web`).
//!
//! [`scene`] (scenes from files given as bytes) is plain Rust and tested natively; camera
//! gestures are vrt-core's `camera_controller` (the desktop viewer's); `viewer` (the
//! wasm-bindgen API the page calls) exists on wasm32 only.

pub mod scene;

#[cfg(target_arch = "wasm32")]
pub mod present;
#[cfg(target_arch = "wasm32")]
pub mod viewer;
