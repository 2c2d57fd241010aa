//! vrt's build tasks (run from the repository root as `cargo xtask TASK`):
//!
//! - `web`: builds crates/vrt-web for wasm32 (release, into its own target dir `target/web`, so
//!   that it never waits on nor touches the native `target/release`), runs wasm-bindgen (this crate's pinned
//!   `wasm-bindgen-cli-support`) into `web/pkg/`, and checks the wasm's gzipped size (at most
//!   8 MB).
//! - `serve [--port N] [--data DIR] [--result FILE]`: serves `web/` on 127.0.0.1 (DIR under
//!   `/data/`; with `--result`, the first POST to `/result` is written to FILE and the server
//!   stops: the browser test's way back).
//! - `compare RESULT.json KEY=REFERENCE.png ...`: the browser test's pixels against native
//!   renders (see `compare.rs` for the metric and the tolerance).

mod compare;
mod serve;

use std::io::Write;
use std::path::{Path, PathBuf};
use std::process::{Command, ExitCode};

/// Largest gzipped wasm the page may ship (issue 28).
const MAX_WASM_GZ_BYTES: u64 = 8_000_000;

fn main() -> ExitCode {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let r = match args.first().map(String::as_str) {
        Some("web") => web(),
        Some("serve") => serve::run(&args[1..]),
        Some("compare") => compare::run(&args[1..]),
        _ => Err("usage: cargo xtask web | serve [--port N] [--data DIR] [--result FILE] | compare RESULT.json KEY=REF.png ... [--expect-error TEXT] [--native ADAPTER=MS]".into()),
    };
    match r {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("xtask: {e}");
            ExitCode::FAILURE
        }
    }
}

/// The repository root (xtask's parent).
pub fn root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).parent().expect("xtask lies in the repository").to_path_buf()
}

fn web() -> Result<(), String> {
    let root = root();
    let t0 = std::time::Instant::now();
    let cargo = std::env::var("CARGO").unwrap_or_else(|_| "cargo".into());
    let st = Command::new(cargo)
        .current_dir(&root)
        .args(["build", "--release", "-p", "vrt-web", "--lib", "--target", "wasm32-unknown-unknown", "--target-dir", "target/web"])
        .status()
        .map_err(|e| format!("cannot run cargo: {e}"))?;
    if !st.success() {
        return Err(format!("the wasm build failed ({st}); is the target installed? `rustup target add wasm32-unknown-unknown`"));
    }
    let wasm = root.join("target/web/wasm32-unknown-unknown/release/vrt_web.wasm");
    let out = root.join("web/pkg");
    std::fs::create_dir_all(&out).map_err(|e| format!("{}: {e}", out.display()))?;
    wasm_bindgen_cli_support::Bindgen::new()
        .input_path(&wasm)
        .web(true)
        .map_err(|e| e.to_string())?
        .typescript(false)
        .generate(&out)
        .map_err(|e| format!("wasm-bindgen on {}: {e}", wasm.display()))?;
    let built = out.join("vrt_web_bg.wasm");
    let bytes = std::fs::read(&built).map_err(|e| format!("{}: {e}", built.display()))?;
    let mut gz = flate2::write::GzEncoder::new(Vec::new(), flate2::Compression::best());
    gz.write_all(&bytes).map_err(|e| e.to_string())?;
    let gz_len = gz.finish().map_err(|e| e.to_string())?.len() as u64;
    println!(
        "web/pkg: vrt_web_bg.wasm {:.2} MB, gzipped {:.2} MB (limit {:.0} MB), built in {:.0} s",
        bytes.len() as f64 / 1e6,
        gz_len as f64 / 1e6,
        MAX_WASM_GZ_BYTES as f64 / 1e6,
        t0.elapsed().as_secs_f64()
    );
    if gz_len > MAX_WASM_GZ_BYTES {
        return Err(format!("the gzipped wasm has {gz_len} bytes, more than the {MAX_WASM_GZ_BYTES} allowed"));
    }
    Ok(())
}
