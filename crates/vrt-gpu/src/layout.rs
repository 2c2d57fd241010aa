//! The structs and constants the shaders share with the CPU, each defined once, here (or in
//! `vrt_core::accel` for the BVH's). [`vrt_core::gpu_struct!`] gives every struct its WGSL
//! declaration; [`wgsl_prelude`] collects them with the constants into the generated file
//! `gen/shared.wgsl` that `shaders/lib/scene_types.wgsl` imports. `tests/gpu_layout.rs` checks
//! every member's offset and size against naga's layouter.

use vrt_core::gpu_layout::{GpuStruct, SharedConst};
use vrt_core::gpu_struct;

/// `Frame::flags` (scene) and `View::flags` (view) bits; each block holds its own (see [`GpuFrame`], [`GpuView`]).
pub const FLAG_SHADOWS: u32 = 1;
pub const FLAG_TRANSPARENCY: u32 = 2;
pub const FLAG_AO: u32 = 4;
pub const FLAG_ESS: u32 = 8;
pub const FLAG_DEBUG_HITS: u32 = 16;
pub const FLAG_AO_PROGRESSIVE: u32 = 32;
pub const FLAG_AO_VOLUME_TEX: u32 = 64;
pub const FLAG_ORTHO: u32 = 128;
pub const FLAG_VOLUME_SHADOWS: u32 = 256;
/// Debug mode: the first isosurface hit's world normal and t instead of colour (tests).
pub const FLAG_DEBUG_ISO: u32 = 512;
/// `VolumeInfo.atlas16` bits: the volume lives in a 16-bit texture (R16Float; else R8Unorm).
pub const ATLAS_WIDE: u32 = 1;
/// `VolumeInfo.atlas16` bits: the volume is bricked (the brick pool of its precision, through `pages`).
pub const ATLAS_BRICKED: u32 = 2;
/// `VolumeInfo.atlas16` bit: stored as R32Float (precision f32; always with `ATLAS_BRICKED`, in
/// the 32-bit brick pool).
pub const ATLAS_F32: u32 = 4;
/// `VolumeInfo.atlas16` bit: bricked samples are filtered in the shader from the slot's eight
/// texels with weights from the brick-local position, so a brick renders the same bits in every
/// pool slot (streamed volumes, whose slots change as bricks come and go; with `ATLAS_BRICKED`).
pub const ATLAS_SLOT_EXACT: u32 = 8;
/// Empty-space skipping leaves an empty macrocell's whole empty cube in one step (the distance
/// walk, `SkipWalk::Distance`) instead of cell by cell.
pub const FLAG_DISTANCE_WALK: u32 = 4096;
/// Largest Chebyshev distance (in macrocells) to the nearest occupied cell that the distance
/// pass stores in an empty cell (`shaders/macrocell_distance.wgsl`); farther cells store this.
pub const MACROCELL_DISTANCE_CAP: u32 = 32;

/// "No index" (no AO slot, no root).
pub const NONE: u32 = u32::MAX;
/// `Light::kind` of a directional light (`position` is the unit direction towards the light).
pub const LIGHT_DIRECTIONAL: u32 = 0;
/// `Light::kind` of a point light (and of an area light, which the direct integrator lights
/// as a point at its centre: `Light::shape` says which area light it is).
pub const LIGHT_POINT: u32 = 1;
/// `Light::shape`: not an area light.
pub const LIGHT_SHAPE_NONE: u32 = 0;
/// `Light::shape`: a sphere of radius `radius` about `position`.
pub const LIGHT_SHAPE_SPHERE: u32 = 1;
/// `Light::shape`: a rectangle centred at `position` spanned by `edge_u` and `edge_v`, emitting
/// on the side of `edge_u x edge_v`.
pub const LIGHT_SHAPE_RECT: u32 = 2;

