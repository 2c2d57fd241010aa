//! Macrocell passes (`shaders/macrocells.wgsl`): per-cell texel ranges of each volume (once per
//! upload) and their classification against each instance's transfer function (on every
//! transfer-function change), followed by the distance to the nearest occupied cell in every
//! empty cell (`shaders/macrocell_distance.wgsl`, for the distance walk). Own bind groups: they
//! write buffers the scene group reads.

pub use crate::jobs::MacrocellJob;
use crate::scene_gpu::pack::Slot;
use crate::shader::Shader;
use crate::util::*;
use crate::GpuError;

pub struct MacrocellPass {
    layout: wgpu::BindGroupLayout,
    minmax: wgpu::ComputePipeline,
    classify: wgpu::ComputePipeline,
    workgroup: u32,
    distance_layout: wgpu::BindGroupLayout,
    /// The x, y and z passes of the distance transform.
    distance: [wgpu::ComputePipeline; 3],
    distance_workgroup: u32,
}

/// Workgroups of a 1D job of `count` invocations, folded past 65535 into y (the shaders unfold
/// `gid.x + gid.y * 65535 * 64`).
fn groups_2d(count: u32, workgroup: u32) -> (u32, u32) {
    let groups = count.div_ceil(workgroup);
    (groups.min(65535), groups.div_ceil(65535))
}

/// The atlas, the ranges, the LUTs and the cells (parts of the packed scene tables, so bound
/// writable both: one buffer may not be read-only and writable in one dispatch), the job.
/// The macrocell passes' bindings (the binding budget: `scene_gpu::budget`).
pub const BINDINGS: crate::scene_gpu::budget::PipelineBindings = crate::scene_gpu::budget::p("macrocells", "macrocells.wgsl", |_| vec![layout_entries()]);
pub const DISTANCE_BINDINGS: crate::scene_gpu::budget::PipelineBindings =
    crate::scene_gpu::budget::p("macrocell distance", "macrocell_distance.wgsl", |_| vec![distance_layout_entries()]);

pub fn layout_entries() -> Vec<wgpu::BindGroupLayoutEntry> {
    vec![entry_texture_3d(0), entry_storage(1, false), entry_storage(2, false), entry_storage(3, false), entry_uniform(4)]
}

/// The distance transform: the cells, its scratch, the job.
pub fn distance_layout_entries() -> Vec<wgpu::BindGroupLayoutEntry> {
    vec![entry_storage(0, false), entry_storage(1, false), entry_uniform(2)]
}

