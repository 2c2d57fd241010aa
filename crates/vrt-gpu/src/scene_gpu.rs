//! Scene upload (the thesis's "compile"): BVH buffers, triangles, instances, materials, lights,
//! the volume atlas, transfer-function LUTs, macrocells, and the shared `@group(0)` bind group.

use glam::{Mat3, Vec3};
use vrt_core::accel::SceneAccel;
use vrt_core::{Light, Scene, TransferFunction, Volume, VoxelData};

use crate::layout::*;
use crate::passes::macrocells::{MacrocellJob, MacrocellPass};
use crate::util::*;
use crate::GpuError;

/// Entries per transfer-function LUT.
pub const LUT_SIZE: usize = 1024;
/// Macrocell edge in voxels.
pub const MACROCELL: u32 = 8;

/// Where a volume lives in the atlas.
#[derive(Clone, Copy, Debug)]
pub struct AtlasSlot {
    pub z_offset: u32,
    pub dims: [u32; 3],
    /// data value = value_min + texel * value_range
    pub value_min: f32,
    pub value_range: f32,
}

/// Where a volume instance's precomputed AO lives in the AO atlas.
#[derive(Clone, Copy, Debug)]
pub struct AoSlot {
    pub z_offset: u32,
    pub dims: [u32; 3],
}

/// What the AO atlas was last built for: (radius, directions, steps, transfer generation).
pub type AoKey = (f32, u32, u32, u64);

/// AO grid of a volume: its resolution, halved per axis above 2^24 voxels (AO is smooth).
pub fn ao_dims(dims: [u32; 3]) -> [u32; 3] {
    let voxels: u64 = dims.iter().map(|&d| d as u64).product();
    if voxels > 1 << 24 {
        dims.map(|d| d.div_ceil(2))
    } else {
        dims
    }
}

/// Per-cell value range of each volume (with a one-voxel apron for trilinear support).
#[derive(Clone, Debug)]
pub struct MacrocellRanges {
    pub dims: [u32; 3],
    pub min_max: Vec<[f32; 2]>,
}

/// Everything the passes bind at `@group(0)`.
pub struct PreparedScene {
    pub accel: SceneAccel,
    pub layout: wgpu::BindGroupLayout,
    pub bind_group: wgpu::BindGroup,
    pub frame_buffer: wgpu::Buffer,
    pub volume_info: Vec<GpuVolumeInfo>,
    pub volume_info_buffer: wgpu::Buffer,
    pub lut_buffer: wgpu::Buffer,
    pub macrocell_buffer: wgpu::Buffer,
    pub atlas: wgpu::Texture,
    pub atlas_format: wgpu::TextureFormat,
    pub slots: Vec<Option<AtlasSlot>>,
    /// Per volume: macrocell grid dims and first cell in `minmax_buffer`.
    pub cells: Vec<Option<([u32; 3], u32)>>,
    pub minmax_buffer: wgpu::Buffer,
    pub atlas_view: wgpu::TextureView,
    pub lights: Vec<GpuLight>,
    pub light_buffer: wgpu::Buffer,
    pub mesh_instance_count: u32,
    pub volume_instance_count: u32,
    /// Bytes of GPU memory held by the scene (buffers and textures).
    pub gpu_bytes: u64,
    /// Bytes of the volume atlas alone.
    pub atlas_bytes: u64,
    /// Bytes of voxels at the stored precision (atlas without padding).
    pub voxel_bytes: u64,
    pub transfers: Vec<TransferFunction>,
    /// Scene volume index of each volume instance.
    pub instance_volume: Vec<usize>,
    /// Precomputed AO: atlas (R8Unorm occlusion) and per-instance slots; allocated when the scene
    /// is prepared with AO enabled (otherwise AO is ray-marched per sample).
    pub ao_atlas: wgpu::Texture,
    pub ao_slots: Vec<Option<AoSlot>>,
    pub ao_built: std::cell::Cell<Option<AoKey>>,
    /// Bumped on every transfer-function change (invalidates the AO atlas).
    pub transfer_generation: std::cell::Cell<u64>,
    /// Isosurface levels of every instance (`GpuVolumeInfo::iso_first`, `iso_count`) and the
    /// display each instance was prepared with.
    pub iso_levels: Vec<GpuIsoLevel>,
    pub displays: Vec<vrt_core::VolumeDisplay>,
    /// Some visible volume instance has isosurfaces or lit DVR (selects the primary pipeline).
    pub has_iso: bool,
}

