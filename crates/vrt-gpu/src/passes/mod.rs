//! One module per GPU pass: its bind-group layout, pipeline and dispatch.
pub mod ao_volume;
pub mod budget_list;
pub mod ceiling;
pub mod denoise;
pub mod environment;
pub mod figure;
pub mod gaussian_density;
pub mod light_volume;
pub mod macrocells;
pub mod path_trace;
pub mod path_trace_buffers;
pub mod path_trace_render;
pub mod preintegration;
pub mod primary;
pub mod trivial;

use crate::shader::ShaderIr;
use crate::util::*;
use crate::GpuError;

/// A pass that writes one volume instance's precomputed grid (the AO volume, the light atlas):
/// a compute pipeline over the scene group and a pass group of (row-padded storage output, job
/// uniform); each job's output is copied into a slot of a 3D atlas texture. The pipeline is made
/// at the first job: most scenes never need some of the grids, and on a driver that compiles
/// when the pipeline is made (Mesa's NIR behind lavapipe) each costs time at every start.
pub(crate) struct GridPass {
    label: &'static str,
    layout: wgpu::BindGroupLayout,
    pipeline_layout: wgpu::PipelineLayout,
    shader: ShaderIr,
    constants: Vec<(&'static str, f64)>,
    pipeline: std::sync::OnceLock<wgpu::ComputePipeline>,
    workgroup: u32,
}

/// Where a job's output goes: `dims` texels at slice `z_offset` of `texture`, rows of
/// `pitch_bytes` (a multiple of 256) in the output buffer.
pub(crate) struct GridCopy<'a> {
    pub texture: &'a wgpu::Texture,
    pub dims: [u32; 3],
    pub z_offset: u32,
    pub pitch_bytes: u32,
}

/// The grid passes' bindings (the binding budget: `scene_gpu::budget`), by `GridPass::new`'s label.
pub const GRID_PIPELINES: [crate::scene_gpu::budget::PipelineBindings; 3] = [
    crate::scene_gpu::budget::p("ao volume", "ao_volume.wgsl", grid_groups),
    crate::scene_gpu::budget::p("light volume", "light_volume.wgsl", grid_groups),
    crate::scene_gpu::budget::p("pre-integration table", "preint_table.wgsl", grid_groups),
];

fn grid_groups(b: crate::scene_gpu::bindings::FrameBlock) -> Vec<Vec<wgpu::BindGroupLayoutEntry>> {
    vec![crate::scene_gpu::bindings::layout_entries(b), grid_entries()]
}

/// A grid pass's `@group(1)`: its output and its job.
pub fn grid_entries() -> Vec<wgpu::BindGroupLayoutEntry> {
    vec![entry_storage(0, false), entry_uniform(1)]
}

impl GridPass {
    /// The pass of entry file `file`, its pipeline with these override `constants`.
    pub fn new(
        device: &wgpu::Device,
        scene_layout: &wgpu::BindGroupLayout,
        file: &str,
        label: &'static str,
        constants: &[(&'static str, f64)],
    ) -> Result<Self, GpuError> {
        let shader = ShaderIr::load(device, file)?;
        let bindings = GRID_PIPELINES.iter().find(|p| p.name == label).ok_or_else(|| GpuError::Other(format!("grid pass {label} is not in GRID_PIPELINES")))?;
        crate::scene_gpu::budget::check(device, bindings)?;
        let layout = device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor { label: Some(label), entries: &grid_entries() });
        let pl = device.create_pipeline_layout(&wgpu::PipelineLayoutDescriptor {
            label: Some(label),
            bind_group_layouts: &[Some(scene_layout), Some(&layout)],
            immediate_size: 0,
        });
        let workgroup = shader.workgroup_size("main")[0];
        Ok(Self { label, layout, pipeline_layout: pl, shader, constants: constants.to_vec(), pipeline: std::sync::OnceLock::new(), workgroup })
    }

    /// The pipeline, made (from the module pruned for its constants) on first use.
    fn pipeline(&self, device: &wgpu::Device) -> &wgpu::ComputePipeline {
        self.pipeline.get_or_init(|| {
            device.create_compute_pipeline(&wgpu::ComputePipelineDescriptor {
                label: Some(self.label),
                layout: Some(&self.pipeline_layout),
                module: &self.shader.module(device, self.label, &self.constants),
                entry_point: Some("main"),
                compilation_options: wgpu::PipelineCompilationOptions { constants: &self.constants, ..Default::default() },
                cache: None,
            })
        })
    }

    /// Encodes one job: `threads` invocations (flattened over x and y by 65535 groups) with
    /// `scene_group` and the job uniform `job`, then the copy of its output into the atlas.
    #[allow(clippy::too_many_arguments)]
    pub fn encode_job(
        &self,
        device: &wgpu::Device,
        queue: &wgpu::Queue,
        enc: &mut wgpu::CommandEncoder,
        scene_group: &wgpu::BindGroup,
        job: &[u8],
        threads: u32,
        copy: GridCopy<'_>,
    ) {
        let [nx, ny, nz] = copy.dims;
        let out = device.create_buffer(&wgpu::BufferDescriptor {
            label: Some(self.label),
            size: copy.pitch_bytes as u64 * ny as u64 * nz as u64,
            usage: wgpu::BufferUsages::STORAGE | wgpu::BufferUsages::COPY_SRC,
            mapped_at_creation: false,
        });
        let uniform = device.create_buffer(&wgpu::BufferDescriptor {
            label: Some(self.label),
            size: job.len() as u64,
            usage: wgpu::BufferUsages::UNIFORM | wgpu::BufferUsages::COPY_DST,
            mapped_at_creation: false,
        });
        queue.write_buffer(&uniform, 0, job);
        let bg = device.create_bind_group(&wgpu::BindGroupDescriptor {
            label: Some(self.label),
            layout: &self.layout,
            entries: &[
                wgpu::BindGroupEntry { binding: 0, resource: out.as_entire_binding() },
                wgpu::BindGroupEntry { binding: 1, resource: uniform.as_entire_binding() },
            ],
        });
        {
            let mut pass = enc.begin_compute_pass(&wgpu::ComputePassDescriptor { label: Some(self.label), timestamp_writes: None });
            pass.set_pipeline(self.pipeline(device));
            pass.set_bind_group(0, scene_group, &[]);
            pass.set_bind_group(1, &bg, &[]);
            let groups = threads.div_ceil(self.workgroup);
            pass.dispatch_workgroups(groups.min(65535), groups.div_ceil(65535), 1);
        }
        enc.copy_buffer_to_texture(
            wgpu::TexelCopyBufferInfo {
                buffer: &out,
                layout: wgpu::TexelCopyBufferLayout { offset: 0, bytes_per_row: Some(copy.pitch_bytes), rows_per_image: Some(ny) },
            },
            wgpu::TexelCopyTextureInfo {
                texture: copy.texture,
                mip_level: 0,
                origin: wgpu::Origin3d { x: 0, y: 0, z: copy.z_offset },
                aspect: wgpu::TextureAspect::All,
            },
            wgpu::Extent3d { width: nx, height: ny, depth_or_array_layers: nz },
        );
    }
}