impl MacrocellPass {
    pub fn new(device: &wgpu::Device) -> Result<Self, GpuError> {
        let shader = Shader::load(device, "macrocells.wgsl")?;
        crate::scene_gpu::budget::check(device, &BINDINGS)?;
        crate::scene_gpu::budget::check(device, &DISTANCE_BINDINGS)?;
        let layout = device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor { label: Some("macrocells"), entries: &layout_entries() });
        let pl = device.create_pipeline_layout(&wgpu::PipelineLayoutDescriptor {
            label: Some("macrocells"),
            bind_group_layouts: &[Some(&layout)],
            immediate_size: 0,
        });
        let mk = |entry: &str| {
            device.create_compute_pipeline(&wgpu::ComputePipelineDescriptor {
                label: Some(entry),
                layout: Some(&pl),
                module: &shader.module,
                entry_point: Some(entry),
                compilation_options: Default::default(),
                cache: None,
            })
        };
        let dshader = Shader::load(device, "macrocell_distance.wgsl")?;
        let distance_layout =
            device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor { label: Some("macrocell distance"), entries: &distance_layout_entries() });
        let dpl = device.create_pipeline_layout(&wgpu::PipelineLayoutDescriptor {
            label: Some("macrocell distance"),
            bind_group_layouts: &[Some(&distance_layout)],
            immediate_size: 0,
        });
        let dmk = |entry: &str| {
            device.create_compute_pipeline(&wgpu::ComputePipelineDescriptor {
                label: Some(entry),
                layout: Some(&dpl),
                module: &dshader.module,
                entry_point: Some(entry),
                compilation_options: Default::default(),
                cache: None,
            })
        };
        Ok(Self {
            minmax: mk("minmax_main"),
            classify: mk("classify_main"),
            workgroup: shader.workgroup_size("minmax_main")[0],
            layout,
            distance: [dmk("distance_x"), dmk("distance_y"), dmk("distance_z")],
            distance_workgroup: dshader.workgroup_size("distance_x")[0],
            distance_layout,
        })
    }

    /// Runs one job and submits it. `classify == false`: texel ranges. `true`: per cell the
    /// largest extinction (> 0: occupied), then in every empty cell its Chebyshev distance d to
    /// the nearest occupied cell as -d (capped at `MACROCELL_DISTANCE_CAP`), so wherever the
    /// classification is redone (prepare, transfer-function and level edits) so is the distance.
    #[allow(clippy::too_many_arguments)]
    pub fn run(
        &self,
        device: &wgpu::Device,
        queue: &wgpu::Queue,
        atlas: &wgpu::TextureView,
        minmax: &wgpu::Buffer,
        luts: &Slot,
        cells: &Slot,
        job: &MacrocellJob,
        classify: bool,
    ) {
        let uniform = device.create_buffer(&wgpu::BufferDescriptor {
            label: Some("macrocell job"),
            size: std::mem::size_of::<MacrocellJob>() as u64,
            usage: wgpu::BufferUsages::UNIFORM | wgpu::BufferUsages::COPY_DST,
            mapped_at_creation: false,
        });
        queue.write_buffer(&uniform, 0, bytemuck::bytes_of(job));
        let bg = device.create_bind_group(&wgpu::BindGroupDescriptor {
            label: Some("macrocells"),
            layout: &self.layout,
            entries: &[
                wgpu::BindGroupEntry { binding: 0, resource: wgpu::BindingResource::TextureView(atlas) },
                wgpu::BindGroupEntry { binding: 1, resource: minmax.as_entire_binding() },
                wgpu::BindGroupEntry { binding: 2, resource: luts.binding() },
                wgpu::BindGroupEntry { binding: 3, resource: cells.binding() },
                wgpu::BindGroupEntry { binding: 4, resource: uniform.as_entire_binding() },
            ],
        });
        let count = job.mc_dims[0] * job.mc_dims[1] * job.mc_dims[2];
        let mut enc = device.create_command_encoder(&wgpu::CommandEncoderDescriptor { label: Some("macrocells") });
        {
            let mut pass = enc.begin_compute_pass(&Default::default());
            pass.set_pipeline(if classify { &self.classify } else { &self.minmax });
            pass.set_bind_group(0, &bg, &[]);
            let (gx, gy) = groups_2d(count, self.workgroup);
            pass.dispatch_workgroups(gx, gy, 1);
        }
        if classify {
            self.encode_distance(device, &mut enc, cells, &uniform, count);
        }
        queue.submit([enc.finish()]);
    }

    /// The three passes of the distance transform over the job's cells (after classification,
    /// in the same encoder; each pass sees the previous one's writes).
    fn encode_distance(&self, device: &wgpu::Device, enc: &mut wgpu::CommandEncoder, cells: &Slot, job: &wgpu::Buffer, count: u32) {
        let scratch = device.create_buffer(&wgpu::BufferDescriptor {
            label: Some("macrocell distance scratch"),
            size: (2 * count.max(1) as u64) * 4,
            usage: wgpu::BufferUsages::STORAGE,
            mapped_at_creation: false,
        });
        let bg = device.create_bind_group(&wgpu::BindGroupDescriptor {
            label: Some("macrocell distance"),
            layout: &self.distance_layout,
            entries: &[
                wgpu::BindGroupEntry { binding: 0, resource: cells.binding() },
                wgpu::BindGroupEntry { binding: 1, resource: scratch.as_entire_binding() },
                wgpu::BindGroupEntry { binding: 2, resource: job.as_entire_binding() },
            ],
        });
        let (gx, gy) = groups_2d(count, self.distance_workgroup);
        for pipeline in &self.distance {
            // One compute pass per axis: wgpu orders passes that write and read the same buffer.
            let mut pass = enc.begin_compute_pass(&wgpu::ComputePassDescriptor { label: Some("macrocell distance"), timestamp_writes: None });
            pass.set_pipeline(pipeline);
            pass.set_bind_group(0, &bg, &[]);
            pass.dispatch_workgroups(gx, gy, 1);
        }
    }
}
