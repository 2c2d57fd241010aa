//! A volume longer than the GPU's largest 3D texture: `vrt render` bricks it (auto storage);
//! with bricking off (`--bricks never`) or under a memory budget it cannot meet
//! (`--gpu-budget`) it refuses it with a message that names the limit and the flags that help,
//! and each flag (`--downsample 2`, `--region`) renders.

use clap::Parser;

fn render(args: &[&str]) -> anyhow::Result<()> {
    let mut all = vec!["vrt", "render"];
    all.extend_from_slice(args);
    vrt::cli::run(vrt::cli::Cli::try_parse_from(all)?)
}

#[test]
fn a_volume_past_the_texture_limit_renders_with_each_fallback_flag() {
    let ctx = vrt::GpuContext::new(None).expect("a GPU adapter");
    let max = ctx.device.limits().max_texture_dimension_3d;
    let n = max + 2;
    let dir = std::env::temp_dir().join(format!("vrt-cli-fallbacks-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let raw = dir.join("long.raw");
    // A ramp along x, 2 x 2 voxels across.
    let bytes: Vec<u8> = (0..n as usize * 4).map(|i| ((i % n as usize) * 255 / n as usize) as u8).collect();
    std::fs::write(&raw, bytes).unwrap();
    let dims = format!("{n}x2x2");
    let png = dir.join("out.png");
    let (raw_s, png_s) = (raw.to_str().unwrap(), png.to_str().unwrap());
    let base = ["--raw-dims", dims.as_str(), "--width", "16", "--height", "8", "-o", png_s];
    let mut args = vec![raw_s];
    args.extend_from_slice(&base);
    render(&args).unwrap_or_else(|e| panic!("auto storage bricks it: {e:#}"));
    assert_eq!(image::open(&png).expect("PNG").to_rgba8().dimensions(), (16, 8));
    let mut budget = args.clone();
    budget.extend_from_slice(&["--gpu-budget", "1K"]);
    let e = format!("{:#}", render(&budget).expect_err("over the budget"));
    assert!(e.contains("memory budget") && e.contains("--downsample") && e.contains("--region"), "the message names the budget and the flags: {e}");
    args.extend_from_slice(&["--bricks", "never"]);
    let e = format!("{:#}", render(&args).expect_err("longer than the 3D-texture limit"));
    assert!(e.contains(&max.to_string()) && e.contains("--downsample") && e.contains("--region"), "the message names the limit and the flags: {e}");
    for flag in [["--downsample", "2"], ["--region", "0:100,:,:"]] {
        let _ = std::fs::remove_file(&png);
        let mut a = args.clone();
        a.extend_from_slice(&flag);
        render(&a).unwrap_or_else(|e| panic!("{flag:?}: {e:#}"));
        let img = image::open(&png).unwrap_or_else(|e| panic!("{flag:?}: no PNG: {e}")).to_rgba8();
        assert_eq!(img.dimensions(), (16, 8));
    }
    let bad = [["--region", "5000000:5000001,:,:"], ["--downsample", "0"]];
    for flag in bad {
        let mut a = args.clone();
        a.extend_from_slice(&flag);
        let e = format!("{:#}", render(&a).expect_err("impossible"));
        assert!(e.contains(flag[0]), "{flag:?}: the error names the flag: {e}");
    }
    let _ = std::fs::remove_dir_all(&dir);
}
