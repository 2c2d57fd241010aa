//! WGSL composition and validation.
//!
//! Shaders live in `shaders/` at the workspace root and are embedded at build time. An entry file
//! pulls shared code with `#import "lib/name.wgsl"` lines; each file is included once, in the order
//! first imported. The composed text keeps a line map so that every naga error names the original
//! file and line (`shaders/lib/bvh_functions.wgsl:42:7: ...`), not a line of the composed blob.
//! Entry points and workgroup sizes are read back from the naga module, not repeated in Rust.

use crate::scene_gpu::bindings::FrameBlock;
use crate::GpuError;

/// Every shader file, by its path relative to `shaders/`.
pub const SHADER_FILES: &[(&str, &str)] = &[
    ("lib/scene_types.wgsl", include_str!("../../../shaders/lib/scene_types.wgsl")),
    ("lib/scene_bindings.wgsl", include_str!("../../../shaders/lib/scene_bindings.wgsl")),
    ("lib/counters.wgsl", include_str!("../../../shaders/lib/counters.wgsl")),
    ("lib/bvh_functions.wgsl", include_str!("../../../shaders/lib/bvh_functions.wgsl")),
    ("lib/march_types.wgsl", include_str!("../../../shaders/lib/march_types.wgsl")),
    ("lib/stream_functions.wgsl", include_str!("../../../shaders/lib/stream_functions.wgsl")),
    ("lib/volume_functions.wgsl", include_str!("../../../shaders/lib/volume_functions.wgsl")),
    ("lib/volume_march.wgsl", include_str!("../../../shaders/lib/volume_march.wgsl")),
    ("lib/volume_transmittance.wgsl", include_str!("../../../shaders/lib/volume_transmittance.wgsl")),
    ("lib/iso_functions.wgsl", include_str!("../../../shaders/lib/iso_functions.wgsl")),
    ("lib/iso_march.wgsl", include_str!("../../../shaders/lib/iso_march.wgsl")),
    ("lib/volume_lighting.wgsl", include_str!("../../../shaders/lib/volume_lighting.wgsl")),
    ("lib/iso_shading.wgsl", include_str!("../../../shaders/lib/iso_shading.wgsl")),
    ("lib/iso_mesh.wgsl", include_str!("../../../shaders/lib/iso_mesh.wgsl")),
    ("lib/plane_shading.wgsl", include_str!("../../../shaders/lib/plane_shading.wgsl")),
    ("lib/shading_functions.wgsl", include_str!("../../../shaders/lib/shading_functions.wgsl")),
    ("lib/random_functions.wgsl", include_str!("../../../shaders/lib/random_functions.wgsl")),
    ("lib/composite_functions.wgsl", include_str!("../../../shaders/lib/composite_functions.wgsl")),
    ("lib/preintegration.wgsl", include_str!("../../../shaders/lib/preintegration.wgsl")),
    ("lib/pt_rng.wgsl", include_str!("../../../shaders/lib/pt_rng.wgsl")),
    ("lib/pt_media.wgsl", include_str!("../../../shaders/lib/pt_media.wgsl")),
    ("lib/pt_iso.wgsl", include_str!("../../../shaders/lib/pt_iso.wgsl")),
    ("lib/pt_bsdf.wgsl", include_str!("../../../shaders/lib/pt_bsdf.wgsl")),
    ("lib/pt_env.wgsl", include_str!("../../../shaders/lib/pt_env.wgsl")),
    ("lib/pt_light_functions.wgsl", include_str!("../../../shaders/lib/pt_light_functions.wgsl")),
    ("lib/pt_lights.wgsl", include_str!("../../../shaders/lib/pt_lights.wgsl")),
    ("primary.wgsl", include_str!("../../../shaders/primary.wgsl")),
    ("path_trace.wgsl", include_str!("../../../shaders/path_trace.wgsl")),
    ("post_figure.wgsl", include_str!("../../../shaders/post_figure.wgsl")),
    ("ao_volume.wgsl", include_str!("../../../shaders/ao_volume.wgsl")),
    ("light_volume.wgsl", include_str!("../../../shaders/light_volume.wgsl")),
    ("macrocells.wgsl", include_str!("../../../shaders/macrocells.wgsl")),
    ("macrocell_distance.wgsl", include_str!("../../../shaders/macrocell_distance.wgsl")),
    ("ceiling.wgsl", include_str!("../../../shaders/ceiling.wgsl")),
    ("trivial.wgsl", include_str!("../../../shaders/trivial.wgsl")),
    ("preint_table.wgsl", include_str!("../../../shaders/preint_table.wgsl")),
    ("gaussian_density.wgsl", include_str!("../../../shaders/gaussian_density.wgsl")),
    ("denoise.wgsl", include_str!("../../../shaders/denoise.wgsl")),
    ("pt_sampling_test.wgsl", include_str!("../../../shaders/pt_sampling_test.wgsl")),
];

