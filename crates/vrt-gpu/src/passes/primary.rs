//! The primary-ray megakernel pass (`shaders/primary.wgsl`): `@group(1)` = colour buffer, image,
//! statistics counter, normal-and-depth buffer, view window; its pipelines specialised by [`Specialisation`].

use std::sync::OnceLock;

use crate::shader::ShaderIr;
use crate::target::RenderTarget;
use crate::util::*;
use crate::GpuError;

/// The primary pipeline's specialisation: one bit per WGSL override constant of
/// `shaders/primary.wgsl` and the libraries it imports, in the order of [`Specialisation::BITS`]
/// (written once, there), which is also the pipeline's index in [`PrimaryPass`]'s cache. Each is
/// compiled on first use. `HAS_SURFACES` is not a bit of its own: it is on where meshes or
/// molecules are.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash)]
pub struct Specialisation(u16);

impl Specialisation {
    /// Triangle meshes (the mesh group of the surface traversal).
    pub const MESHES: Self = Self(1 << 0);
    pub const VOLUMES: Self = Self(1 << 1);
    /// Some volume instance has isosurfaces, lit DVR, self-shadowing or colour by a second volume.
    pub const ISO: Self = Self(1 << 2);
    /// Self-shadowing by a shadow ray per sample ([`crate::ShadowMode::Rays`]).
    pub const SHADOW_RAYS: Self = Self(1 << 3);
    /// Some instance has isosurface levels (without, the crossing code is compiled out).
    pub const ISO_LEVELS: Self = Self(1 << 4);
    /// Pre-integrated transfer functions (`shaders/lib/preintegration.wgsl`) instead of midpoint samples.
    pub const PREINT: Self = Self(1 << 5);
    /// Some volume is bricked (without, the page-table path is compiled out).
    pub const BRICKS: Self = Self(1 << 6);
    /// Molecule primitives, spheres and cylinders (the molecule group of the surface traversal).
    /// Without, their intersection and shading are compiled out: an adapter that runs every
    /// branch masked (SwiftShader, docs/performance.md) otherwise pays for them at every
    /// primitive a mesh ray tests.
    pub const MOLECULES: Self = Self(1 << 7);
    /// More than one volume instance, so that boxes may overlap along a ray (without,
    /// `march_overlap` is compiled out, for the same reason).
    pub const OVERLAP: Self = Self(1 << 8);
    /// Volume AO by rays per sample (progressive or full AO, or a volume without its AO
    /// volume); without, `volume_ao` only reads the AO volume.
    pub const AO_RAYS: Self = Self(1 << 9);
    /// The work counters ([`crate::WorkCounters`]: samples, cells, nodes, primitives, reads)
    /// summed per workgroup into the target's statistics ([`crate::Renderer::work_counters`]).
    /// Without, the kernel has no workgroup memory, atomics or barriers (SwiftShader runs a
    /// kernel with barriers as one coroutine per four invocations); the lost-box count is kept.
    pub const COUNTERS: Self = Self(1 << 10);
    /// Some scene clipping plane clips surfaces (without, the primitive tests hold no
    /// clipping loop: SwiftShader enters a loop once even for a count of zero).
    pub const SURFACE_CLIP: Self = Self(1 << 11);
    /// Every bit with its override constant, in bit order.
    pub const BITS: [(Self, &'static str); 12] = [
        (Self::MESHES, "HAS_MESHES"),
        (Self::VOLUMES, "HAS_VOLUMES"),
        (Self::ISO, "HAS_ISO"),
        (Self::SHADOW_RAYS, "SHADOW_RAYS"),
        (Self::ISO_LEVELS, "HAS_ISO_LEVELS"),
        (Self::PREINT, "PREINT"),
        (Self::BRICKS, "HAS_BRICKS"),
        (Self::MOLECULES, "HAS_MOLECULES"),
        (Self::OVERLAP, "HAS_OVERLAP"),
        (Self::AO_RAYS, "AO_RAYS"),
        (Self::COUNTERS, "COUNT_WORK"),
        (Self::SURFACE_CLIP, "HAS_SURFACE_CLIP"),
    ];
    /// Specialisations there are.
    pub const COUNT: usize = 1 << Self::BITS.len();

    /// The specialisation of index `i` (< [`Specialisation::COUNT`]).
    pub fn from_index(i: usize) -> Self {
        Self((i & (Self::COUNT - 1)) as u16)
    }
    /// The specialisation with the override constants `names` on (names of [`Specialisation::BITS`];
    /// others are ignored).
    pub fn from_names(names: &[&str]) -> Self {
        Self::BITS.iter().filter(|(_, n)| names.contains(n)).fold(Self::default(), |s, &(bit, _)| s.with(bit, true))
    }
    pub fn index(self) -> usize {
        self.0 as usize
    }
    pub fn contains(self, other: Self) -> bool {
        self.0 & other.0 == other.0
    }
    /// Meshes or molecules: `HAS_SURFACES`.
    pub fn surfaces(self) -> bool {
        self.0 & (Self::MESHES.0 | Self::MOLECULES.0) != 0
    }
    /// `self` with `other` set where `on`.
    pub fn with(self, other: Self, on: bool) -> Self {
        if on {
            Self(self.0 | other.0)
        } else {
            self
        }
    }
    /// The override constants' values (1.0 or 0.0): `HAS_SURFACES`, then the bits in order.
    pub fn constants(self) -> Vec<(&'static str, f64)> {
        let b = |on: bool| f64::from(u8::from(on));
        std::iter::once(("HAS_SURFACES", b(self.surfaces()))).chain(Self::BITS.iter().map(|&(bit, name)| (name, b(self.contains(bit))))).collect()
    }
}

pub struct PrimaryPass {
    pub layout: wgpu::BindGroupLayout,
    pipeline_layout: wgpu::PipelineLayout,
    shader: ShaderIr,
    pipelines: [OnceLock<wgpu::ComputePipeline>; Specialisation::COUNT],
    pub workgroup: [u32; 3],
}

/// The primary pass's workgroup shape in pixels: `VRT_WORKGROUP=WxH` (e.g. `16x8`; at most 1024
/// invocations, the adapter's limits checked by wgpu), else 8 x 8. An experiment knob for
/// `vrt bench` (BENCHMARKS.md), read when the renderer is made.
pub fn workgroup_shape() -> Result<[u32; 3], GpuError> {
    let Ok(s) = std::env::var("VRT_WORKGROUP") else { return Ok([8, 8, 1]) };
    let bad = || GpuError::Other(format!("VRT_WORKGROUP={s:?}: expected WxH with W, H >= 1 and W * H <= 1024, e.g. 16x8"));
    let (w, h) = s.split_once('x').ok_or_else(bad)?;
    let (w, h): (u32, u32) = (w.trim().parse().map_err(|_| bad())?, h.trim().parse().map_err(|_| bad())?);
    if w == 0 || h == 0 || w * h > 1024 {
        return Err(bad());
    }
    Ok([w, h, 1])
}

/// `@group(1)`: colour, image, counters, G-buffer.
/// The primary pass's bindings (the binding budget: `scene_gpu::budget`).
pub const BINDINGS: crate::scene_gpu::budget::PipelineBindings =
    crate::scene_gpu::budget::p("primary", "primary.wgsl", |b| vec![crate::scene_gpu::bindings::layout_entries(b), layout_entries()]);

pub fn layout_entries() -> Vec<wgpu::BindGroupLayoutEntry> {
    vec![
        entry_storage(0, false),
        entry_storage_texture(1, wgpu::TextureFormat::Rgba8Unorm, wgpu::TextureViewDimension::D2),
        entry_storage(2, false),
        entry_storage(3, false),
    ]
}

impl PrimaryPass {
    pub fn new(device: &wgpu::Device, scene_layout: &wgpu::BindGroupLayout) -> Result<Self, GpuError> {
        let shader = ShaderIr::load(device, "primary.wgsl")?;
        crate::scene_gpu::budget::check(device, &BINDINGS)?;
        let layout = device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor { label: Some("primary outputs"), entries: &layout_entries() });
        let pipeline_layout = device.create_pipeline_layout(&wgpu::PipelineLayoutDescriptor {
            label: Some("primary"),
            bind_group_layouts: &[Some(scene_layout), Some(&layout)],
            immediate_size: 0,
        });
        let workgroup = workgroup_shape()?;
        Ok(Self { layout, pipeline_layout, shader, pipelines: std::array::from_fn(|_| OnceLock::new()), workgroup })
    }