pub fn scene_layout(device: &wgpu::Device) -> wgpu::BindGroupLayout {
    let mut e = vec![entry_uniform(0)];
    for b in 1..=9 {
        e.push(entry_storage(b, true));
    }
    e.push(entry_texture_3d(10));
    e.push(entry_sampler(11));
    e.push(entry_storage(12, true));
    e.push(entry_texture_3d(13));
    for b in 14..=18 {
        e.push(entry_storage(b, true));
    }
    device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor { label: Some("vrt scene"), entries: &e })
}

fn material_gpu(m: &vrt_core::Material) -> GpuMaterial {
    GpuMaterial {
        diffuse: [m.diffuse[0], m.diffuse[1], m.diffuse[2], m.opacity],
        specular: [m.specular[0], m.specular[1], m.specular[2], m.shininess],
        extra: [0.0; 4],
    }
}

pub fn light_gpu(l: &Light) -> GpuLight {
    match *l {
        Light::Directional { direction, color, intensity } => {
            let d = -direction.normalize();
            GpuLight { pos_dir: [d.x, d.y, d.z, 0.0], color: [color[0] * intensity, color[1] * intensity, color[2] * intensity, 0.0] }
        }
        Light::Point { position, color, intensity } => {
            GpuLight { pos_dir: [position.x, position.y, position.z, 1.0], color: [color[0] * intensity, color[1] * intensity, color[2] * intensity, 0.0] }
        }
    }
}

/// LUT of (rgb, sigma_ref = -ln(1 - alpha)) for a transfer function.
pub fn lut_entries(tf: &TransferFunction) -> Vec<[f32; 4]> {
    tf.lut(LUT_SIZE)
        .into_iter()
        .map(|c| {
            let a = c[3].clamp(0.0, 1.0 - 1e-6);
            // 0.0 - ln(1) is +0.0 (a bare negation would give -0.0).
            [c[0], c[1], c[2], 0.0 - (1.0 - a).ln()]
        })
        .collect()
}

/// Value range of the volume used for normalising texels, ignoring NaN/Inf.
fn value_range(v: &Volume) -> (f32, f32) {
    match v.data {
        VoxelData::U8(_) => (0.0, 255.0),
        _ => {
            let (lo, hi) = (v.stats.min, v.stats.max);
            (lo, if hi > lo { hi - lo } else { 1.0 })
        }
    }
}

/// CPU reference of the GPU `minmax_main` pass (in data values): macrocell value ranges
/// including a one-voxel apron (the support of trilinear samples). Used by tests and benches.
pub fn macrocell_ranges(v: &Volume) -> MacrocellRanges {
    let [nx, ny, nz] = v.dims;
    let mc = |n: u32| n.div_ceil(MACROCELL);
    let dims = [mc(nx), mc(ny), mc(nz)];
    let mut mm = vec![[f32::INFINITY, f32::NEG_INFINITY]; (dims[0] * dims[1] * dims[2]) as usize];
    // Per voxel: contribute to every cell whose apron covers it (cells c with c*M-1 <= i <= (c+1)*M).
    let cells = |i: u32, ncell: u32| {
        let lo = (i.saturating_sub(1)) / MACROCELL;
        let hi = ((i + 1) / MACROCELL).min(ncell - 1);
        lo..=hi
    };
    for z in 0..nz {
        for y in 0..ny {
            for x in 0..nx {
                let mut val = v.value(x, y, z);
                if !val.is_finite() {
                    val = v.stats.min;
                }
                for cz in cells(z, dims[2]) {
                    for cy in cells(y, dims[1]) {
                        for cx in cells(x, dims[0]) {
                            let e = &mut mm[(cx + dims[0] * (cy + dims[1] * cz)) as usize];
                            e[0] = e[0].min(val);
                            e[1] = e[1].max(val);
                        }
                    }
                }
            }
        }
    }
    MacrocellRanges { dims, min_max: mm }
}

