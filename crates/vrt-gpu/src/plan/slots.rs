//! Where things live on the GPU, decided on the CPU: a volume's atlas slot (dense or bricked), an
//! instance's AO and light-grid slots, and the grid sizes of both.

use vrt_core::precision::Texels;

use crate::jobs::LIGHT_GRID_TEXELS;

/// Where a volume lives in the atlas.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct AtlasSlot {
    /// How its texels are stored: R8Unorm (u8 and i8 volumes, exactly; others at precision u8),
    /// R16Float (u16, i16 and f32 volumes by default) or R32Float (precision f32, always bricked).
    pub texels: Texels,
    pub z_offset: u32,
    pub dims: [u32; 3],
    /// data value = value_min + texel * value_range
    pub value_min: f32,
    pub value_range: f32,
    /// Bricked ([`crate::bricks`]): its page table; `None`: dense, at `z_offset` of its atlas.
    pub bricks: Option<BrickRef>,
}

/// Where a bricked volume's page table is.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct BrickRef {
    pub page_first: u32,
    /// Bricks per axis.
    pub dims: [u32; 3],
    /// Brick edge in voxels.
    pub brick: u32,
}

/// Where a volume instance's precomputed AO lives in the AO atlas.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct AoSlot {
    pub z_offset: u32,
    pub dims: [u32; 3],
}

/// Where a volume instance's light grid (self-shadowing) lives in the light atlas.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct ShadowSlot {
    pub z_offset: u32,
    pub dims: [u32; 3],
    /// Voxels per light-grid texel along each axis.
    pub factor: u32,
}

/// A data value in the atlas's texel units (data = value_min + texel * value_range).
pub fn texel_of(slot: &AtlasSlot, value: f32) -> f32 {
    (value - slot.value_min) / slot.value_range
}

/// AO grid of a volume: its resolution, halved per axis above 2^24 voxels (AO is smooth).
pub fn ao_dims(dims: [u32; 3]) -> [u32; 3] {
    let voxels: u64 = dims.iter().map(|&d| d as u64).product();
    if voxels > 1 << 24 {
        dims.map(|d| d.div_ceil(2))
    } else {
        dims
    }
}

/// Light grid of a volume: its resolution, halved per axis until it has at most
/// [`LIGHT_GRID_TEXELS`] texels. Returns the dims and the factor.
pub fn light_dims(dims: [u32; 3]) -> ([u32; 3], u32) {
    let mut f = 1u32;
    loop {
        let d = dims.map(|n| n.div_ceil(f));
        if d.iter().map(|&x| x as u64).product::<u64>() <= LIGHT_GRID_TEXELS || f >= 1 << 16 {
            return (d, f);
        }
        f *= 2;
    }
}

/// The dense atlas of texels `t` (0: 8-bit, 1: 16-bit; 32-bit volumes are always bricked).
pub fn dense_index(t: Texels) -> usize {
    usize::from(t != Texels::Byte)
}

/// The brick pool of texels `t` (0: 8-bit, 1: 16-bit, 2: 32-bit).
pub fn pool_index(t: Texels) -> usize {
    match t {
        Texels::Byte => 0,
        Texels::Half => 1,
        Texels::Float => 2,
    }
}

/// Slots stacked along z in one 3D texture: each slot's z offset, and the texture's extent
/// (the largest x and y, the summed z, at least 1 texel on every side).
#[derive(Clone, Copy, Debug)]
pub struct Stack {
    pub size: [u32; 3],
}

impl Default for Stack {
    fn default() -> Self {
        Self { size: [1, 1, 0] }
    }
}

impl Stack {
    /// Places a slot of `dims`; returns its z offset.
    pub fn push(&mut self, dims: [u32; 3]) -> u32 {
        let z = self.size[2];
        self.size[0] = self.size[0].max(dims[0]);
        self.size[1] = self.size[1].max(dims[1]);
        self.size[2] += dims[2];
        z
    }
    /// The texture extent (z at least 1).
    pub fn extent(&self) -> [u32; 3] {
        [self.size[0], self.size[1], self.size[2].max(1)]
    }
}
