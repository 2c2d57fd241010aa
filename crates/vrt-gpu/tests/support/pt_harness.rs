//! The harness of tests/pt_sampling_gpu.rs: runs an entry of shaders/pt_sampling_test.wgsl over
//! rows of vec4 inputs (with an environment at @group(2) and light records), returns the
//! output rows; sample statistics; a small deterministic RNG; the exact irradiance of a
//! rectangle.

use std::sync::OnceLock;

use glam::{DVec3, Vec3};
use vrt_core::environment::EnvironmentLight;
use vrt_gpu::layout::GpuLight;
use vrt_gpu::passes::environment::EnvironmentGpu;
use vrt_gpu::shader::Shader;
use vrt_gpu::util::{entry_storage, read_buffer, storage_buffer};
use vrt_gpu::GpuContext;

/// Standard errors a Monte Carlo mean may lie from its expectation (5: a correct estimator
/// fails one check in about 1.7 million).
pub const Z: f64 = 5.0;

pub struct Harness {
    pub ctx: GpuContext,
    shader: Shader,
    layout: wgpu::BindGroupLayout,
    env_layout: wgpu::BindGroupLayout,
    pipelines: std::sync::Mutex<Vec<(String, std::sync::Arc<wgpu::ComputePipeline>)>>,
}

impl Harness {
    pub fn get() -> &'static Harness {
        static H: OnceLock<Harness> = OnceLock::new();
        H.get_or_init(|| {
            let ctx = GpuContext::new(None).expect("a GPU adapter (lavapipe in CI)");
            let shader = Shader::load(&ctx.device, "pt_sampling_test.wgsl").unwrap_or_else(|e| panic!("{e}"));
            let layout = ctx.device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
                label: Some("pt test"),
                entries: &[entry_storage(0, true), entry_storage(1, false), entry_storage(2, true)],
            });
            let env_layout = EnvironmentGpu::layout(&ctx.device);
            Harness { ctx, shader, layout, env_layout, pipelines: Default::default() }
        })
    }

    fn pipeline(&self, entry: &str) -> std::sync::Arc<wgpu::ComputePipeline> {
        let mut p = self.pipelines.lock().unwrap();
        if let Some((_, pl)) = p.iter().find(|(e, _)| e == entry) {
            return pl.clone();
        }
        let device = &self.ctx.device;
        let empty = device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor { label: Some("empty"), entries: &[] });
        let pl = device.create_pipeline_layout(&wgpu::PipelineLayoutDescriptor {
            label: Some(entry),
            bind_group_layouts: &[Some(&self.layout), Some(&empty), Some(&self.env_layout)],
            immediate_size: 0,
        });
        let pipeline = std::sync::Arc::new(device.create_compute_pipeline(&wgpu::ComputePipelineDescriptor {
            label: Some(entry),
            layout: Some(&pl),
            module: &self.shader.module,
            entry_point: Some(entry),
            compilation_options: Default::default(),
            cache: None,
        }));
        p.push((entry.to_string(), pipeline.clone()));
        pipeline
    }

    /// Runs `entry` once per invocation's input rows (6 for `bsdf_main`, 2 for the others, as
    /// the entries read them) with `env` at @group(2) and `lights` as the light records;
    /// returns `out_rows` rows per invocation.
    pub fn run(&self, entry: &str, input: &[[f32; 4]], out_rows: usize, env: Option<&EnvironmentLight>, lights: &[GpuLight]) -> Vec<[f32; 4]> {
        let in_rows = match entry {
            "bsdf_main" => 6,
            _ => 2,
        };
        let count = input.len() / in_rows;
        let (device, queue) = (&self.ctx.device, &self.ctx.queue);
        let env = EnvironmentGpu::from_light(device, queue, &self.env_layout, env).unwrap();
        let inp = storage_buffer(device, "pt test in", input);
        let out_size = (count * out_rows * 16) as u64;
        let out = device.create_buffer(&wgpu::BufferDescriptor {
            label: Some("pt test out"),
            size: out_size,
            usage: wgpu::BufferUsages::STORAGE | wgpu::BufferUsages::COPY_SRC,
            mapped_at_creation: false,
        });
        let lights_buf = storage_buffer(device, "pt test lights", lights);
        let bg = device.create_bind_group(&wgpu::BindGroupDescriptor {
            label: Some("pt test"),
            layout: &self.layout,
            entries: &[
                wgpu::BindGroupEntry { binding: 0, resource: inp.as_entire_binding() },
                wgpu::BindGroupEntry { binding: 1, resource: out.as_entire_binding() },
                wgpu::BindGroupEntry { binding: 2, resource: lights_buf.as_entire_binding() },
            ],
        });
        let empty_layout = device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor { label: Some("empty"), entries: &[] });
        let empty = device.create_bind_group(&wgpu::BindGroupDescriptor { label: Some("empty"), layout: &empty_layout, entries: &[] });
        let pipeline = self.pipeline(entry);
        let mut enc = device.create_command_encoder(&Default::default());
        {
            let mut pass = enc.begin_compute_pass(&wgpu::ComputePassDescriptor { label: Some(entry), timestamp_writes: None });
            pass.set_pipeline(&pipeline);
            pass.set_bind_group(0, &bg, &[]);
            pass.set_bind_group(1, &empty, &[]);
            pass.set_bind_group(2, &env.bind_group, &[]);
            let wg = self.shader.workgroup_size(entry)[0] as usize;
            pass.dispatch_workgroups(count.div_ceil(wg) as u32, 1, 1);
        }
        queue.submit([enc.finish()]);
        let bytes = read_buffer(device, queue, &out, out_size).unwrap();
        bytemuck::cast_slice(&bytes).to_vec()
    }
}

