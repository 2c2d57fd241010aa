//! Gaussian molecular surface density on the GPU (`shaders/gaussian_density.wgsl`): the same grid
//! as the CPU reference (`vrt_core::molecule::surface::DensityGrid::fill_cpu`), one invocation per
//! voxel, so the surface path (derived geometry, then the exact isosurface) takes it unchanged.
//!
//! The atoms are binned on the CPU into a coarse grid of cells of half the largest cutoff
//! distance (a counting sort, x fastest), so a voxel visits the atoms of the 4-5 cells per axis
//! within reach: about 15.6 reach^3 of space for the 4.2 reach^3 sphere that counts, against 27
//! reach^3 with cells of a whole reach. Each (y, z) row of cells is one contiguous run of the
//! sorted atoms. The grid is computed in z slabs that fit the device's storage-binding limit and
//! read back slab by slab.

use std::sync::{Arc, Mutex};

use glam::UVec3;
use vrt_core::molecule::surface::{cutoff_tail, density_grid, DensityGrid, DensityProvider, SurfaceParams, CUTOFF_SIGMAS};
use vrt_core::molecule::{Molecule, Selection};
use vrt_core::Volume;

use crate::gpu_error::ErrorScope;
use crate::shader::Shader;
use crate::util::*;
use crate::GpuError;

vrt_core::gpu_struct! {
    /// One slab of a density grid (`DensityJob` in shaders/gaussian_density.wgsl).
    pub struct DensityJob as "DensityJob" {
        /// World position of voxel (0, 0, 0).
        pub lo: [f32; 3],
        /// Voxel spacing (Å).
        pub spacing: f32,
        /// Grid size in voxels.
        pub dims: [u32; 3],
        /// First z slice of this slab.
        pub z_first: u32,
        /// Cell grid size.
        pub cell_dims: [u32; 3],
        /// Voxels of this slab (whole z slices).
        pub slab_voxels: u32,
        /// Cell edge (Å).
        pub cell_size: f32,
        /// Largest cutoff distance of any atom (Å).
        pub reach: f32,
        /// Smallest exponent summed: -CUTOFF_SIGMAS^2 / 2.
        pub min_exponent: f32,
        /// Each Gaussian's value at its cutoff (subtracted from every contribution).
        pub tail: f32,
    }
}

/// The atoms of a grid sorted by cell: `atoms[cell_start[c]..cell_start[c + 1]]` are those of
/// cell `c` (x fastest), each as (centre, -1 / (2 sigma^2)).
#[derive(Clone, Debug)]
pub struct DensityBins {
    pub atoms: Vec<[f32; 4]>,
    pub cell_start: Vec<u32>,
    /// Per cell: 1 where a cell within two cells of it (the reach of any of its voxels) holds an
    /// atom, else 0: the voxels of a 0 cell are 0 without a look at the atoms (most of a
    /// molecule's box: 5.4 atoms visited per voxel on average for 5 x 4UPY at 1 Å).
    pub near: Vec<u32>,
    pub cell_dims: UVec3,
    pub cell_size: f32,
}