/// Entry files (one per pass); everything else is a library file.
pub const ENTRY_FILES: &[&str] = &[
    "primary.wgsl",
    "path_trace.wgsl",
    "ao_volume.wgsl",
    "light_volume.wgsl",
    "macrocells.wgsl",
    "macrocell_distance.wgsl",
    "ceiling.wgsl",
    "trivial.wgsl",
    "preint_table.wgsl",
    "post_figure.wgsl",
    "gaussian_density.wgsl",
    "denoise.wgsl",
    "pt_sampling_test.wgsl",
];

/// Composed WGSL with a map from composed line to (file, line).
#[derive(Clone, Debug)]
pub struct Composed {
    pub entry: String,
    pub source: String,
    /// `lines[i]` = (file, 1-based line in that file) of composed line `i + 1`.
    pub lines: Vec<(String, usize)>,
}

impl Composed {
    /// File and line of a 1-based composed line.
    pub fn origin(&self, line: usize) -> (String, usize) {
        self.lines.get(line.saturating_sub(1)).cloned().unwrap_or_else(|| (self.entry.clone(), line))
    }
}

/// Parses an import line: `#import "path"` (quotes optional). Returns the path.
fn parse_import(line: &str) -> Option<&str> {
    let rest = line.trim().strip_prefix("#import")?;
    Some(rest.trim().trim_matches('"').trim_end_matches(';'))
}

/// Composes `entry` with its imports from `files` (path, text).
pub fn compose_from(entry: &str, files: &[(&str, &str)]) -> Result<Composed, GpuError> {
    fn visit(path: &str, files: &[(&str, &str)], seen: &mut Vec<String>, stack: &mut Vec<String>, out: &mut Composed) -> Result<(), GpuError> {
        if seen.iter().any(|s| s == path) {
            return Ok(());
        }
        if stack.iter().any(|s| s == path) {
            return Err(GpuError::ShaderImport(format!("import cycle: {} -> {path}", stack.join(" -> "))));
        }
        let text = files.iter().find(|(p, _)| *p == path).map(|(_, t)| *t).ok_or_else(|| {
            GpuError::ShaderImport(format!("shaders/{} imports shaders/{path}, which does not exist", stack.last().map(String::as_str).unwrap_or("?")))
        })?;
        stack.push(path.to_string());
        for (i, line) in text.lines().enumerate() {
            if let Some(dep) = parse_import(line) {
                visit(dep, files, seen, stack, out)?;
            } else {
                out.source.push_str(line);
                out.source.push('\n');
                out.lines.push((format!("shaders/{path}"), i + 1));
            }
        }
        stack.pop();
        seen.push(path.to_string());
        Ok(())
    }
    let mut out = Composed { entry: format!("shaders/{entry}"), source: String::new(), lines: Vec::new() };
    visit(entry, files, &mut Vec::new(), &mut Vec::new(), &mut out)?;
    Ok(out)
}

