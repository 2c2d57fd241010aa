//! `vrt movie --ray`: without a Python that has Ray and the vrt wheel, the error says what to
//! install (no GPU needed: refused before the adapter opens). The driver itself is tested by
//! python/tests/test_ray_movie.py.

use clap::Parser;

#[test]
fn ray_without_python_says_what_to_install() {
    // This test binary runs only this test, so the variable is not seen by another.
    std::env::set_var("VRT_PYTHON", "/nonexistent/python3");
    let dir = std::env::temp_dir().join(format!("vrt-movie-ray-cli-{}", std::process::id()));
    let out = dir.join("frames");
    let args = ["vrt", "movie", "--frames", "2", "--width", "16", "--height", "16", "--ray", "auto", "-o", out.to_str().unwrap()];
    let e = format!("{:#}", vrt::cli::run(vrt::cli::Cli::try_parse_from(args).unwrap()).unwrap_err());
    assert!(e.contains("/nonexistent/python3") && e.contains("pip install ray") && e.contains("vrt wheel"), "{e}");
    std::fs::remove_dir_all(&dir).ok();
}