/// CPU reference of the GPU `classify_main` pass.
/// Per macrocell, the largest LUT extinction (sigma per reference length) of any value in the
/// cell's range (padded by one LUT entry for linear filtering), as the f32 bits the GPU stores:
/// 0 = empty (skipped), otherwise it also bounds the cell's adaptive step.
pub fn classify(r: &MacrocellRanges, lut: &[[f32; 4]], tf: &TransferFunction) -> Vec<u32> {
    let (lo, hi) = tf.domain();
    let n = lut.len();
    // prefix max of LUT extinction per index range: brute force over the range (cells are few)
    r.min_max
        .iter()
        .map(|&[a, b]| {
            if a > b {
                return 0;
            }
            let to_idx = |v: f32| ((v - lo) / (hi - lo)).clamp(0.0, 1.0) * (n - 1) as f32;
            let i0 = (to_idx(a).floor() as usize).min(n - 1);
            let i1 = (to_idx(b).ceil() as usize).min(n - 1);
            lut[i0..=i1].iter().fold(0.0f32, |m, c| m.max(c[3])).to_bits()
        })
        .collect()
}

/// World length of the shortest voxel edge of a volume instance.
pub fn reference_length(v: &Volume, transform: &glam::Mat4) -> f32 {
    let l = Mat3::from_mat4(*transform) * v.axes;
    l.x_axis.length().min(l.y_axis.length()).min(l.z_axis.length())
}