impl DensityBins {
    pub fn new(grid: &DensityGrid) -> Self {
        // Just over half the reach, so a voxel's cells within reach are at most two cells from
        // its own along each axis despite rounding (what `near` is dilated by).
        let cell_size = (0.5005 * grid.reach).max(grid.spacing);
        let extent = (grid.dims - 1).as_vec3() * grid.spacing;
        let cell_dims = (extent / cell_size).floor().as_uvec3() + 1;
        let top = cell_dims - 1;
        let cell_of = |c: glam::Vec3| {
            let k = ((c - grid.lo) / cell_size).floor().max(glam::Vec3::ZERO).as_uvec3().min(top);
            (k.z * cell_dims.y + k.y) * cell_dims.x + k.x
        };
        let n = (cell_dims.x * cell_dims.y * cell_dims.z) as usize;
        let mut cell_start = vec![0u32; n + 1];
        let cells: Vec<u32> = grid.atoms.iter().map(|(c, _)| cell_of(*c)).collect();
        for &c in &cells {
            cell_start[c as usize + 1] += 1;
        }
        for i in 0..n {
            cell_start[i + 1] += cell_start[i];
        }
        let mut next = cell_start.clone();
        let mut atoms = vec![[0.0f32; 4]; grid.atoms.len()];
        for (&(c, sigma), &cell) in grid.atoms.iter().zip(&cells) {
            // The CPU reference's exponent factor, computed the same way.
            atoms[next[cell as usize] as usize] = [c.x, c.y, c.z, -0.5 / (sigma * sigma)];
            next[cell as usize] += 1;
        }
        // Occupancy dilated by two cells along each axis in turn (separable).
        let mut near: Vec<u32> = (0..n).map(|c| (cell_start[c + 1] > cell_start[c]) as u32).collect();
        let d = [cell_dims.x as usize, cell_dims.y as usize, cell_dims.z as usize];
        let stride = [1, d[0], d[0] * d[1]];
        for axis in 0..3 {
            let src = near.clone();
            for (c, v) in near.iter_mut().enumerate() {
                let i = (c / stride[axis]) % d[axis];
                let (a, b) = (i.saturating_sub(2), (i + 2).min(d[axis] - 1));
                *v = (a..=b).any(|j| src[c - i * stride[axis] + j * stride[axis]] != 0) as u32;
            }
        }
        DensityBins { atoms, cell_start, near, cell_dims, cell_size }
    }

    /// Atoms the GPU pass reads over the whole grid (its work, independent of the adapter): for
    /// every voxel, the atoms of the cells within reach, as the shader walks them.
    pub fn atoms_visited(&self, grid: &DensityGrid) -> u64 {
        let top = (self.cell_dims - 1).as_vec3();
        let range = |x: f32, lo: f32, top: f32| {
            let a = ((x - grid.reach - lo) / self.cell_size).floor().clamp(0.0, top) as u32;
            let b = ((x + grid.reach - lo) / self.cell_size).floor().clamp(0.0, top) as u32;
            (a, b)
        };
        let mut total = 0u64;
        let home = |x: f32, lo: f32, top: f32| ((x - lo) / self.cell_size).floor().clamp(0.0, top) as u32;
        for k in 0..grid.dims.z {
            let z = grid.lo.z + k as f32 * grid.spacing;
            let (z0, z1) = range(z, grid.lo.z, top.z);
            for j in 0..grid.dims.y {
                let y = grid.lo.y + j as f32 * grid.spacing;
                let (y0, y1) = range(y, grid.lo.y, top.y);
                for i in 0..grid.dims.x {
                    let x = grid.lo.x + i as f32 * grid.spacing;
                    let c = (home(z, grid.lo.z, top.z) * self.cell_dims.y + home(y, grid.lo.y, top.y)) * self.cell_dims.x + home(x, grid.lo.x, top.x);
                    if self.near[c as usize] == 0 {
                        continue;
                    }
                    let (x0, x1) = range(x, grid.lo.x, top.x);
                    for cz in z0..=z1 {
                        for cy in y0..=y1 {
                            let row = ((cz * self.cell_dims.y + cy) * self.cell_dims.x) as usize;
                            total += (self.cell_start[row + x1 as usize + 1] - self.cell_start[row + x0 as usize]) as u64;
                        }
                    }
                }
            }
        }
        total
    }
}

/// The compute pipeline and its bind-group layout.
struct DensityPass {
    layout: wgpu::BindGroupLayout,
    pipeline: wgpu::ComputePipeline,
    workgroup: u32,
}

/// The splats' inputs, the output grid, the job.
/// This pass's bindings (the binding budget: `scene_gpu::budget`).
pub const BINDINGS: crate::scene_gpu::budget::PipelineBindings =
    crate::scene_gpu::budget::p("gaussian density", "gaussian_density.wgsl", |_| vec![layout_entries()]);

