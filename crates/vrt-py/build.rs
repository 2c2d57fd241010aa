//! Empty on purpose: it exists so that `[build-dependencies]` in Cargo.toml can pin the features
//! of syn on the host side to those pyo3's macros use (see the feature pins there).
fn main() {}