gpu_struct! {
    /// The scene block (`frame`): what the scene and its render settings are, whoever looks at
    /// it: roots and counts, how volumes are marched and shaded, AO, clipping. No camera: the
    /// precomputes (AO volume, light atlas) read only this block. (The WGSL name `frame` is kept
    /// so that the library's function bodies did not change with the split.)
    pub struct GpuFrame as "Frame" {
        /// Scene `FLAG_*` bits (`FLAG_SHADOWS`, `FLAG_VOLUME_SHADOWS`, `FLAG_TRANSPARENCY`,
        /// `FLAG_AO`, `FLAG_AO_VOLUME_TEX`, `FLAG_ESS`, `FLAG_DISTANCE_WALK`).
        pub flags: u32,
        /// Mesh TLAS root (`INVALID` if none).
        pub mesh_root: u32,
        pub volume_root: u32,
        /// Molecule TLAS root; its leaves index `surface_instances` past the mesh instances.
        pub molecule_root: u32,
        pub light_count: u32,
        pub volume_instance_count: u32,
        pub mesh_instance_count: u32,
        /// Entries per transfer-function LUT.
        pub lut_size: u32,
        /// Macrocell edge in voxels.
        pub macrocell_size: u32,
        /// AO directions (all of them: precomputed and full AO).
        pub ao_directions: u32,
        /// AO samples per direction.
        pub ao_steps: u32,
        /// Scene-wide clipping planes at the start of `clips` (they clip every volume instance).
        pub scene_clip_count: u32,
        /// The first of them that also clip surfaces (0: surface hits are not tested).
        pub surface_clip_count: u32,
        /// Accumulated opacity at which a ray stops.
        pub early_termination: f32,
        pub ambient: f32,
        pub ao_strength: f32,
        /// Surface AO ray length (world).
        pub surface_ao_radius: f32,
        /// Volume AO radius in voxels.
        pub ao_radius_voxels: f32,
        /// Adaptive step: optical depth per step (0 = off).
        pub adaptive_depth: f32,
        /// March step as a fraction of each volume instance's reference length.
        pub step_size: f32,
        /// The light-grid pass's shadow-ray step, same unit (`passes::light_volume::light_step`;
        /// read where the `LIGHT_GRID` override is on).
        pub light_step: f32,
        /// Where each scene table starts in its packed binding (`scene_gpu::pack`: rows of
        /// `scene_geometry` / `scene_tables`; words for `prim_refs`, `macrocells`, `pages`),
        /// read by the generated accessors (`material_at`, ...).
        pub node_base: u32,
        pub tri_attr_base: u32,
        pub triangle_base: u32,
        pub sphere_base: u32,
        pub cylinder_base: u32,
        pub prim_ref_base: u32,
        pub surface_instance_base: u32,
        pub volume_instance_base: u32,
        pub material_base: u32,
        pub light_base: u32,
        pub volume_base: u32,
        pub iso_base: u32,
        pub lut_base: u32,
        pub clip_base: u32,
        pub preint_sum_base: u32,
        pub macrocell_base: u32,
        pub page_base: u32,
        pub pad0: u32,
        pub pad1: u32,
    }
}

gpu_struct! {
    /// The per-view block (`view`): the camera, the image and what belongs to one target's
    /// accumulation. Read by the primary pass only.
    pub struct GpuView as "View" {
        /// Camera position.
        pub eye: [f32; 3],
        /// Frame index since the view last changed (progressive AO).
        pub frame_index: u32,
        /// Half-width vector of the image plane at distance 1.
        pub cam_u: [f32; 3],
        /// View `FLAG_*` bits (`FLAG_ORTHO`, `FLAG_AO_PROGRESSIVE`, `FLAG_DEBUG_HITS`, `FLAG_DEBUG_ISO`).
        pub flags: u32,
        /// Half-height vector of the image plane at distance 1.
        pub cam_v: [f32; 3],
        pub width: u32,
        /// Unit view direction.
        pub cam_w: [f32; 3],
        pub height: u32,
        /// Premultiplied RGBA.
        pub background: [f32; 4],
        /// Most translucent surface layers a ray passes.
        pub max_layers: u32,
        /// AO directions per frame (progressive AO).
        pub ao_directions_per_frame: u32,
        pub ao_seed: u32,
        /// Blend weight of this frame into the progressive accumulation, 1 / (accumulated frames).
        pub ao_blend: f32,
        /// The target's place in the whole image (tiles, `vrt_gpu::figure`): xy its pixel
        /// offset, zw the whole image's size; `(0, 0, width, height)` for an ordinary target.
        pub window: [u32; 4],
    }
}

