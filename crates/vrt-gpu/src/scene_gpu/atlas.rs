//! The volume atlases on the GPU: every used volume (one with a visible instance, or colouring
//! one) in one of two 3D textures by its precision: u8 and i8 volumes in an R8Unorm atlas (one
//! byte a voxel, exact), the others in an R16Float atlas of normalised values; dense volumes
//! stacked along z, bricked ones ([`crate::bricks`]) in a brick pool of that precision through
//! their page tables. Where each volume goes is the plan's ([`AtlasPlan`]); this uploads it.
//! Volumes are not edited in place (a change of voxels prepares the scene again).

use rayon::prelude::*;
use vrt_core::{Scene, VoxelData};

use crate::bricks::TexelMap;
use crate::error::GpuError;
use crate::gpu_error::ErrorScope;
use crate::plan::slots::{dense_index, pool_index};
use crate::plan::{AtlasPlan, AtlasSlot};
use crate::util::{storage_buffer, texture_3d};

pub struct VolumeAtlas {
    /// The 8-bit atlas (R8Unorm): u8 and i8 volumes, one byte a voxel, exact.
    pub texture: wgpu::Texture,
    pub view: wgpu::TextureView,
    /// The 16-bit atlas (R16Float of normalised values): u16, i16 and f32 volumes.
    pub texture16: wgpu::Texture,
    pub view16: wgpu::TextureView,
    /// The brick pools (8-bit, 16-bit, 32-bit: [`pool_index`]).
    pub pools: [wgpu::Texture; 3],
    pub pool_views: [wgpu::TextureView; 3],
    /// The page tables.
    /// The `pages` part of the packed scene tables ([`super::pack`]).
    pub pages: super::pack::Slot,
    /// Per page word: set by rays that needed a streamed brick that was not resident
    /// ([`crate::stream::Streamer::read_feedback`] reads and clears it).
    pub feedback: wgpu::Buffer,
}

impl VolumeAtlas {
    /// The view of the dense atlas a slot lives in.
    pub fn view_of(&self, slot: &AtlasSlot) -> &wgpu::TextureView {
        if dense_index(slot.texels) == 1 {
            &self.view16
        } else {
            &self.view
        }
    }

