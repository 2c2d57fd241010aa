//! The scene's `@group(0)`, listed once: the WGSL declarations (the generated
//! `gen/scene_bindings.wgsl`), the bind-group layout and the bind group all come from
//! [`SCENE_BINDINGS`]. A pass adds only its own `@group(1)`. The read-only tables are packed
//! into two storage bindings ([`super::pack`]) so that the group holds 3 storage buffers (5
//! where the frame blocks are storage buffers), leaving a pass room under WebGPU's 8.

/// What a binding holds.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum BindingKind {
    Uniform,
    /// A frame block (the scene block `frame`, the per-view block `view`): a uniform buffer, or
    /// a read-only storage buffer where [`FrameBlock::for_device`] says so.
    Frame,
    /// A read-only storage buffer.
    Storage,
    /// A read-write storage buffer (the streamed bricks' feedback).
    StorageRw,
    /// A filterable float 3D texture.
    Texture3d,
    /// A filterable float 2D array texture.
    Texture2dArray,
    /// A filtering sampler.
    Sampler,
}

/// One entry of the scene group: binding index = position in [`SCENE_BINDINGS`].
#[derive(Clone, Copy, Debug)]
pub struct SceneBinding {
    /// The WGSL variable name.
    pub name: &'static str,
    pub kind: BindingKind,
    /// WGSL type of the variable.
    pub wgsl_type: &'static str,
    pub doc: &'static str,
}

const fn b(name: &'static str, kind: BindingKind, wgsl_type: &'static str, doc: &'static str) -> SceneBinding {
    SceneBinding { name, kind, wgsl_type, doc }
}

use BindingKind::*;

/// Every binding of the scene group, in binding order.
pub const SCENE_BINDINGS: &[SceneBinding] = &[
    b("frame", Frame, "Frame", "the scene block: roots, counts, march, shading and AO settings, where each packed table starts (no camera)"),
    b(
        "scene_geometry",
        Storage,
        "array<vec4<u32>>",
        "packed (scene_gpu::pack): BVH nodes, triangle attributes, triangles, molecule spheres, cylinders and primitive references; read through node_row, triangle_at, ...",
    ),
    b(
        "scene_tables",
        Storage,
        "array<vec4<u32>>",
        "packed (scene_gpu::pack): instances, materials, lights, volumes, isosurfaces, LUTs, clips, pre-integration sums, macrocells, pages; read through material_at, lut_at, page_at, ...",
    ),
    b("atlas", Texture3d, "texture_3d<f32>", "the 8-bit volume atlas (R8Unorm: u8 and i8 volumes)"),
    b("atlas16", Texture3d, "texture_3d<f32>", "the 16-bit volume atlas (R16Float of normalised values: u16, i16, f32 volumes)"),
    b("linear_clamp", Sampler, "sampler", ""),
    b("ao_atlas", Texture3d, "texture_3d<f32>", "precomputed volume occlusion (0 = unoccluded)"),
    b("shadow_atlas", Texture3d, "texture_3d<f32>", "light atlas: transmittance towards each of the first SHADOW_LIGHTS lights (self-shadowing)"),
    b("bricks", Texture3d, "texture_3d<f32>", "the 8-bit brick pool (bricked volumes, crate::bricks)"),
    b("bricks16", Texture3d, "texture_3d<f32>", "the 16-bit brick pool"),
    b("bricks32", Texture3d, "texture_3d<f32>", "the 32-bit brick pool (R32Float: volumes of precision f32)"),
    b(
        "preint_table",
        Texture2dArray,
        "texture_2d_array<f32>",
        "pre-integration: per LUT (layer lut_first / lut_size) the segment colour and opacity at the base step by (front, back) LUT coordinate",
    ),
    b("view", Frame, "View", "the per-view block: camera, image size, progressive accumulation (the primary pass)"),
    b(
        "stream_feedback",
        StorageRw,
        "array<atomic<u32>>",
        "per word of the pages table (page_at): 1 once a ray sampled that level-0 brick of a streamed volume while it was not resident (crate::stream)",
    ),
];

/// Binding index of a scene binding by its WGSL name.
pub fn binding_index(name: &str) -> Option<u32> {
    SCENE_BINDINGS.iter().position(|e| e.name == name).map(|i| i as u32)
}