impl PreparedScene {
    /// Validates, checks GPU limits and uploads the scene.
    pub fn new(device: &wgpu::Device, queue: &wgpu::Queue, scene: &Scene, mc_pass: &MacrocellPass) -> Result<Self, GpuError> {
        scene.validate()?;
        let limits = device.limits();
        let accel = SceneAccel::build(scene)?;

        // Materials: each mesh's, then instance overrides.
        let mut materials = Vec::new();
        let mut mat_base = Vec::new();
        for m in &scene.meshes {
            mat_base.push(materials.len() as u32);
            materials.extend(m.materials.iter().map(material_gpu));
        }
        let mut mesh_instances = accel.mesh_instances.clone();
        for gi in &mut mesh_instances {
            gi.flags = 0;
            if let Some(mo) = &scene.mesh_instances[gi.index as usize].material_override {
                materials.push(material_gpu(mo));
                gi.flags = materials.len() as u32; // override index + 1
            }
        }
        // Molecule instances: their representations' materials (the colour comes from each
        // primitive), and the first one's index in the instance flags.
        let mut molecule_material_base = vec![0u32; scene.molecule_instances.len()];
        for (i, mi) in scene.molecule_instances.iter().enumerate() {
            molecule_material_base[i] = materials.len() as u32;
            materials.extend(mi.representations.iter().map(|r| material_gpu(&r.material)));
        }
        if materials.len() as u64 >= vrt_core::accel::MOLECULE_INSTANCE_FLAG as u64 {
            return Err(GpuError::Limits(format!("{} materials do not fit the 31-bit material index", materials.len())));
        }
        // One instance array for both surface groups: mesh instances, then molecule instances
        // (the molecule TLAS's leaves are rebased past the mesh instances).
        for gi in &accel.molecule_instances {
            let mut gi = *gi;
            gi.flags = vrt_core::accel::MOLECULE_INSTANCE_FLAG | molecule_material_base[gi.index as usize];
            mesh_instances.push(gi);
        }
        // Per-triangle normals and material.
        let tri_attrs: Vec<[u32; 4]> = accel
            .triangles
            .iter()
            .map(|t| {
                let mesh = &scene.meshes[t.mesh as usize];
                let idx = mesh.indices[t.prim as usize];
                let n = idx.map(|i| oct_encode(mesh.normals[i as usize]));
                [n[0], n[1], n[2], mat_base[t.mesh as usize] + mesh.material_ids[t.prim as usize]]
            })
            .collect();
        let lights: Vec<GpuLight> = scene.lights.iter().map(light_gpu).collect();

        // Volume atlas: used volumes stacked along z, one format for all.
        let mut used = vec![false; scene.volumes.len()];
        for vi in scene.volume_instances.iter().filter(|v| v.visible) {
            used[vi.volume] = true;
        }
        let all_u8 = scene.volumes.iter().zip(&used).filter(|(_, u)| **u).all(|(v, _)| matches!(v.data, VoxelData::U8(_)));
        let format = if all_u8 { wgpu::TextureFormat::R8Unorm } else { wgpu::TextureFormat::R16Float };
        let texel = if all_u8 { 1u64 } else { 2 };
        let mut slots = vec![None; scene.volumes.len()];
        let (mut ax, mut ay, mut az) = (1u32, 1u32, 0u32);
        let max3d = limits.max_texture_dimension_3d;
        for (i, v) in scene.volumes.iter().enumerate() {
            if !used[i] {
                continue;
            }
            let [nx, ny, nz] = v.dims;
            if nx > max3d || ny > max3d || nz > max3d {
                return Err(GpuError::Limits(format!(
                    "volume {} is {nx}x{ny}x{nz} voxels but this GPU's largest 3D texture is {max3d} on a side; downsample or crop it",
                    v.name
                )));
            }
            if v.stats.nan_count + v.stats.inf_count == v.voxel_count() {
                return Err(GpuError::Scene(vrt_core::SceneError::Invalid(format!("volume {} has no finite value", v.name))));
            }
            let (vmin, vrange) = value_range(v);
            slots[i] = Some(AtlasSlot { z_offset: az, dims: v.dims, value_min: vmin, value_range: vrange });
            ax = ax.max(nx);
            ay = ay.max(ny);
            az += nz;
        }
        let az = az.max(1);
        if az > max3d {
            return Err(GpuError::Limits(format!(
                "the volumes stack to {az} slices in the atlas but this GPU's largest 3D texture is {max3d}; use fewer or smaller volumes"
            )));
        }
        let atlas_bytes = ax as u64 * ay as u64 * az as u64 * texel;
        let voxel_bytes: u64 = scene.volumes.iter().zip(&used).filter(|(_, u)| **u).map(|(v, _)| v.voxel_count() * texel).sum();
        let max_buf = limits.max_storage_buffer_binding_size;
        for (what, bytes) in [
            ("BVH nodes", (accel.nodes.len() * 80) as u64),
            ("triangles", (accel.triangles.len() * 48) as u64),
            ("molecule spheres", (accel.spheres.len() * 32) as u64),
            ("molecule cylinders", (accel.cylinders.len() * 48) as u64),
            ("molecule primitive references", (accel.prim_refs.len() * 4) as u64),
            ("surface instances", (mesh_instances.len() * 112) as u64),
        ] {
            if bytes > max_buf {
                return Err(GpuError::Limits(format!(
                    "{what} need {bytes} bytes but this GPU binds at most {max_buf} bytes per storage buffer; use a smaller mesh or molecule"
                )));
            }
        }
        let atlas_scope = crate::gpu_error::ErrorScope::push(device);
        let atlas = device.create_texture(&wgpu::TextureDescriptor {
            label: Some("volume atlas"),
            size: wgpu::Extent3d { width: ax, height: ay, depth_or_array_layers: az },
            mip_level_count: 1,
            sample_count: 1,
            dimension: wgpu::TextureDimension::D3,
            format,
            usage: wgpu::TextureUsages::TEXTURE_BINDING | wgpu::TextureUsages::COPY_DST,
            view_formats: &[],
        });
        for (i, v) in scene.volumes.iter().enumerate() {
            let Some(slot) = slots[i] else { continue };
            let bytes: Vec<u8> = match (&v.data, all_u8) {
                (VoxelData::U8(d), true) => d.clone(),
                _ => {
                    let mut out = Vec::with_capacity(v.data.len() * 2);
                    let inv = 1.0 / slot.value_range;
                    v.data.for_each(|x| {
                        let n = if x.is_finite() { ((x - slot.value_min) * inv).clamp(0.0, 1.0) } else { 0.0 };
                        out.extend_from_slice(&f32_to_f16(n).to_le_bytes());
                    });
                    out
                }
            };
            let [nx, ny, nz] = v.dims;
            queue.write_texture(
                wgpu::TexelCopyTextureInfo {
                    texture: &atlas,
                    mip_level: 0,
                    origin: wgpu::Origin3d { x: 0, y: 0, z: slot.z_offset },
                    aspect: wgpu::TextureAspect::All,
                },
                &bytes,
                wgpu::TexelCopyBufferLayout { offset: 0, bytes_per_row: Some(nx * texel as u32), rows_per_image: Some(ny) },
                wgpu::Extent3d { width: nx, height: ny, depth_or_array_layers: nz },
            );
        }

        atlas_scope.pop(|| format!("the volume atlas ({ax}x{ay}x{az} {format:?}, {}) and its upload", vrt_core::io::human_bytes(atlas_bytes)))?;

        // Per-volume macrocell grids (texel ranges computed on the GPU below).
        let mut cells_of = vec![None; scene.volumes.len()];
        let mut minmax_len = 0u32;
        for (i, v) in scene.volumes.iter().enumerate() {
            if used[i] {
                let d = v.dims.map(|n| n.div_ceil(MACROCELL));
                cells_of[i] = Some((d, minmax_len));
                minmax_len += d[0] * d[1] * d[2];
            }
        }
        // Per-instance volume info and LUTs; the cells (largest extinction, 0 = empty) are classified on the GPU below.
        let mut luts: Vec<[f32; 4]> = Vec::new();
        let mut cell_count = 0u32;
        let mut volume_info = vec![GpuVolumeInfo::default(); scene.volume_instances.len().max(1)];
        for (k, vi) in scene.volume_instances.iter().enumerate() {
            let Some(slot) = slots[vi.volume] else { continue };
            let v = &scene.volumes[vi.volume];
            let lut = instance_lut(&vi.transfer, &vi.display);
            let (lo, hi) = vi.transfer.domain();
            let (mc_dims, _) = cells_of[vi.volume].expect("used volume has cells");
            let info = volume_info_for(v, &slot, [ax, ay, az], vi, luts.len() as u32, cell_count, mc_dims, scene.settings.step_size, lo, hi);
            cell_count += mc_dims[0] * mc_dims[1] * mc_dims[2];
            luts.extend(lut);
            volume_info[k] = info;
        }
        let cells = vec![0u32; cell_count as usize];
        let iso_levels = crate::iso::upload_levels(scene, &slots, &mut volume_info, &mut materials, material_gpu);
        let clip_spaces = crate::clip::upload_clips(scene, &mut volume_info);
        // AO atlas: one slot per visible volume instance when AO is on at prepare time.
        let mut ao_slots = vec![None; scene.volume_instances.len()];
        let (mut bx, mut by, mut bz) = (1u32, 1u32, 0u32);
        if scene.settings.ao.enabled {
            for (k, vi) in scene.volume_instances.iter().enumerate() {
                if slots[vi.volume].is_none() {
                    continue;
                }
                let d = ao_dims(scene.volumes[vi.volume].dims);
                ao_slots[k] = Some(AoSlot { z_offset: bz, dims: d });
                bx = bx.max(d[0]);
                by = by.max(d[1]);
                bz += d[2];
            }
        }
        let bz = bz.max(1);
        if bz > max3d {
            return Err(GpuError::Limits(format!(
                "the AO volumes stack to {bz} slices but this GPU's largest 3D texture is {max3d}; turn AO off or use fewer volumes"
            )));
        }
        for (k, slot) in ao_slots.iter().enumerate() {
            if let Some(sl) = slot {
                let a = Vec3::new(bx as f32, by as f32, bz as f32);
                let d = Vec3::new(sl.dims[0] as f32, sl.dims[1] as f32, sl.dims[2] as f32);
                let off = Vec3::new(0.0, 0.0, sl.z_offset as f32);
                let info = &mut volume_info[k];
                info.ao_offset = (off / a).extend(0.0).into();
                info.ao_scale = (d / a).extend(0.0).into();
                info.ao_lo = ((off + Vec3::splat(0.5)) / a).extend(0.0).into();
                info.ao_hi = ((off + d - Vec3::splat(0.5)) / a).extend(0.0).into();
                info.mc_dims[3] = k as u32;
            }
        }
        crate::gpu_error::check_buffer_sizes(
            &limits,
            &[
                ("BVH nodes", (accel.nodes.len() * 80) as u64, "use a smaller mesh or fewer instances"),
                ("triangles", (accel.triangles.len() * 48) as u64, "use a smaller mesh"),
                ("triangle attributes", (tri_attrs.len() * 16) as u64, "use a smaller mesh"),
                ("mesh instances", (mesh_instances.len() * std::mem::size_of::<vrt_core::accel::GpuInstance>()) as u64, "use fewer mesh instances"),
                ("volume instances", (accel.volume_instances.len() * std::mem::size_of::<vrt_core::accel::GpuInstance>()) as u64, "use fewer volume instances"),
                ("materials", (materials.len() * std::mem::size_of::<GpuMaterial>()) as u64, "use fewer materials"),
                ("volume info", (volume_info.len() * std::mem::size_of::<GpuVolumeInfo>()) as u64, "use fewer volume instances"),
                ("transfer-function LUTs", (luts.len() * 16) as u64, "use fewer volume instances (each holds a 16 KiB LUT)"),
                ("macrocells", (cells.len() * 4) as u64, "use fewer or smaller volume instances"),
                ("macrocell ranges", (minmax_len as u64) * 8, "use fewer or smaller volumes"),
            ],
        )?;
        let upload_scope = crate::gpu_error::ErrorScope::push(device);
        let ao_atlas = device.create_texture(&wgpu::TextureDescriptor {
            label: Some("ao atlas"),
            size: wgpu::Extent3d { width: bx, height: by, depth_or_array_layers: bz },
            mip_level_count: 1,
            sample_count: 1,
            dimension: wgpu::TextureDimension::D3,
            format: wgpu::TextureFormat::R8Unorm,
            usage: wgpu::TextureUsages::TEXTURE_BINDING | wgpu::TextureUsages::COPY_DST | wgpu::TextureUsages::COPY_SRC,
            view_formats: &[],
        });
        let ao_bytes = bx as u64 * by as u64 * bz as u64;

        let frame_buffer = device.create_buffer(&wgpu::BufferDescriptor {
            label: Some("frame"),
            size: std::mem::size_of::<GpuFrame>() as u64,
            usage: wgpu::BufferUsages::UNIFORM | wgpu::BufferUsages::COPY_DST,
            mapped_at_creation: false,
        });
        let nodes = storage_buffer(device, "bvh nodes", &accel.nodes);
        let tris = storage_buffer(device, "triangles", &accel.triangles);
        let attrs = storage_buffer(device, "triangle attributes", &tri_attrs);
        let minst = storage_buffer(device, "mesh instances", &mesh_instances);
        let vinst = storage_buffer(device, "volume instances", &accel.volume_instances);
        let spheres = storage_buffer(device, "molecule spheres", &accel.spheres);
        let cylinders = storage_buffer(device, "molecule cylinders", &accel.cylinders);
        let prim_refs = storage_buffer(device, "molecule primitive references", &accel.prim_refs);
        if materials.is_empty() {
            materials.push(material_gpu(&Default::default()));
        }
        let mats = storage_buffer(device, "materials", &materials);
        let isos = storage_buffer(device, "isosurfaces", &iso_levels);
        let clips = storage_buffer(device, "clipping half-spaces", &clip_spaces);
        let lbuf = storage_buffer(device, "lights", &lights);
        let volume_info_buffer = storage_buffer(device, "volume info", &volume_info);
        let lut_buffer = storage_buffer(device, "luts", &luts);
        let macrocell_buffer = storage_buffer(device, "macrocells", &cells);
        let sampler = device.create_sampler(&wgpu::SamplerDescriptor {
            label: Some("linear clamp"),
            address_mode_u: wgpu::AddressMode::ClampToEdge,
            address_mode_v: wgpu::AddressMode::ClampToEdge,
            address_mode_w: wgpu::AddressMode::ClampToEdge,
            mag_filter: wgpu::FilterMode::Linear,
            min_filter: wgpu::FilterMode::Linear,
            mipmap_filter: wgpu::MipmapFilterMode::Nearest,
            ..Default::default()
        });
        let layout = scene_layout(device);
        let atlas_view = atlas.create_view(&Default::default());
        let minmax_buffer = storage_buffer(device, "macrocell ranges", &vec![[0f32; 2]; minmax_len as usize]);
        for (i, c) in cells_of.iter().enumerate() {
            if let (Some((d, base)), Some(slot)) = (c, slots[i]) {
                let job = MacrocellJob {
                    dims: [slot.dims[0], slot.dims[1], slot.dims[2], slot.z_offset],
                    mc_dims: [d[0], d[1], d[2], 0],
                    lut: [0.0; 4],
                    misc: [MACROCELL, *base, 0, 0],
                    iso_levels: [[0.0; 4]; 2],
                };
                mc_pass.run(device, queue, &atlas_view, &minmax_buffer, &lut_buffer, &macrocell_buffer, &job, false);
            }
        }
        for (k, vi) in scene.volume_instances.iter().enumerate() {
            if slots[vi.volume].is_some() {
                let job = classify_job(&volume_info[k], cells_of[vi.volume].expect("cells").1, &iso_levels);
                mc_pass.run(device, queue, &atlas_view, &minmax_buffer, &lut_buffer, &macrocell_buffer, &job, true);
            }
        }
        let ao_view = ao_atlas.create_view(&Default::default());
        let buffers = [&nodes, &tris, &attrs, &minst, &vinst, &mats, &lbuf, &volume_info_buffer, &lut_buffer];
        let mut entries: Vec<wgpu::BindGroupEntry> = vec![wgpu::BindGroupEntry { binding: 0, resource: frame_buffer.as_entire_binding() }];
        for (i, b) in buffers.iter().enumerate() {
            entries.push(wgpu::BindGroupEntry { binding: 1 + i as u32, resource: b.as_entire_binding() });
        }
        entries.push(wgpu::BindGroupEntry { binding: 10, resource: wgpu::BindingResource::TextureView(&atlas_view) });
        entries.push(wgpu::BindGroupEntry { binding: 11, resource: wgpu::BindingResource::Sampler(&sampler) });
        entries.push(wgpu::BindGroupEntry { binding: 12, resource: macrocell_buffer.as_entire_binding() });
        entries.push(wgpu::BindGroupEntry { binding: 13, resource: wgpu::BindingResource::TextureView(&ao_view) });
        entries.push(wgpu::BindGroupEntry { binding: 14, resource: spheres.as_entire_binding() });
        entries.push(wgpu::BindGroupEntry { binding: 15, resource: cylinders.as_entire_binding() });
        entries.push(wgpu::BindGroupEntry { binding: 16, resource: prim_refs.as_entire_binding() });
        entries.push(wgpu::BindGroupEntry { binding: 17, resource: isos.as_entire_binding() });
        entries.push(wgpu::BindGroupEntry { binding: 18, resource: clips.as_entire_binding() });
        let bind_group = device.create_bind_group(&wgpu::BindGroupDescriptor { label: Some("vrt scene"), layout: &layout, entries: &entries });
        upload_scope.pop(|| {
            format!(
                "the scene buffers ({} in all, AO atlas {bx}x{by}x{bz}) and the scene bind group",
                vrt_core::io::human_bytes(ao_bytes + (accel.nodes.len() * 80 + accel.triangles.len() * 64 + luts.len() * 16 + cells.len() * 4) as u64)
            )
        })?;
        let gpu_bytes = atlas_bytes
            + ao_bytes
            + minmax_buffer.size()
            + [
                &nodes,
                &tris,
                &attrs,
                &minst,
                &vinst,
                &mats,
                &lbuf,
                &volume_info_buffer,
                &lut_buffer,
                &macrocell_buffer,
                &frame_buffer,
                &spheres,
                &cylinders,
                &prim_refs,
                &isos,
                &clips,
            ]
            .iter()
            .map(|b| b.size())
            .sum::<u64>();
        Ok(Self {
            mesh_instance_count: accel.mesh_instances.len() as u32,
            volume_instance_count: accel.volume_instances.len() as u32,
            accel,
            layout,
            bind_group,
            frame_buffer,
            volume_info,
            volume_info_buffer,
            lut_buffer,
            macrocell_buffer,
            atlas,
            atlas_format: format,
            slots,
            cells: cells_of,
            minmax_buffer,
            atlas_view,
            lights,
            light_buffer: lbuf,
            gpu_bytes,
            atlas_bytes,
            voxel_bytes,
            transfers: scene.volume_instances.iter().map(|v| v.transfer.clone()).collect(),
            instance_volume: scene.volume_instances.iter().map(|v| v.volume).collect(),
            ao_atlas,
            ao_slots,
            ao_built: std::cell::Cell::new(None),
            transfer_generation: std::cell::Cell::new(0),
            iso_levels,
            displays: scene.volume_instances.iter().map(|v| v.display.clone()).collect(),
            has_iso: scene.volume_instances.iter().any(|v| v.visible && (!v.display.isosurfaces.is_empty() || v.display.lit)),
        })
    }
}