    /// Creates the atlases, pools and page table of `plan` and uploads `scene`'s voxels into them.
    /// `page_slot`: the `pages` part of the packed tables (`plan.pages.len()` words), written here.
    pub fn new(device: &wgpu::Device, queue: &wgpu::Queue, scene: &Scene, plan: &AtlasPlan, page_slot: super::pack::Slot) -> Result<Self, GpuError> {
        let AtlasPlan { slots, ext, grids, pool_layouts, pages, bytes, .. } = plan;
        let (ext, pool_layouts, bytes) = (*ext, *pool_layouts, *bytes);
        let scope = ErrorScope::push(device);
        let texture = texture_3d(device, "volume atlas (8-bit)", ext[0], wgpu::TextureFormat::R8Unorm, wgpu::TextureUsages::empty());
        let texture16 = texture_3d(device, "volume atlas (16-bit)", ext[1], wgpu::TextureFormat::R16Float, wgpu::TextureUsages::empty());
        // Without FLOAT32_FILTERABLE no volume is stored in 32 bits and the (1-texel) 32-bit
        // pool is an R16Float placeholder, which the filterable binding accepts.
        let format32 =
            if device.features().contains(wgpu::Features::FLOAT32_FILTERABLE) { wgpu::TextureFormat::R32Float } else { wgpu::TextureFormat::R16Float };
        let pools = [
            texture_3d(device, "brick pool (8-bit)", pool_layouts[0].size(), wgpu::TextureFormat::R8Unorm, wgpu::TextureUsages::empty()),
            texture_3d(device, "brick pool (16-bit)", pool_layouts[1].size(), wgpu::TextureFormat::R16Float, wgpu::TextureUsages::empty()),
            texture_3d(device, "brick pool (32-bit)", pool_layouts[2].size(), format32, wgpu::TextureUsages::empty()),
        ];
        page_slot.write(queue, 0, bytemuck::cast_slice(pages));
        let page_buffer = page_slot;
        let feedback = storage_buffer(device, "streamed brick feedback", &vec![0u32; pages.len().max(1)]);
        let mut staged = 0u64;
        for (i, v) in scene.volumes.iter().enumerate() {
            let Some(slot) = slots[i] else { continue };
            if let (Some(g), Some(br)) = (&grids[i], slot.bricks) {
                // Resident bricks, in parallel chunks; submitted every 256 MiB so that the
                // staging memory stays bounded.
                let map = TexelMap::stored(v, slot.texels);
                let layout = pool_layouts[pool_index(slot.texels)];
                let resident: Vec<usize> = (0..g.count()).filter(|&b| g.resident[b]).collect();
                let p = layout.p;
                for chunk in resident.chunks(64) {
                    let texels: Vec<Vec<u8>> = chunk.par_iter().map(|&b| g.brick_texels(v, &map, b)).collect();
                    for (&b, t) in chunk.iter().zip(&texels) {
                        let o = layout.origin(pages[br.page_first as usize + b]);
                        queue.write_texture(
                            wgpu::TexelCopyTextureInfo {
                                texture: &pools[pool_index(slot.texels)],
                                mip_level: 0,
                                origin: wgpu::Origin3d { x: o[0], y: o[1], z: o[2] },
                                aspect: wgpu::TextureAspect::All,
                            },
                            t,
                            wgpu::TexelCopyBufferLayout { offset: 0, bytes_per_row: Some(p * map.bpp() as u32), rows_per_image: Some(p) },
                            wgpu::Extent3d { width: p, height: p, depth_or_array_layers: p },
                        );
                        staged += t.len() as u64;
                    }
                    if staged > 256 << 20 {
                        queue.submit([]);
                        staged = 0;
                    }
                }
                continue;
            }
            // In slabs of z of at most 64 MiB, each converted as it is written (no copy of the
            // whole volume) and submitted, so that staging memory stays bounded.
            let map = TexelMap::stored(v, slot.texels);
            let [nx, ny, nz] = v.dims;
            let plane = nx as u64 * ny as u64;
            let slab = ((64u64 << 20) / (plane * map.bpp())).clamp(1, nz as u64) as u32;
            let mut z0 = 0;
            while z0 < nz {
                let dz = slab.min(nz - z0);
                let range = (plane * z0 as u64) as usize..(plane * (z0 + dz) as u64) as usize;
                let bytes: std::borrow::Cow<[u8]> = match &v.data {
                    VoxelData::U8(d) => std::borrow::Cow::Borrowed(&d[range]),
                    _ => std::borrow::Cow::Owned(map.texel_bytes(&v.data, range)),
                };
                queue.write_texture(
                    wgpu::TexelCopyTextureInfo {
                        texture: if dense_index(slot.texels) == 1 { &texture16 } else { &texture },
                        mip_level: 0,
                        origin: wgpu::Origin3d { x: 0, y: 0, z: slot.z_offset + z0 },
                        aspect: wgpu::TextureAspect::All,
                    },
                    &bytes,
                    wgpu::TexelCopyBufferLayout { offset: 0, bytes_per_row: Some(nx * map.bpp() as u32), rows_per_image: Some(ny) },
                    wgpu::Extent3d { width: nx, height: ny, depth_or_array_layers: dz },
                );
                staged += bytes.len() as u64;
                if staged > 256 << 20 {
                    queue.submit([]);
                    staged = 0;
                }
                z0 += dz;
            }
        }
        scope.pop(|| {
            format!(
                "the volume atlases ({}x{}x{} R8Unorm, {}x{}x{} R16Float, brick pools {:?}, {:?} and {:?}, {}) and their upload",
                ext[0][0],
                ext[0][1],
                ext[0][2],
                ext[1][0],
                ext[1][1],
                ext[1][2],
                pool_layouts[0].size(),
                pool_layouts[1].size(),
                pool_layouts[2].size(),
                vrt_core::io::human_bytes(bytes)
            )
        })?;
        let view = texture.create_view(&Default::default());
        let view16 = texture16.create_view(&Default::default());
        let pool_views = [pools[0].create_view(&Default::default()), pools[1].create_view(&Default::default()), pools[2].create_view(&Default::default())];
        Ok(Self { texture, view, texture16, view16, pools, pool_views, pages: page_buffer, feedback })
    }
}