gpu_struct! {
    /// A surface material.
    pub struct GpuMaterial as "Material" {
        pub diffuse: [f32; 3],
        pub opacity: f32,
        pub specular: [f32; 3],
        pub shininess: f32,
        /// Planes (`vrt_core::planes`, `shaders/lib/plane_shading.wgsl`): the volume instance
        /// (index into `volumes`) whose value at the hit point colours the surface, unlit, or
        /// `NONE` for a plain material.
        pub tex_volume: u32,
        /// First entry of its colour-map LUT (`COLOR_LUT_SIZE` rgb entries) in `luts`.
        pub tex_lut_first: u32,
        /// Texel value to colour-map coordinate: `t = texel * tex_lut_scale + tex_lut_offset`.
        pub tex_lut_scale: f32,
        pub tex_lut_offset: f32,
        /// Unit-space step between slab samples (along the plane's normal).
        pub tex_slab_step: [f32; 3],
        /// Slab samples in the low 16 bits (1: the plane alone); bit 16 set: their maximum, else
        /// their mean.
        pub tex_slab: u32,
        /// The path tracer's material (`shaders/lib/pt_bsdf.wgsl`), resolved on the CPU
        /// (`vrt_core::Material::pbr`): GGX roughness in [0, 1] (alpha = roughness^2).
        pub roughness: f32,
        /// 0: dielectric, 1: conductor with F0 = `diffuse`.
        pub metalness: f32,
        /// Share of light transmitted, in [0, 1].
        pub transmission: f32,
        /// Index of refraction of the dielectric (>= 1; 1: no coat reflection).
        pub ior: f32,
        /// 1: thin surface (the transmitted share passes straight through); 0: refracting interface.
        pub thin: u32,
        pub pbr_pad0: u32,
        pub pbr_pad1: u32,
        pub pbr_pad2: u32,
    }
}

gpu_struct! {
    /// A light.
    pub struct GpuLight as "Light" {
        /// `LIGHT_DIRECTIONAL`: the unit direction towards the light; `LIGHT_POINT`: its
        /// position (an area light's centre).
        pub position: [f32; 3],
        pub kind: u32,
        /// RGB times intensity: a directional light's irradiance, a point light's intensity;
        /// for an area light the intensity of the point light of the same power that the
        /// direct integrator uses (`vrt_core::Light::point_equivalent`).
        pub color: [f32; 3],
        /// `LIGHT_SHAPE_*`.
        pub shape: u32,
        /// Rectangle: its first edge; sphere: unused.
        pub edge_u: [f32; 3],
        /// Sphere: its radius.
        pub radius: f32,
        /// Rectangle: its second edge.
        pub edge_v: [f32; 3],
        pub area_pad0: u32,
        /// Area lights: emitted radiance (RGB times intensity), uniform over the surface.
        pub radiance: [f32; 3],
        pub area_pad1: u32,
    }
}

