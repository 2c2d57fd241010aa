//! CPU mirrors of the WGSL structs in `shaders/lib/scene_types.wgsl`. The CPU type is the GPU
//! layout: `#[repr(C)]`, Pod, explicit padding, and each size asserted against the WGSL side.

use bytemuck::{Pod, Zeroable};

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

pub const NONE: u32 = u32::MAX;

/// `struct Frame` (uniform), 192 bytes.
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, Pod, Zeroable)]
pub struct GpuFrame {
    pub eye: [f32; 4],
    pub cam_u: [f32; 4],
    pub cam_v: [f32; 4],
    pub cam_w: [f32; 4],
    pub background: [f32; 4],
    /// width, height, frame index, flags
    pub size: [u32; 4],
    /// mesh TLAS root, volume TLAS root, light count, max layers
    pub roots: [u32; 4],
    /// early termination, ambient, AO strength, surface AO radius
    pub params: [f32; 4],
    /// AO directions, AO steps, AO directions per frame, seed
    pub ao: [u32; 4],
    /// AO radius (voxels), progressive blend weight, adaptive-step optical depth per step (0 = off), unused
    pub params2: [f32; 4],
    /// volume instances, mesh instances, LUT size, macrocell size (voxels)
    pub counts: [u32; 4],
    /// molecule TLAS root, unused x3
    pub roots2: [u32; 4],
}

/// `struct Material`, 48 bytes.
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, Pod, Zeroable)]
pub struct GpuMaterial {
    /// rgb diffuse, opacity
    pub diffuse: [f32; 4],
    /// rgb specular, shininess
    pub specular: [f32; 4],
    pub extra: [f32; 4],
}

/// `struct Light`, 32 bytes.
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, Pod, Zeroable)]
pub struct GpuLight {
    /// w = 0: xyz unit direction towards the light; w = 1: xyz position
    pub pos_dir: [f32; 4],
    /// rgb * intensity
    pub color: [f32; 4],
}

/// `struct VolumeInfo`, 208 bytes, one per scene volume instance.
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, Pod, Zeroable)]
pub struct GpuVolumeInfo {
    /// xyz atlas texcoord of unit (0,0,0); w first LUT entry
    pub atlas_offset: [f32; 4],
    /// xyz atlas texcoord per unit; w LUT coordinate scale
    pub atlas_scale: [f32; 4],
    /// xyz lowest atlas texcoord; w LUT coordinate offset
    pub clamp_lo: [f32; 4],
    /// xyz highest atlas texcoord; w 1 / reference length (world)
    pub clamp_hi: [f32; 4],
    /// voxel dims; w first macrocell
    pub dims: [u32; 4],
    /// macrocell dims; w AO slot (NONE if none)
    pub mc_dims: [u32; 4],
    /// x world step, y unused, z unused, w unused
    pub step: [f32; 4],
    /// xyz AO atlas texcoord of unit (0,0,0)
    pub ao_offset: [f32; 4],
    /// xyz AO atlas texcoord per unit
    pub ao_scale: [f32; 4],
    /// xyz lowest / highest AO atlas texcoord (half a texel in)
    pub ao_lo: [f32; 4],
    pub ao_hi: [f32; 4],
    /// First entry of this instance's isosurfaces in the `isos` buffer.
    pub iso_first: u32,
    /// Number of isosurfaces (0: the march takes the plain path).
    pub iso_count: u32,
    /// 1: the transfer function's volume is drawn; 0: only the isosurfaces (the LUT is zero).
    pub dvr: u32,
    /// 1: lit DVR (gradient Blinn-Phong of the samples, `shaders/lib/volume_lighting.wgsl`).
    pub lit: u32,
    /// First clipping half-space of this instance in the `clips` buffer, and their count.
    pub clip_first: u32,
    pub clip_count: u32,
    pub pad: [u32; 2],
}

/// `struct IsoLevel`, 16 bytes: one isosurface of a volume instance.
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, Pod, Zeroable)]
pub struct GpuIsoLevel {
    /// The level in texel units (the atlas's normalised value: (level - value_min) / value_range).
    pub texel: f32,
    /// Its material in the materials buffer.
    pub material: u32,
    pub pad: [u32; 2],
}

const _: () = assert!(std::mem::size_of::<GpuFrame>() == 192);
const _: () = assert!(std::mem::size_of::<GpuMaterial>() == 48);
const _: () = assert!(std::mem::size_of::<GpuLight>() == 32);
const _: () = assert!(std::mem::size_of::<GpuVolumeInfo>() == 208);
const _: () = assert!(std::mem::size_of::<GpuIsoLevel>() == 16);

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