pub fn layout_entries() -> Vec<wgpu::BindGroupLayoutEntry> {
    vec![entry_storage(0, true), entry_storage(1, true), entry_storage(2, false), entry_uniform(3), entry_storage(4, true)]
}

impl DensityPass {
    fn new(device: &wgpu::Device) -> Result<Self, GpuError> {
        let shader = Shader::load(device, "gaussian_density.wgsl")?;
        crate::scene_gpu::budget::check(device, &BINDINGS)?;
        let layout = device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor { label: Some("gaussian density"), entries: &layout_entries() });
        let pl = device.create_pipeline_layout(&wgpu::PipelineLayoutDescriptor {
            label: Some("gaussian density"),
            bind_group_layouts: &[Some(&layout)],
            immediate_size: 0,
        });
        let pipeline = device.create_compute_pipeline(&wgpu::ComputePipelineDescriptor {
            label: Some("gaussian density"),
            layout: Some(&pl),
            module: &shader.module,
            entry_point: Some("main"),
            compilation_options: Default::default(),
            cache: None,
        });
        Ok(Self { layout, pipeline, workgroup: shader.workgroup_size("main")[0] })
    }
}

/// Largest slab the pass writes at once: large enough that a dispatch is long, small enough that
/// the read-back's staging copy stays small.
pub const SLAB_BYTES: u64 = 64 << 20;

/// z slices per slab (of at most `slab_bytes`) for a grid on a device with these limits, or why
/// the grid cannot be computed there (checked before anything is allocated).
pub fn slab_slices(grid: &DensityGrid, bins: &DensityBins, limits: &wgpu::Limits, slab_bytes: u64) -> Result<u32, GpuError> {
    let binding = limits.max_storage_buffer_binding_size.min(limits.max_buffer_size);
    let mib = |b: u64| b as f64 / (1 << 20) as f64;
    let atom_bytes = bins.atoms.len() as u64 * 16;
    let cell_bytes = bins.cell_start.len() as u64 * 4; // `near` is one entry shorter
    for (what, bytes) in [("atoms", atom_bytes), ("cells", cell_bytes)] {
        if bytes > binding {
            return Err(GpuError::Limits(format!(
                "the surface of molecule {} needs {:.1} MiB of {what} ({} atoms, {} cells), more than this GPU's {:.1} MiB storage binding; surface fewer atoms (a selection, per chain) or compute it on the CPU",
                grid.name,
                mib(bytes),
                bins.atoms.len(),
                bins.cell_start.len() - 1,
                mib(binding)
            )));
        }
    }
    let slice_bytes = grid.dims.x as u64 * grid.dims.y as u64 * 4;
    let slices = (binding.min(slab_bytes) / slice_bytes).min(grid.dims.z as u64) as u32;
    if slices == 0 {
        return Err(GpuError::Limits(format!(
            "the surface grid of molecule {} ({}x{}x{}) has z slices of {:.1} MiB, more than this GPU's {:.1} MiB storage binding; use a coarser spacing or compute it on the CPU",
            grid.name,
            grid.dims.x,
            grid.dims.y,
            grid.dims.z,
            mib(slice_bytes),
            mib(binding)
        )));
    }
    Ok(slices)
}

/// Density grids computed on one device: a [`DensityProvider`] for derived geometry
/// (`vrt_core::molecule::derived::DerivedGeometry::density`). The pipeline is built at the
/// first grid and kept.
pub struct GpuDensity {
    /// Largest slab written at once ([`SLAB_BYTES`]; smaller in tests, to run several).
    pub slab_bytes: u64,
    device: wgpu::Device,
    queue: wgpu::Queue,
    pass: Mutex<Option<Arc<DensityPass>>>,
}

impl GpuDensity {
    pub fn new(device: &wgpu::Device, queue: &wgpu::Queue) -> Self {
        Self { slab_bytes: SLAB_BYTES, device: device.clone(), queue: queue.clone(), pass: Mutex::new(None) }
    }

    /// The provider, shared (what `DerivedGeometry::density` takes).
    pub fn shared(device: &wgpu::Device, queue: &wgpu::Queue) -> Arc<dyn DensityProvider> {
        Arc::new(Self::new(device, queue))
    }

