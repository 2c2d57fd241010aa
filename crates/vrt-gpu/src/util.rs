//! Small wgpu helpers: buffers, bind-group layout entries, f16 conversion, read-back.

use wgpu::util::DeviceExt;

use crate::GpuError;

pub fn storage_buffer<T: bytemuck::Pod>(device: &wgpu::Device, label: &str, data: &[T]) -> wgpu::Buffer {
    // Zero-length storage bindings are invalid: keep at least one (zeroed) element.
    let bytes: &[u8] = bytemuck::cast_slice(data);
    let pad = vec![0u8; std::mem::size_of::<T>().max(16)];
    let contents = if bytes.is_empty() { &pad[..] } else { bytes };
    device.create_buffer_init(&wgpu::util::BufferInitDescriptor {
        label: Some(label),
        contents,
        usage: wgpu::BufferUsages::STORAGE | wgpu::BufferUsages::COPY_DST | wgpu::BufferUsages::COPY_SRC,
    })
}

pub fn entry_storage(binding: u32, read_only: bool) -> wgpu::BindGroupLayoutEntry {
    wgpu::BindGroupLayoutEntry {
        binding,
        visibility: wgpu::ShaderStages::COMPUTE,
        ty: wgpu::BindingType::Buffer { ty: wgpu::BufferBindingType::Storage { read_only }, has_dynamic_offset: false, min_binding_size: None },
        count: None,
    }
}

pub fn entry_uniform(binding: u32) -> wgpu::BindGroupLayoutEntry {
    wgpu::BindGroupLayoutEntry {
        binding,
        visibility: wgpu::ShaderStages::COMPUTE,
        ty: wgpu::BindingType::Buffer { ty: wgpu::BufferBindingType::Uniform, has_dynamic_offset: false, min_binding_size: None },
        count: None,
    }
}

pub fn entry_texture_3d(binding: u32) -> wgpu::BindGroupLayoutEntry {
    wgpu::BindGroupLayoutEntry {
        binding,
        visibility: wgpu::ShaderStages::COMPUTE,
        ty: wgpu::BindingType::Texture {
            sample_type: wgpu::TextureSampleType::Float { filterable: true },
            view_dimension: wgpu::TextureViewDimension::D3,
            multisampled: false,
        },
        count: None,
    }
}

pub fn entry_texture_2d_array(binding: u32) -> wgpu::BindGroupLayoutEntry {
    wgpu::BindGroupLayoutEntry {
        binding,
        visibility: wgpu::ShaderStages::COMPUTE,
        ty: wgpu::BindingType::Texture {
            sample_type: wgpu::TextureSampleType::Float { filterable: true },
            view_dimension: wgpu::TextureViewDimension::D2Array,
            multisampled: false,
        },
        count: None,
    }
}

pub fn entry_sampler(binding: u32) -> wgpu::BindGroupLayoutEntry {
    wgpu::BindGroupLayoutEntry {
        binding,
        visibility: wgpu::ShaderStages::COMPUTE,
        ty: wgpu::BindingType::Sampler(wgpu::SamplerBindingType::Filtering),
        count: None,
    }
}

pub fn entry_storage_texture(binding: u32, format: wgpu::TextureFormat, dim: wgpu::TextureViewDimension) -> wgpu::BindGroupLayoutEntry {
    wgpu::BindGroupLayoutEntry {
        binding,
        visibility: wgpu::ShaderStages::COMPUTE,
        ty: wgpu::BindingType::StorageTexture { access: wgpu::StorageTextureAccess::WriteOnly, format, view_dimension: dim },
        count: None,
    }
}

/// IEEE half from f32 (round to nearest even), for R16Float uploads.
pub use vrt_core::precision::f32_to_f16;

/// Copies a GPU buffer to the CPU (blocking).
pub fn read_buffer(device: &wgpu::Device, queue: &wgpu::Queue, src: &wgpu::Buffer, size: u64) -> Result<Vec<u8>, GpuError> {
    read_buffer_range(device, queue, src, 0, size, false)
}

/// Copies `size` bytes of `src` from `offset` to the CPU (blocking); with `clear`, the range is
/// zeroed on the GPU right after the copy, in the same submission (a read-and-reset counter or
/// feedback buffer).
pub fn read_buffer_range(device: &wgpu::Device, queue: &wgpu::Queue, src: &wgpu::Buffer, offset: u64, size: u64, clear: bool) -> Result<Vec<u8>, GpuError> {
    let staging = copy_to_staging(device, queue, src, offset, size, clear);
    let (tx, rx) = std::sync::mpsc::channel();
    staging.slice(..).map_async(wgpu::MapMode::Read, move |r| {
        let _ = tx.send(r);
    });
    device.poll(wgpu::PollType::wait_indefinitely()).map_err(|e| GpuError::Readback(e.to_string()))?;
    rx.recv().map_err(|e| GpuError::Readback(e.to_string()))?.map_err(|e| GpuError::Readback(e.to_string()))?;
    take_mapped(&staging)
}

/// Submits a copy of `size` bytes of `src` from `offset` into a new mappable staging buffer
/// (with `clear`, the range is zeroed on the GPU right after the copy, in the same submission).
fn copy_to_staging(device: &wgpu::Device, queue: &wgpu::Queue, src: &wgpu::Buffer, offset: u64, size: u64, clear: bool) -> wgpu::Buffer {
    let staging = device.create_buffer(&wgpu::BufferDescriptor {
        label: Some("readback"),
        size,
        usage: wgpu::BufferUsages::COPY_DST | wgpu::BufferUsages::MAP_READ,
        mapped_at_creation: false,
    });
    let mut enc = device.create_command_encoder(&wgpu::CommandEncoderDescriptor { label: Some("readback") });
    enc.copy_buffer_to_buffer(src, offset, &staging, 0, size);
    if clear {
        enc.clear_buffer(src, offset, Some(size));
    }
    queue.submit([enc.finish()]);
    staging
}

