//! Macrocell passes (`shaders/macrocells.wgsl`): per-cell texel ranges of each volume (once per
//! upload) and their classification against each instance's transfer function (on every
//! transfer-function change). Own bind group: they write buffers the scene group reads.

use crate::shader::Shader;
use crate::util::*;
use crate::GpuError;

vrt_core::gpu_struct! {
    /// One run of a macrocell pass over one volume (`minmax_main`) or one volume instance
    /// (`classify_main`).
    pub struct MacrocellJob as "MacrocellJob" {
        /// Volume dims in voxels.
        pub dims: [u32; 3],
        /// z offset of the volume in the atlas.
        pub atlas_z: u32,
        /// Macrocell grid dims.
        pub mc_dims: [u32; 3],
        /// First cell of this instance in `cells` (classification).
        pub first_cell: u32,
        /// Texel value to LUT coordinate: `lc = texel * lut_scale + lut_offset`.
        pub lut_scale: f32,
        pub lut_offset: f32,
        /// First entry of the instance's LUT in `luts`.
        pub lut_first: u32,
        /// Entries per LUT.
        pub lut_size: u32,
        /// Macrocell edge in voxels.
        pub macrocell_size: u32,
        /// First cell of this volume in `minmax`.
        pub first_minmax: u32,
        /// Isosurface levels in `iso_levels`.
        pub iso_count: u32,
        pub pad: u32,
        /// Isosurface levels in texel units (the first `iso_count`): a cell whose range holds
        /// one is classified dense, so it is never skipped and is marched at the base step.
        pub iso_levels: [[f32; 4]; 2],
    }
}

pub struct MacrocellPass {
    layout: wgpu::BindGroupLayout,
    minmax: wgpu::ComputePipeline,
    classify: wgpu::ComputePipeline,
    workgroup: u32,
}

impl MacrocellPass {
    pub fn new(device: &wgpu::Device) -> Result<Self, GpuError> {
        let shader = Shader::load(device, "macrocells.wgsl")?;
        let layout = device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
            label: Some("macrocells"),
            entries: &[entry_texture_3d(0), entry_storage(1, false), entry_storage(2, true), entry_storage(3, false), entry_uniform(4)],
        });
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
        Ok(Self { minmax: mk("minmax_main"), classify: mk("classify_main"), workgroup: shader.workgroup_size("minmax_main")[0], layout })
    }

    /// Runs one job (`classify == false`: texel ranges; `true`: per-cell largest extinction, 0 = empty) and submits it.
    #[allow(clippy::too_many_arguments)]
    pub fn run(
        &self,
        device: &wgpu::Device,
        queue: &wgpu::Queue,
        atlas: &wgpu::TextureView,
        minmax: &wgpu::Buffer,
        luts: &wgpu::Buffer,
        cells: &wgpu::Buffer,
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
                wgpu::BindGroupEntry { binding: 2, resource: luts.as_entire_binding() },
                wgpu::BindGroupEntry { binding: 3, resource: cells.as_entire_binding() },
                wgpu::BindGroupEntry { binding: 4, resource: uniform.as_entire_binding() },
            ],
        });
        let count = job.mc_dims[0] * job.mc_dims[1] * job.mc_dims[2];
        let mut enc = device.create_command_encoder(&wgpu::CommandEncoderDescriptor { label: Some("macrocells") });
        {
            let mut pass = enc.begin_compute_pass(&Default::default());
            pass.set_pipeline(if classify { &self.classify } else { &self.minmax });
            pass.set_bind_group(0, &bg, &[]);
            // 2D dispatch past 65535 workgroups; the shader folds gid.y back in (64 x 65535).
            let groups = count.div_ceil(self.workgroup);
            pass.dispatch_workgroups(groups.min(65535), groups.div_ceil(65535), 1);
        }
        queue.submit([enc.finish()]);
    }
}