    fn pass(&self) -> Result<Arc<DensityPass>, GpuError> {
        let mut p = self.pass.lock().map_err(|_| GpuError::Other("the density pipeline's lock is poisoned".into()))?;
        if let Some(p) = &*p {
            return Ok(p.clone());
        }
        let made = Arc::new(DensityPass::new(&self.device)?);
        *p = Some(made.clone());
        Ok(made)
    }

    /// The grid's values (x fastest), computed on the GPU.
    pub fn compute(&self, grid: &DensityGrid) -> Result<Vec<f32>, GpuError> {
        let bins = DensityBins::new(grid);
        let slices = slab_slices(grid, &bins, &self.device.limits(), self.slab_bytes)?;
        let pass = self.pass()?;
        let (device, queue) = (&self.device, &self.queue);
        let scope = ErrorScope::push(device);
        let atoms = storage_buffer(device, "density atoms", &bins.atoms);
        let cells = storage_buffer(device, "density cells", &bins.cell_start);
        let near = storage_buffer(device, "density near cells", &bins.near);
        let slice = grid.dims.x as u64 * grid.dims.y as u64;
        let out = device.create_buffer(&wgpu::BufferDescriptor {
            label: Some("density slab"),
            size: slice * slices as u64 * 4,
            usage: wgpu::BufferUsages::STORAGE | wgpu::BufferUsages::COPY_SRC,
            mapped_at_creation: false,
        });
        let uniform = device.create_buffer(&wgpu::BufferDescriptor {
            label: Some("density job"),
            size: std::mem::size_of::<DensityJob>() as u64,
            usage: wgpu::BufferUsages::UNIFORM | wgpu::BufferUsages::COPY_DST,
            mapped_at_creation: false,
        });
        let bg = device.create_bind_group(&wgpu::BindGroupDescriptor {
            label: Some("gaussian density"),
            layout: &pass.layout,
            entries: &[
                wgpu::BindGroupEntry { binding: 0, resource: atoms.as_entire_binding() },
                wgpu::BindGroupEntry { binding: 1, resource: cells.as_entire_binding() },
                wgpu::BindGroupEntry { binding: 2, resource: out.as_entire_binding() },
                wgpu::BindGroupEntry { binding: 3, resource: uniform.as_entire_binding() },
                wgpu::BindGroupEntry { binding: 4, resource: near.as_entire_binding() },
            ],
        });
        scope.pop(|| {
            format!(
                "the density buffers of molecule {} ({} atoms, {:.1} MiB slabs)",
                grid.name,
                bins.atoms.len(),
                (slice * slices as u64 * 4) as f64 / (1 << 20) as f64
            )
        })?;
        let mut data = Vec::with_capacity(grid.voxels() as usize);
        let mut z = 0;
        while z < grid.dims.z {
            let n = slices.min(grid.dims.z - z);
            let voxels = slice as u32 * n;
            let job = DensityJob {
                lo: grid.lo.to_array(),
                spacing: grid.spacing,
                dims: grid.dims.to_array(),
                z_first: z,
                cell_dims: bins.cell_dims.to_array(),
                slab_voxels: voxels,
                cell_size: bins.cell_size,
                reach: grid.reach,
                min_exponent: -0.5 * CUTOFF_SIGMAS * CUTOFF_SIGMAS,
                tail: cutoff_tail(),
            };
            queue.write_buffer(&uniform, 0, bytemuck::bytes_of(&job));
            let mut enc = device.create_command_encoder(&wgpu::CommandEncoderDescriptor { label: Some("gaussian density") });
            {
                let mut p = enc.begin_compute_pass(&wgpu::ComputePassDescriptor { label: Some("gaussian density"), timestamp_writes: None });
                p.set_pipeline(&pass.pipeline);
                p.set_bind_group(0, &bg, &[]);
                let groups = voxels.div_ceil(pass.workgroup);
                p.dispatch_workgroups(groups.min(65535), groups.div_ceil(65535), 1);
            }
            queue.submit([enc.finish()]);
            let bytes = read_buffer(device, queue, &out, voxels as u64 * 4)?;
            data.extend_from_slice(bytemuck::cast_slice::<u8, f32>(&bytes));
            z += n;
        }
        Ok(data)
    }
}