/// The bytes of a mapped staging buffer (then unmapped).
fn take_mapped(staging: &wgpu::Buffer) -> Result<Vec<u8>, GpuError> {
    let data = staging.slice(..).get_mapped_range().map_err(|e| GpuError::Readback(format!("{e:?}")))?.to_vec();
    staging.unmap();
    Ok(data)
}

/// Copies a GPU buffer to the CPU without blocking: resolves once the browser (or, natively,
/// a later `Device::poll`) has mapped the copy. The web build's readback (save PNG, the test
/// page's pixels), where [`read_buffer`] cannot wait.
pub async fn read_buffer_async(device: &wgpu::Device, queue: &wgpu::Queue, src: &wgpu::Buffer, size: u64) -> Result<Vec<u8>, GpuError> {
    let staging = copy_to_staging(device, queue, src, 0, size, false);
    let mapped = Callback::default();
    let done = mapped.clone();
    staging.slice(..).map_async(wgpu::MapMode::Read, move |r| done.set(r.map_err(|e| e.to_string())));
    mapped.await.map_err(GpuError::Readback)?;
    take_mapped(&staging)
}

/// A value that a callback delivers later (a `map_async` or `on_submitted_work_done` callback)
/// as a future: one clone goes into the callback, which [`Callback::set`]s it; the other is
/// awaited. Resolves once, with the value set.
pub struct Callback<T>(std::sync::Arc<std::sync::Mutex<CallbackState<T>>>);
type CallbackState<T> = (Option<T>, Option<std::task::Waker>);

impl<T> Default for Callback<T> {
    fn default() -> Self {
        Self(Default::default())
    }
}

impl<T> Clone for Callback<T> {
    fn clone(&self) -> Self {
        Self(self.0.clone())
    }
}

impl<T> Callback<T> {
    /// Delivers the value and wakes the task awaiting it.
    pub fn set(&self, v: T) {
        let mut s = self.0.lock().unwrap_or_else(|e| e.into_inner());
        s.0 = Some(v);
        if let Some(w) = s.1.take() {
            w.wake();
        }
    }
}

impl<T> std::future::Future for Callback<T> {
    type Output = T;
    fn poll(self: std::pin::Pin<&mut Self>, cx: &mut std::task::Context<'_>) -> std::task::Poll<T> {
        let mut s = self.0.lock().unwrap_or_else(|e| e.into_inner());
        match s.0.take() {
            Some(v) => std::task::Poll::Ready(v),
            None => {
                s.1 = Some(cx.waker().clone());
                std::task::Poll::Pending
            }
        }
    }
}

/// Whether `device` is a CPU adapter (lavapipe), where vrt works around the driver's shader
/// specialisations: the frame block as a storage buffer (`scene_gpu::bindings::FrameBlock`) and
/// texture sizes off the powers of two ([`npot_textures`]).
pub fn cpu_adapter(device: &wgpu::Device) -> bool {
    device.adapter_info().device_type == wgpu::DeviceType::Cpu
}

/// Whether textures on `device` get sizes that are not powers of two ([`npot`]): on CPU adapters.
/// Lavapipe compiles a shader variant per combination of its bound textures' power-of-two-ness
/// (each dimension of each texture and image), 40-60 s for the primary megakernel, so scenes and
/// resolutions that differ only in that would each compile it again; with every size off the
/// powers of two they share one variant.
pub fn npot_textures(device: &wgpu::Device) -> bool {
    cpu_adapter(device)
}

/// `d`, or the next size that is not a power of two (1 -> 3, 2^k -> 2^k + 1) where `max` allows.
pub fn npot(d: u32, max: u32) -> u32 {
    if !d.is_power_of_two() {
        return d;
    }
    let p = if d == 1 { 3 } else { d + 1 };
    if p <= max {
        p
    } else {
        d
    }
}

/// A sampled 3D texture written by copies (`extra`: further usages).
pub fn texture_3d(device: &wgpu::Device, label: &str, size: [u32; 3], format: wgpu::TextureFormat, extra: wgpu::TextureUsages) -> wgpu::Texture {
    device.create_texture(&wgpu::TextureDescriptor {
        label: Some(label),
        size: wgpu::Extent3d { width: size[0], height: size[1], depth_or_array_layers: size[2] },
        mip_level_count: 1,
        sample_count: 1,
        dimension: wgpu::TextureDimension::D3,
        format,
        usage: wgpu::TextureUsages::TEXTURE_BINDING | wgpu::TextureUsages::COPY_DST | extra,
        view_formats: &[],
    })
}

/// The renderer's sampler: trilinear, clamped to the edge texels.
pub fn linear_clamp_sampler(device: &wgpu::Device, label: &str) -> wgpu::Sampler {
    device.create_sampler(&wgpu::SamplerDescriptor {
        label: Some(label),
        address_mode_u: wgpu::AddressMode::ClampToEdge,
        address_mode_v: wgpu::AddressMode::ClampToEdge,
        address_mode_w: wgpu::AddressMode::ClampToEdge,
        mag_filter: wgpu::FilterMode::Linear,
        min_filter: wgpu::FilterMode::Linear,
        mipmap_filter: wgpu::MipmapFilterMode::Nearest,
        ..Default::default()
    })
}