/// The generated shader files (`gen/...`): the WGSL declarations of the structs, constants and
/// scene bindings defined in Rust (see [`crate::layout`] and [`crate::scene_gpu::bindings`]),
/// with the frame block bound as `block` says.
pub fn generated_files(block: FrameBlock) -> &'static [(&'static str, String)] {
    static GEN: [std::sync::OnceLock<Vec<(&'static str, String)>>; 2] = [std::sync::OnceLock::new(), std::sync::OnceLock::new()];
    GEN[block as usize]
        .get_or_init(|| vec![("gen/shared.wgsl", crate::layout::wgsl_prelude()), ("gen/scene_bindings.wgsl", crate::scene_gpu::bindings::wgsl(block))])
}

/// Every shader file: the embedded ones and the generated ones (frame block as `block` says).
pub fn all_files(block: FrameBlock) -> Vec<(&'static str, &'static str)> {
    let mut files: Vec<(&'static str, &'static str)> = SHADER_FILES.to_vec();
    files.extend(generated_files(block).iter().map(|(p, t)| (*p, t.as_str())));
    files
}

/// Composes an embedded entry file (the frame block a uniform buffer).
pub fn compose(entry: &str) -> Result<Composed, GpuError> {
    compose_with(entry, FrameBlock::UniformBuffer)
}

/// Composes an embedded entry file with the frame block bound as `block` says.
pub fn compose_with(entry: &str, block: FrameBlock) -> Result<Composed, GpuError> {
    compose_from(entry, &all_files(block))
}

/// Parses and validates composed WGSL with naga; errors are placed by naga's spans, mapped to
/// the original file and line.
pub fn validate(c: &Composed) -> Result<naga::Module, GpuError> {
    let module = naga::front::wgsl::parse_str(&c.source).map_err(|e| {
        let mut msg = e.message().to_string();
        for note in e.notes() {
            msg.push_str(&format!("\n  note: {note}"));
        }
        shader_error(c, msg, e.labels().map(|(span, label)| (span, label.to_string())).collect())
    })?;
    let mut v = naga::valid::Validator::new(naga::valid::ValidationFlags::all(), naga::valid::Capabilities::all());
    v.validate(&module).map_err(|e| {
        // The error and its causes, outermost first.
        let mut msg = e.as_inner().to_string();
        let mut cause = std::error::Error::source(e.as_inner());
        while let Some(c) = cause {
            msg.push_str(&format!(": {c}"));
            cause = c.source();
        }
        shader_error(c, msg, e.spans().cloned().collect())
    })?;
    Ok(module)
}

/// An error at naga `spans` (byte ranges of the composed source, each with its label): placed at
/// the first span's file, line and column, every span listed with its own position after the
/// message.
fn shader_error(c: &Composed, mut msg: String, spans: Vec<(naga::Span, String)>) -> GpuError {
    let at = |span: naga::Span| {
        let l = span.location(&c.source);
        let (file, line) = c.origin(l.line_number as usize);
        (file, line, l.line_position as usize)
    };
    let spans: Vec<_> = spans.into_iter().filter(|(s, _)| s.is_defined()).collect();
    for (span, label) in &spans {
        let (file, line, column) = at(*span);
        msg.push_str(&format!("\n  {file}:{line}:{column}: {label}"));
    }
    let (file, line, column) = spans.first().map(|(s, _)| at(*s)).unwrap_or_else(|| (c.entry.clone(), 0, 0));
    GpuError::Shader { file, line, column, msg }
}

/// Workgroup size of a compute entry point, read from the naga module.
pub fn workgroup_size(module: &naga::Module, entry_point: &str) -> Option<[u32; 3]> {
    module.entry_points.iter().find(|e| e.name == entry_point).map(|e| e.workgroup_size)
}

/// A validated shader module ready for pipelines.
pub struct Shader {
    pub module: wgpu::ShaderModule,
    pub naga: naga::Module,
    pub composed: Composed,
}

impl Shader {
    /// Composes (the frame block as [`FrameBlock::for_device`] says), validates with naga
    /// (errors name file and line) and creates the wgpu module.
    pub fn load(device: &wgpu::Device, entry: &str) -> Result<Self, GpuError> {
        let ShaderIr { naga, composed } = ShaderIr::load(device, entry)?;
        let module =
            device.create_shader_module(wgpu::ShaderModuleDescriptor { label: Some(entry), source: wgpu::ShaderSource::Wgsl(composed.source.clone().into()) });
        Ok(Self { module, naga, composed })
    }

    pub fn workgroup_size(&self, entry_point: &str) -> [u32; 3] {
        workgroup_size(&self.naga, entry_point).unwrap_or([1, 1, 1])
    }
}

/// A validated shader that pipelines with override constants are made from: each pipeline gets
/// its own module, pruned for its constants ([`crate::specialise::prune`]), so the driver never
/// sees the branches those constants rule out.
pub struct ShaderIr {
    pub naga: naga::Module,
    pub composed: Composed,
}

impl ShaderIr {
    /// Composes (the frame block as [`FrameBlock::for_device`] says) and validates with naga
    /// (errors name file and line); no wgpu module yet.
    pub fn load(device: &wgpu::Device, entry: &str) -> Result<Self, GpuError> {
        let composed = compose_with(entry, FrameBlock::for_device(device))?;
        let naga = validate(&composed)?;
        Ok(Self { naga, composed })
    }

    /// The wgpu module for a pipeline with these override `constants` (pass the same ones to the
    /// pipeline: the overrides stay in the module). wgpu takes the naga module as it is on native
    /// backends and, on the web, hands the browser naga's WGSL of it.
    pub fn module(&self, device: &wgpu::Device, label: &str, constants: &[(&str, f64)]) -> wgpu::ShaderModule {
        let pruned = crate::specialise::prune(&self.naga, constants);
        log_pipeline(label, constants);
        device
            .create_shader_module(wgpu::ShaderModuleDescriptor { label: Some(label), source: wgpu::ShaderSource::Naga(std::borrow::Cow::Owned(pruned.module)) })
    }

    pub fn workgroup_size(&self, entry_point: &str) -> [u32; 3] {
        workgroup_size(&self.naga, entry_point).unwrap_or([1, 1, 1])
    }
}

/// `VRT_LOG_PIPELINES=FILE`: appends a line per specialised pipeline module made (the program,
/// the pipeline's label, the override constants set to 1), so that the variants a run (the test
/// suite, a viewer session) makes can be counted: each is one LLVM compile on lavapipe
/// (docs/testing.md). A diagnostic; nothing is written without it.
fn log_pipeline(label: &str, constants: &[(&str, f64)]) {
    let Some(path) = std::env::var_os("VRT_LOG_PIPELINES") else { return };
    use std::io::Write;
    let on: Vec<&str> = constants.iter().filter(|(_, v)| *v == 1.0).map(|(k, _)| *k).collect();
    let exe = std::env::current_exe().ok().and_then(|p| p.file_name().map(|n| n.to_string_lossy().into_owned())).unwrap_or_default();
    if let Ok(mut f) = std::fs::OpenOptions::new().create(true).append(true).open(path) {
        let _ = writeln!(f, "{exe}\t{label}\t{}", on.join(","));
    }
}