    /// The pipeline of specialisation `spec` (compiled on first use, from the module pruned for it).
    pub fn pipeline(&self, device: &wgpu::Device, spec: Specialisation) -> &wgpu::ComputePipeline {
        self.pipelines[spec.index()].get_or_init(|| {
            let mut constants = spec.constants();
            constants.extend([("WG_X", f64::from(self.workgroup[0])), ("WG_Y", f64::from(self.workgroup[1]))]);
            device.create_compute_pipeline(&wgpu::ComputePipelineDescriptor {
                label: Some("primary"),
                layout: Some(&self.pipeline_layout),
                module: &self.shader.module(device, "primary", &constants),
                entry_point: Some("main"),
                compilation_options: wgpu::PipelineCompilationOptions { constants: &constants, ..Default::default() },
                cache: None,
            })
        })
    }

    pub fn bind_group(&self, device: &wgpu::Device, target: &RenderTarget) -> wgpu::BindGroup {
        device.create_bind_group(&wgpu::BindGroupDescriptor {
            label: Some("primary outputs"),
            layout: &self.layout,
            entries: &[
                wgpu::BindGroupEntry { binding: 0, resource: target.color.as_entire_binding() },
                wgpu::BindGroupEntry { binding: 1, resource: wgpu::BindingResource::TextureView(&target.image_view) },
                wgpu::BindGroupEntry { binding: 2, resource: target.stats.as_entire_binding() },
                wgpu::BindGroupEntry { binding: 3, resource: target.gbuf.as_entire_binding() },
            ],
        })
    }

    /// Records the frame's dispatch with the scene group and the target's `outputs`.
    pub fn dispatch(
        &self,
        device: &wgpu::Device,
        pass: &mut wgpu::ComputePass<'_>,
        scene_group: &wgpu::BindGroup,
        outputs: &wgpu::BindGroup,
        size: [u32; 2],
        spec: Specialisation,
    ) {
        let [width, height] = size;
        pass.set_pipeline(self.pipeline(device, spec));
        pass.set_bind_group(0, scene_group, &[]);
        pass.set_bind_group(1, outputs, &[]);
        pass.dispatch_workgroups(width.div_ceil(self.workgroup[0]), height.div_ceil(self.workgroup[1]), 1);
    }
}