/// Where the scene's frame blocks (`frame`, `view`) are bound.
///
/// A uniform buffer everywhere but on CPU adapters. Lavapipe (Mesa's software Vulkan driver)
/// specialises a shader on the values of the uniform-buffer words its branches and loop bounds
/// test ("inline uniforms"), so every scene with new frame values would compile the primary
/// megakernel again: 40-60 s on lavapipe, once per distinct scene. A read-only storage buffer holds
/// the same bytes (the struct's layout is the same in both address spaces) and is not
/// specialised. `VRT_FRAME_BLOCK=uniform` or `=storage` overrides the choice (tests compare both).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
pub enum FrameBlock {
    #[default]
    UniformBuffer,
    StorageBuffer,
}

impl FrameBlock {
    /// The block for a device: `VRT_FRAME_BLOCK` if set, else a storage buffer on CPU adapters
    /// and a uniform buffer on the others. Always a uniform buffer on the web (wasm32): the
    /// storage choice is for Mesa's lavapipe, and in WebGPU's budget of 8 storage buffers per
    /// stage the path pass has no room for two more (`super::budget`).
    pub fn for_device(device: &wgpu::Device) -> Self {
        if cfg!(target_arch = "wasm32") {
            return Self::UniformBuffer;
        }
        match std::env::var("VRT_FRAME_BLOCK").as_deref() {
            Ok("uniform") => Self::UniformBuffer,
            Ok("storage") => Self::StorageBuffer,
            _ if crate::util::cpu_adapter(device) => Self::StorageBuffer,
            _ => Self::UniformBuffer,
        }
    }
}

/// The WGSL declarations of the scene group, with the frame block bound as `block` says.
pub fn wgsl(block: FrameBlock) -> String {
    let mut s = String::from("// Generated from SCENE_BINDINGS in crates/vrt-gpu/src/scene_gpu/bindings.rs; do not edit.\n");
    for (i, e) in SCENE_BINDINGS.iter().enumerate() {
        let var = match e.kind {
            Uniform => "var<uniform>",
            Frame if block == FrameBlock::UniformBuffer => "var<uniform>",
            Frame => "var<storage, read>",
            Storage => "var<storage, read>",
            StorageRw => "var<storage, read_write>",
            Texture3d | Texture2dArray | Sampler => "var",
        };
        let doc = if e.doc.is_empty() { String::new() } else { format!(" // {}", e.doc) };
        s.push_str(&format!("@group(0) @binding({i}) {var} {}: {};{doc}\n", e.name, e.wgsl_type));
    }
    s.push_str(&super::pack::wgsl());
    s
}

/// The bind-group layout entries of the scene group.
pub fn layout_entries(block: FrameBlock) -> Vec<wgpu::BindGroupLayoutEntry> {
    use crate::util::*;
    SCENE_BINDINGS
        .iter()
        .enumerate()
        .map(|(i, e)| match e.kind {
            Uniform => entry_uniform(i as u32),
            Frame if block == FrameBlock::UniformBuffer => entry_uniform(i as u32),
            Storage | Frame => entry_storage(i as u32, true),
            StorageRw => entry_storage(i as u32, false),
            Texture3d => entry_texture_3d(i as u32),
            Texture2dArray => entry_texture_2d_array(i as u32),
            Sampler => entry_sampler(i as u32),
        })
        .collect()
}

/// The scene group's layout on `device` (its frame block as [`FrameBlock::for_device`] says, as
/// in the shaders [`crate::shader::Shader::load`] builds for it).
pub fn scene_layout(device: &wgpu::Device) -> wgpu::BindGroupLayout {
    device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor { label: Some("vrt scene"), entries: &layout_entries(FrameBlock::for_device(device)) })
}

/// Builds the scene bind group from resources given by name; every binding must be given once.
pub fn bind_group<'a>(
    device: &wgpu::Device,
    layout: &wgpu::BindGroupLayout,
    resources: Vec<(&'static str, wgpu::BindingResource<'a>)>,
) -> Result<wgpu::BindGroup, crate::GpuError> {
    let mut entries = Vec::with_capacity(SCENE_BINDINGS.len());
    for (name, resource) in resources {
        let binding = binding_index(name).ok_or_else(|| crate::GpuError::Other(format!("no scene binding named {name}")))?;
        entries.push(wgpu::BindGroupEntry { binding, resource });
    }
    entries.sort_by_key(|e| e.binding);
    if entries.len() != SCENE_BINDINGS.len() || entries.iter().enumerate().any(|(i, e)| e.binding != i as u32) {
        return Err(crate::GpuError::Other("the scene bind group does not give every binding exactly once".into()));
    }
    Ok(device.create_bind_group(&wgpu::BindGroupDescriptor { label: Some("vrt scene"), layout, entries: &entries }))
}