gpu_struct! {
    /// One per scene volume instance (`volumes`): where its voxels, LUT, macrocells, AO,
    /// isosurfaces and clipping planes are. Unit space is the volume's [0, 1]^3 box.
    pub struct GpuVolumeInfo as "VolumeInfo" {
        /// Atlas texcoord of unit (0, 0, 0).
        pub atlas_offset: [f32; 3],
        /// First entry of this instance's LUT in `luts`.
        pub lut_first: u32,
        /// Atlas texcoord per unit.
        pub atlas_scale: [f32; 3],
        /// Texel value to LUT coordinate: `lc = texel * lut_scale + lut_offset`.
        pub lut_scale: f32,
        /// Lowest atlas texcoord (half a texel in).
        pub clamp_lo: [f32; 3],
        pub lut_offset: f32,
        /// Highest atlas texcoord (half a texel in).
        pub clamp_hi: [f32; 3],
        /// 1 / reference length (world): LUT extinction is per reference length.
        pub inv_reference_length: f32,
        /// Voxel dims.
        pub dims: [u32; 3],
        /// First macrocell of this instance in `macrocells`.
        pub first_macrocell: u32,
        /// Macrocell grid dims.
        pub mc_dims: [u32; 3],
        /// Slot in the AO atlas (`NONE` if none).
        pub ao_slot: u32,
        /// AO atlas texcoord of unit (0, 0, 0).
        pub ao_offset: [f32; 3],
        /// World length of the shortest voxel edge; the march step is `frame.step_size` times it.
        pub reference_length: f32,
        /// AO atlas texcoord per unit.
        pub ao_scale: [f32; 3],
        /// First isosurface of this instance in `isos`.
        pub iso_first: u32,
        /// Lowest AO atlas texcoord (half a texel in).
        pub ao_lo: [f32; 3],
        /// Number of isosurfaces (0: the plain march).
        pub iso_count: u32,
        /// Highest AO atlas texcoord.
        pub ao_hi: [f32; 3],
        /// 1: the transfer function's volume is drawn; 0: only the isosurfaces (the LUT is zero).
        pub dvr: u32,
        /// 1: lit DVR (gradient Blinn-Phong of the samples, `shaders/lib/volume_lighting.wgsl`).
        pub lit: u32,
        /// First clipping half-space of this instance in `clips`.
        pub clip_first: u32,
        pub clip_count: u32,
        /// Slot in the light atlas (`NONE`: the samples are not self-shadowed).
        pub shadow_slot: u32,
        /// Light-atlas texcoord of unit (0, 0, 0).
        pub shadow_offset: [f32; 3],
        /// 1: the voxels live in `atlas16` (R16Float, the volumes of more than 8 bits); 0: in
        /// `atlas` (R8Unorm, u8 and i8 volumes, exact).
        pub atlas16: u32,
        /// Light-atlas texcoord per unit.
        pub shadow_scale: [f32; 3],
        /// Largest LUT extinction: path majorant in iso cells.
        pub sigma_max: f32,
        /// Lowest light-atlas texcoord (half a texel in).
        pub shadow_lo: [f32; 3],
        pub shadow_pad2: u32,
        /// Highest light-atlas texcoord (half a texel in).
        pub shadow_hi: [f32; 3],
        pub shadow_pad3: u32,
        /// Colour by a second volume (`shaders/lib/volume_functions.wgsl`, `color_by_volume`):
        /// the colouring volume's unit position of this instance's unit position u is
        /// `color_ux * u.x + color_uy * u.y + color_uz * u.z + color_u0`.
        pub color_ux: [f32; 3],
        /// 1: colour by a second volume (the `color_*` fields); 0: off.
        pub color_on: u32,
        pub color_uy: [f32; 3],
        /// First entry of the colour-map LUT (`COLOR_LUT_SIZE` entries of rgb) in `luts`.
        pub color_lut_first: u32,
        pub color_uz: [f32; 3],
        /// Colouring texel to colour-map coordinate: `t = texel * color_lut_scale + color_lut_offset`
        /// (0 and 1 are the two ends of the value range).
        pub color_lut_scale: f32,
        pub color_u0: [f32; 3],
        pub color_lut_offset: f32,
        /// Atlas texcoord of the colouring volume's unit (0, 0, 0).
        pub color_atlas_offset: [f32; 3],
        /// 1: the colouring volume lives in `atlas16`; 0: in `atlas`.
        pub color_atlas16: u32,
        /// Atlas texcoord per unit of the colouring volume.
        pub color_atlas_scale: [f32; 3],
        pub color_pad1: u32,
        /// Lowest and highest atlas texcoord of the colouring volume (half a texel in).
        pub color_clamp_lo: [f32; 3],
        pub color_pad2: u32,
        pub color_clamp_hi: [f32; 3],
        pub color_pad3: u32,
        /// Bricked storage (`atlas16 & ATLAS_BRICKED`, [`crate::bricks`]): bricks per axis.
        pub brick_dims: [u32; 3],
        /// First page of this volume in `pages`.
        pub page_first: u32,
        /// 1 / the brick pool's size in texels.
        pub pool_inv_size: [f32; 3],
        /// Brick edge in voxels (stored with a one-voxel apron: `brick_size + 1` texels).
        pub brick_size: u32,
        /// Slots per row and per slab of the brick pool.
        pub pool_grid_x: u32,
        pub pool_grid_y: u32,
        /// Path albedo; < 0: PathParams.albedo.
        pub pt_albedo: f32,
        /// Path phase g; |g| >= 1: PathParams.g.
        pub pt_g: f32,
        /// First entry of its albedo LUT in `luts` (`LUT_SIZE` entries, indexed like the
        /// transfer-function LUT: `lut_scale`, `lut_offset`), each (own albedo, weight of
        /// `pt_albedo` or PathParams.albedo, 0, 0): the albedo is own + weight * default. NONE:
        /// no transfer-function point gives an albedo.
        pub pt_albedo_first: u32,
        pub pt_pad0: u32,
        pub pt_pad1: u32,
        pub pt_pad2: u32,
    }
}