/// The GPU record of a light, as the renderer packs it.
pub fn light_record(l: &vrt_core::Light) -> GpuLight {
    vrt_gpu::plan::luts::light_gpu(l)
}

/// xorshift32: deterministic uniforms in [0, 1).
pub struct Rng(pub u32);

impl Rng {
    pub fn f(&mut self) -> f32 {
        self.0 ^= self.0 << 13;
        self.0 ^= self.0 >> 17;
        self.0 ^= self.0 << 5;
        (self.0 >> 8) as f32 / 16_777_216.0
    }

    /// A uniform direction on the unit sphere.
    pub fn sphere(&mut self) -> Vec3 {
        let z = 1.0 - 2.0 * self.f();
        let r = (1.0 - z * z).max(0.0).sqrt();
        let phi = 2.0 * std::f32::consts::PI * self.f();
        Vec3::new(r * phi.cos(), r * phi.sin(), z)
    }
}

/// Running mean and standard error per channel (f64).
pub struct Stats {
    n: usize,
    sum: Vec<f64>,
    sum2: Vec<f64>,
}

impl Stats {
    pub fn scalar() -> Self {
        Self { n: 0, sum: vec![0.0], sum2: vec![0.0] }
    }
    pub fn rgb() -> Self {
        Self { n: 0, sum: vec![0.0; 3], sum2: vec![0.0; 3] }
    }
    pub fn add(&mut self, x: f64) {
        self.n += 1;
        self.sum[0] += x;
        self.sum2[0] += x * x;
    }
    pub fn add3(&mut self, x: [f32; 3]) {
        self.n += 1;
        for (c, v) in x.iter().enumerate() {
            self.sum[c] += *v as f64;
            self.sum2[c] += (*v as f64).powi(2);
        }
    }
    pub fn mean(&self, c: usize) -> f64 {
        self.sum[c] / self.n as f64
    }
    /// Standard error of the mean.
    pub fn se(&self, c: usize) -> f64 {
        let m = self.mean(c);
        ((self.sum2[c] / self.n as f64 - m * m).max(0.0) / (self.n as f64 - 1.0)).sqrt()
    }
    pub fn show(&self) -> String {
        self.show_offset(0.0)
    }
    pub fn show_offset(&self, off: f64) -> String {
        let v: Vec<String> = (0..self.sum.len()).map(|c| format!("{:.4}+-{:.4}", self.mean(c) + off, self.se(c))).collect();
        format!("({})", v.join(" "))
    }
}

/// The projected (cosine-weighted) solid angle of the parallelogram with corners `corner`,
/// `corner + u`, `corner + u + v`, `corner + v` seen from p with normal n, wholly above p's
/// horizon, by Lambert's formula: half the sum over the edges of theta_i (n . gamma_i),
/// gamma_i the unit normal of the plane through p and the edge. A surface of radiance L gives
/// irradiance E = L * this. In f64.
pub fn cos_weighted_rect_irradiance(p: Vec3, n: Vec3, corner: Vec3, u: Vec3, v: Vec3) -> f64 {
    let (p, n) = (p.as_dvec3(), n.as_dvec3());
    let c = corner.as_dvec3();
    let (u, v) = (u.as_dvec3(), v.as_dvec3());
    let verts = [c, c + u, c + u + v, c + v];
    let r: Vec<DVec3> = verts.iter().map(|q| (*q - p).normalize()).collect();
    let mut sum = 0.0;
    for i in 0..4 {
        let (a, b) = (r[i], r[(i + 1) % 4]);
        let theta = a.dot(b).clamp(-1.0, 1.0).acos();
        sum += theta * a.cross(b).normalize().dot(n);
    }
    (0.5 * sum).abs()
}
