//! Renders a volume and an OBJ mesh together from a few lines of vrt:
//! `cargo run --release --example render_files -- VOLUME [MESH.obj] [out.png]`
//! (with no arguments: the bucky ball and the Spot cow of the default scene).

use anyhow::Context;

fn main() -> anyhow::Result<()> {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let mut scene = if args.is_empty() { vrt::default_scene() } else { vrt::Scene::default() };
    if let Some(v) = args.first() {
        let volume = vrt::io::load_volume(v.as_ref())?;
        let tf = vrt::TransferFunction::preset(vrt::Preset::Density, &volume.stats);
        scene.add_volume(volume, glam::Mat4::IDENTITY, tf);
    }
    if let Some(m) = args.get(1) {
        scene.add_mesh(vrt::io::load_mesh(m.as_ref())?, glam::Mat4::IDENTITY);
    }
    if !args.is_empty() {
        scene.lights.push(vrt::Light::Directional { direction: glam::Vec3::new(-0.4, -0.8, -0.5), color: [1.0; 3], intensity: 1.0 });
        scene.fit_camera();
    }
    let out = args.get(2).map(String::as_str).unwrap_or("render_files.png");

    let ctx = vrt::GpuContext::new(None)?;
    let renderer = vrt::Renderer::new(&ctx.device, &ctx.queue)?;
    let prepared = renderer.prepare(&scene)?;
    let mut target = renderer.create_target(800, 600)?;
    renderer.render(&prepared, &mut target, &scene.camera, &scene.settings)?;
    let pixels = target.read_rgba8(&ctx.device, &ctx.queue)?;
    vrt::save_png(out.as_ref(), 800, 600, pixels).context("saving the image")?;
    println!("wrote {out}");
    Ok(())
}