gpu_struct! {
    /// One isosurface of a volume instance.
    pub struct GpuIsoLevel as "IsoLevel" {
        /// The level in texel units (the atlas's normalised value: (level - value_min) / value_range).
        pub texel: f32,
        /// Its material in `materials`.
        pub material: u32,
        /// 0: solid; 1: mesh (`vrt_core::IsoStyle::code`, `shaders/lib/iso_mesh.wgsl`).
        pub style: u32,
        /// Mesh style: line width in pixels.
        pub line_width: f32,
    }
}

/// Every constant the shaders share with the CPU.
pub fn shared_constants() -> Vec<SharedConst> {
    let mut c = vec![
        SharedConst::u32("NONE", NONE, "no index"),
        SharedConst::u32("FLAG_SHADOWS", FLAG_SHADOWS, ""),
        SharedConst::u32("FLAG_TRANSPARENCY", FLAG_TRANSPARENCY, ""),
        SharedConst::u32("FLAG_AO", FLAG_AO, ""),
        SharedConst::u32("FLAG_ESS", FLAG_ESS, "empty-space skipping"),
        SharedConst::u32("FLAG_DEBUG_HITS", FLAG_DEBUG_HITS, "closest-hit ids and t instead of colour"),
        SharedConst::u32("FLAG_AO_PROGRESSIVE", FLAG_AO_PROGRESSIVE, ""),
        SharedConst::u32("FLAG_AO_VOLUME_TEX", FLAG_AO_VOLUME_TEX, "volume AO read from the precomputed AO atlas"),
        SharedConst::u32("FLAG_ORTHO", FLAG_ORTHO, "orthographic camera"),
        SharedConst::u32("FLAG_VOLUME_SHADOWS", FLAG_VOLUME_SHADOWS, "shadow rays attenuated by volumes"),
        SharedConst::u32("FLAG_DEBUG_ISO", FLAG_DEBUG_ISO, "first isosurface hit's normal and t instead of colour"),
        SharedConst::u32("ATLAS_WIDE", ATLAS_WIDE, "VolumeInfo.atlas16: the 16-bit texture (R16Float)"),
        SharedConst::u32("ATLAS_BRICKED", ATLAS_BRICKED, "VolumeInfo.atlas16: bricked, in the brick pool through `pages`"),
        SharedConst::u32("ATLAS_F32", ATLAS_F32, "VolumeInfo.atlas16: R32Float, in the 32-bit brick pool (with ATLAS_BRICKED)"),
        SharedConst::u32("ATLAS_SLOT_EXACT", ATLAS_SLOT_EXACT, "VolumeInfo.atlas16: bricked samples filtered in the shader, the same in every slot"),
        SharedConst::u32("PAGE_CONSTANT", crate::bricks::PAGE_CONSTANT, "pages: a brick not resident; the low 16 bits are its f16 texel value"),
        SharedConst::u32(
            "PAGE_FALLBACK",
            crate::stream::PAGE_FALLBACK,
            "pages: a streamed brick not resident; the low 30 bits index the next coarser level's descriptor",
        ),
        SharedConst::u32("FLAG_DISTANCE_WALK", FLAG_DISTANCE_WALK, "skipping leaves empty cubes of macrocells in one step"),
        SharedConst::u32("MACROCELL_DISTANCE_CAP", MACROCELL_DISTANCE_CAP, "largest stored distance to an occupied macrocell"),
        SharedConst::u32("LIGHT_DIRECTIONAL", LIGHT_DIRECTIONAL, "Light.kind"),
        SharedConst::u32("LIGHT_POINT", LIGHT_POINT, "Light.kind"),
        SharedConst::u32("ENV_KIND_NONE", crate::jobs::ENV_KIND_NONE, "EnvParams.kind: no environment (black)"),
        SharedConst::u32("ENV_KIND_CONSTANT", crate::jobs::ENV_KIND_CONSTANT, "EnvParams.kind: constant radiance"),
        SharedConst::u32("ENV_KIND_MAP", crate::jobs::ENV_KIND_MAP, "EnvParams.kind: equirectangular map"),
        SharedConst::u32("LIGHT_SHAPE_NONE", LIGHT_SHAPE_NONE, "Light.shape"),
        SharedConst::u32("LIGHT_SHAPE_SPHERE", LIGHT_SHAPE_SPHERE, "Light.shape"),
        SharedConst::u32("LIGHT_SHAPE_RECT", LIGHT_SHAPE_RECT, "Light.shape"),
        SharedConst::u32("SHADOW_LIGHTS", crate::jobs::SHADOW_LIGHTS as u32, "lights whose shadows fall on self-shadowed volumes (light atlas channels)"),
        SharedConst::u32("COLOR_LUT_SIZE", vrt_core::COLOR_LUT_SIZE as u32, "entries per colour-map LUT (colour by a second volume)"),
        SharedConst::u32("PREINT_TABLE_SIZE", crate::jobs::TABLE_SIZE, "texels per side of a pre-integration table"),
    ];
    c.extend(vrt_core::gpu_layout::accel_constants());
    c
}

