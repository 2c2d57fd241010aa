//! Helpers shared by the path tracer's sampling and denoiser tests.
#![allow(dead_code)]
pub mod pt_harness;