/// The LUT of an instance: its transfer function's, or all zero when its DVR is off (only
/// isosurfaces are drawn).
pub fn instance_lut(tf: &TransferFunction, display: &vrt_core::VolumeDisplay) -> Vec<[f32; 4]> {
    if display.dvr {
        lut_entries(tf)
    } else {
        vec![[0.0; 4]; LUT_SIZE]
    }
}

/// The classification job of a volume instance from its GPU info (and the scene's isosurface
/// levels: cells holding one of the instance's are classified dense).
pub fn classify_job(info: &GpuVolumeInfo, minmax_base: u32, iso_levels: &[GpuIsoLevel]) -> MacrocellJob {
    let (levels, n) = crate::iso::job_levels(iso_levels, info);
    MacrocellJob {
        iso_levels: levels,
        dims: [info.dims[0], info.dims[1], info.dims[2], 0],
        mc_dims: [info.mc_dims[0], info.mc_dims[1], info.mc_dims[2], info.dims[3]],
        lut: [info.atlas_scale[3], info.clamp_lo[3], info.atlas_offset[3], LUT_SIZE as f32],
        misc: [MACROCELL, minmax_base, n, 0],
    }
}

#[allow(clippy::too_many_arguments)]
fn volume_info_for(
    v: &Volume,
    slot: &AtlasSlot,
    atlas: [u32; 3],
    vi: &vrt_core::VolumeInstance,
    lut_base: u32,
    mc_base: u32,
    mc_dims: [u32; 3],
    step_fraction: f32,
    lo: f32,
    hi: f32,
) -> GpuVolumeInfo {
    let a = Vec3::new(atlas[0] as f32, atlas[1] as f32, atlas[2] as f32);
    let n = Vec3::new(slot.dims[0] as f32, slot.dims[1] as f32, slot.dims[2] as f32);
    let off = Vec3::new(0.0, 0.0, slot.z_offset as f32);
    let scale = n / a;
    let offset = off / a;
    let clamp_lo = (off + Vec3::splat(0.5)) / a;
    let clamp_hi = (off + n - Vec3::splat(0.5)) / a;
    // LUT coordinate from texel: data = vmin + texel * range; lc = (data - lo) / (hi - lo)
    let span = hi - lo;
    let lut_a = slot.value_range / span;
    let lut_b = (slot.value_min - lo) / span;
    let reference = reference_length(v, &vi.transform);
    GpuVolumeInfo {
        atlas_offset: [offset.x, offset.y, offset.z, lut_base as f32],
        atlas_scale: [scale.x, scale.y, scale.z, lut_a],
        clamp_lo: [clamp_lo.x, clamp_lo.y, clamp_lo.z, lut_b],
        clamp_hi: [clamp_hi.x, clamp_hi.y, clamp_hi.z, 1.0 / reference],
        dims: [slot.dims[0], slot.dims[1], slot.dims[2], mc_base],
        mc_dims: [mc_dims[0], mc_dims[1], mc_dims[2], NONE],
        step: [step_fraction * reference, 0.0, 0.0, 0.0],
        ao_offset: [0.0; 4],
        ao_scale: [0.0; 4],
        ao_lo: [0.0; 4],
        ao_hi: [0.0; 4],
        iso_first: 0,
        iso_count: 0,
        dvr: 1,
        lit: 0,
        clip_first: 0,
        clip_count: 0,
        pad: [0; 2],
    }
}