/// Applies a generic function to every shared struct type, in prelude order (the one list).
macro_rules! each_shared_struct {
    ($f:ident) => {{
        use vrt_core::accel::{GpuCylinder, GpuInstance, GpuSphere, GpuTriangle};
        use $crate::jobs::{AoJob, CeilingJob, FigureJob, MacrocellJob, PreintJob, ShadowJob};
        vec![
            $f::<GpuFrame>(),
            $f::<GpuView>(),
            $f::<GpuMaterial>(),
            $f::<GpuLight>(),
            $f::<GpuVolumeInfo>(),
            $f::<GpuIsoLevel>(),
            $f::<GpuTriangle>(),
            $f::<GpuInstance>(),
            $f::<GpuSphere>(),
            $f::<GpuCylinder>(),
            $f::<MacrocellJob>(),
            $f::<AoJob>(),
            $f::<ShadowJob>(),
            $f::<CeilingJob>(),
            $f::<PreintJob>(),
            $f::<FigureJob>(),
            $f::<$crate::jobs::PathParams>(),
            $f::<$crate::jobs::EnvParams>(),
            $f::<$crate::jobs::DenoiseJob>(),
        ]
    }};
}

/// The WGSL declarations of every shared struct and constant: the generated `gen/shared.wgsl`.
pub fn wgsl_prelude() -> String {
    fn decl<T: GpuStruct>() -> String {
        T::wgsl()
    }
    let mut s = String::from("// Generated from the Rust definitions in crates/vrt-gpu/src/layout.rs and vrt_core::accel; do not edit.\n\n");
    for c in shared_constants() {
        s.push_str(&c.wgsl());
    }
    for d in each_shared_struct!(decl) {
        s.push('\n');
        s.push_str(&d);
    }
    s
}