impl DensityProvider for GpuDensity {
    fn fill(&self, grid: &DensityGrid) -> Result<Vec<f32>, String> {
        self.compute(grid).map_err(|e| e.to_string())
    }
    fn name(&self) -> &'static str {
        "GPU"
    }
}

/// Environment override of [`density_provider_for`]: `gpu`, `cpu` or `auto` (the default).
pub const SURFACE_ON_ENV: &str = "VRT_SURFACE_ON";

/// Where a renderer on `info`'s adapter computes Gaussian surface densities: on the GPU
/// ([`GpuDensity`]), except on a CPU adapter (lavapipe, llvmpipe, WARP), where the CPU path
/// with rayon is faster (`None`: `DerivedGeometry` then uses it). Measured for 60k atoms at 1 Å
/// on 2 cores: CPU 279 ms, the same pass on llvmpipe 1.65 s. `VRT_SURFACE_ON=gpu|cpu` overrides.
pub fn density_provider_for(info: &wgpu::AdapterInfo, device: &wgpu::Device, queue: &wgpu::Queue) -> Result<Option<Arc<dyn DensityProvider>>, GpuError> {
    let env = std::env::var(SURFACE_ON_ENV).ok();
    let on_gpu = surface_on_gpu(info.device_type, env.as_deref()).map_err(GpuError::Other)?;
    Ok(on_gpu.then(|| GpuDensity::shared(device, queue)))
}

/// The rule of [`density_provider_for`]: `env` is the value of [`SURFACE_ON_ENV`].
fn surface_on_gpu(device_type: wgpu::DeviceType, env: Option<&str>) -> Result<bool, String> {
    match env.map(str::trim).filter(|s| !s.is_empty()) {
        None | Some("auto") => Ok(device_type != wgpu::DeviceType::Cpu),
        Some("gpu") => Ok(true),
        Some("cpu") => Ok(false),
        Some(other) => Err(format!("{SURFACE_ON_ENV}={other:?}: expected gpu, cpu or auto")),
    }
}

/// The Gaussian density of the atoms of `m` that `sel` selects, computed on the GPU: the grid
/// of `vrt_core::molecule::surface::gaussian_density` (`None` when no atom is selected).
pub fn gaussian_density(device: &wgpu::Device, queue: &wgpu::Queue, m: &Molecule, sel: &Selection, p: &SurfaceParams) -> Result<Option<Volume>, GpuError> {
    let Some(grid) = density_grid(m, sel, |_| true, p).map_err(GpuError::Other)? else { return Ok(None) };
    let data = GpuDensity::new(device, queue).compute(&grid)?;
    Ok(Some(grid.into_volume(data)))
}

#[cfg(test)]
mod provider_tests {
    use super::*;

    #[test]
    fn surfaces_go_to_the_gpu_except_on_a_cpu_adapter_unless_told() {
        use wgpu::DeviceType::*;
        assert_eq!(surface_on_gpu(DiscreteGpu, None), Ok(true));
        assert_eq!(surface_on_gpu(IntegratedGpu, Some("auto")), Ok(true));
        assert_eq!(surface_on_gpu(Cpu, None), Ok(false));
        assert_eq!(surface_on_gpu(Cpu, Some(" ")), Ok(false));
        assert_eq!(surface_on_gpu(Cpu, Some("gpu")), Ok(true));
        assert_eq!(surface_on_gpu(DiscreteGpu, Some("cpu")), Ok(false));
        let e = surface_on_gpu(Cpu, Some("fast")).unwrap_err();
        assert!(e.contains("VRT_SURFACE_ON=\"fast\"") && e.contains("gpu, cpu or auto"), "{e}");
    }
}