/// Name, WGSL name and Rust members of every shared struct (for the layout test).
pub fn shared_structs() -> Vec<(&'static str, Vec<vrt_core::gpu_layout::Member>, usize)> {
    fn entry<T: GpuStruct>() -> (&'static str, Vec<vrt_core::gpu_layout::Member>, usize) {
        (T::WGSL_NAME, T::members(), std::mem::size_of::<T>())
    }
    each_shared_struct!(entry)
}

/// Compares every shared struct's Rust layout with the layout naga computes for its WGSL
/// declaration in `module` (member names, offsets and sizes, and the struct size). Returns one
/// line per difference.
pub fn check_against_wgsl(module: &naga::Module, structs: &[(&str, Vec<vrt_core::gpu_layout::Member>, usize)]) -> Result<(), Vec<String>> {
    let mut layouter = naga::proc::Layouter::default();
    if let Err(e) = layouter.update(module.to_ctx()) {
        return Err(vec![format!("naga layouter: {e}")]);
    }
    let mut errors = Vec::new();
    for (name, rust, rust_size) in structs {
        let Some((handle, ty)) = module.types.iter().find(|(_, t)| t.name.as_deref() == Some(*name)) else {
            errors.push(format!("{name}: no WGSL struct of that name"));
            continue;
        };
        let naga::TypeInner::Struct { members, span } = &ty.inner else {
            errors.push(format!("{name}: not a struct in WGSL"));
            continue;
        };
        if *span as usize != *rust_size || layouter[handle].size as usize != *rust_size {
            errors.push(format!("{name}: {span} bytes in WGSL, {rust_size} in Rust"));
        }
        if members.len() != rust.len() {
            errors.push(format!("{name}: {} members in WGSL, {} in Rust", members.len(), rust.len()));
        }
        for (w, r) in members.iter().zip(rust) {
            let wname = w.name.as_deref().unwrap_or("?");
            let wsize = layouter[w.ty].size as usize;
            if wname != r.name || w.offset as usize != r.offset || wsize != r.size {
                errors.push(format!(
                    "{name}: WGSL member {wname} at offset {} ({wsize} bytes), Rust field {} at offset {} ({} bytes)",
                    w.offset, r.name, r.offset, r.size
                ));
            }
        }
    }
    if errors.is_empty() {
        Ok(())
    } else {
        Err(errors)
    }
}

/// Octahedral encoding of a unit normal into 2 x 16 bits (decoded by `oct_decode` in WGSL).
pub fn oct_encode(n: glam::Vec3) -> u32 {
    let n = n / (n.x.abs() + n.y.abs() + n.z.abs()).max(1e-20);
    let (mut x, mut y) = (n.x, n.y);
    if n.z < 0.0 {
        let (ox, oy) = (x, y);
        x = (1.0 - oy.abs()) * if ox >= 0.0 { 1.0 } else { -1.0 };
        y = (1.0 - ox.abs()) * if oy >= 0.0 { 1.0 } else { -1.0 };
    }
    let q = |v: f32| (((v.clamp(-1.0, 1.0) * 0.5 + 0.5) * 65535.0).round() as u32).min(65535);
    q(x) | (q(y) << 16)
}

/// Decodes [`oct_encode`] (CPU twin of the WGSL `oct_decode`, for tests).
pub fn oct_decode(p: u32) -> glam::Vec3 {
    let ex = (p & 0xffff) as f32 / 65535.0 * 2.0 - 1.0;
    let ey = (p >> 16) as f32 / 65535.0 * 2.0 - 1.0;
    let mut n = glam::Vec3::new(ex, ey, 1.0 - ex.abs() - ey.abs());
    if n.z < 0.0 {
        let sx = if n.x >= 0.0 { 1.0 } else { -1.0 };
        let sy = if n.y >= 0.0 { 1.0 } else { -1.0 };
        let (x, y) = ((1.0 - n.y.abs()) * sx, (1.0 - n.x.abs()) * sy);
        n.x = x;
        n.y = y;
    }
    n.normalize()
}
