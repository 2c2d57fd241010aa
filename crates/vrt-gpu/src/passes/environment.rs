//! The path tracer's environment light on the GPU (`shaders/lib/pt_env.wgsl`, bound as
//! @group(2)): the map as an Rgba32Float texture read with `textureLoad` (nearest, so no
//! FLOAT32_FILTERABLE is needed), its marginal and conditional CDFs as storage buffers, and an
//! [`EnvParams`] uniform. Without an environment every binding holds a minimal black stand-in.

use vrt_core::environment::{EnvironmentLight, EnvironmentSampler};
use vrt_core::Environment;
use wgpu::util::DeviceExt;

use crate::gpu_error::ErrorScope;
use crate::util::*;
use crate::GpuError;

pub use crate::jobs::{EnvParams, ENV_KIND_CONSTANT, ENV_KIND_MAP, ENV_KIND_NONE};

/// The environment's GPU resources and their bind group.
pub struct EnvironmentGpu {
    pub bind_group: wgpu::BindGroup,
    pub params: EnvParams,
    _texture: wgpu::Texture,
    _buffers: [wgpu::Buffer; 2],
}

impl EnvironmentGpu {
    /// The bind-group layout (PT's pipeline puts it at @group(2)).
    pub fn layout(device: &wgpu::Device) -> wgpu::BindGroupLayout {
        device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor { label: Some("environment"), entries: &Self::layout_entries() })
    }

    /// The parameters, the map (unfiltered), the CDFs (marginal, then conditional).
    pub fn layout_entries() -> Vec<wgpu::BindGroupLayoutEntry> {
        let texture = wgpu::BindGroupLayoutEntry {
            binding: 1,
            visibility: wgpu::ShaderStages::COMPUTE,
            ty: wgpu::BindingType::Texture {
                sample_type: wgpu::TextureSampleType::Float { filterable: false },
                view_dimension: wgpu::TextureViewDimension::D2,
                multisampled: false,
            },
            count: None,
        };
        vec![entry_uniform(0), texture, entry_storage(2, true)]
    }

    /// Loads `env` (a map file is read and its CDFs built here) and uploads it; `None`: black.
    pub fn new(device: &wgpu::Device, queue: &wgpu::Queue, layout: &wgpu::BindGroupLayout, env: Option<&Environment>) -> Result<Self, GpuError> {
        let light = env.map(Environment::resolve).transpose()?;
        Self::from_light(device, queue, layout, light.as_ref())
    }

    /// Uploads an environment already resolved on the CPU (tests build maps from texels).
    pub fn from_light(device: &wgpu::Device, queue: &wgpu::Queue, layout: &wgpu::BindGroupLayout, light: Option<&EnvironmentLight>) -> Result<Self, GpuError> {
        let mut params = EnvParams { constant: [0.0; 3], kind: ENV_KIND_NONE, intensity: 0.0, rotation: 0.0, width: 1, height: 1 };
        let black = [[0.0f32; 4]];
        let zeros = [0.0f32, 1.0];
        let (texels, marginal, conditional): (Vec<[f32; 4]>, &[f32], &[f32]) = match light {
            None => (black.to_vec(), &zeros, &zeros),
            Some(EnvironmentLight::Constant { radiance }) => {
                params.kind = ENV_KIND_CONSTANT;
                params.constant = *radiance;
                (black.to_vec(), &zeros, &zeros)
            }
            Some(EnvironmentLight::Map(s)) => {
                let s: &EnvironmentSampler = s;
                let max = device.limits().max_texture_dimension_2d;
                if s.map.width > max || s.map.height > max {
                    return Err(GpuError::Limits(format!(
                        "the environment map is {}x{}, above this GPU's 2D texture limit of {max}: downsample it",
                        s.map.width, s.map.height
                    )));
                }
                params = EnvParams {
                    constant: [0.0; 3],
                    kind: ENV_KIND_MAP,
                    intensity: s.intensity,
                    rotation: s.rotation,
                    width: s.map.width,
                    height: s.map.height,
                };
                (s.map.texels.iter().map(|t| [t[0], t[1], t[2], 0.0]).collect(), &s.marginal, &s.conditional)
            }
        };
        let scope = ErrorScope::push(device);
        let size = wgpu::Extent3d { width: params.width, height: params.height, depth_or_array_layers: 1 };
        let texture = device.create_texture(&wgpu::TextureDescriptor {
            label: Some("environment map"),
            size,
            mip_level_count: 1,
            sample_count: 1,
            dimension: wgpu::TextureDimension::D2,
            format: wgpu::TextureFormat::Rgba32Float,
            usage: wgpu::TextureUsages::TEXTURE_BINDING | wgpu::TextureUsages::COPY_DST,
            view_formats: &[],
        });
        queue.write_texture(
            wgpu::TexelCopyTextureInfo { texture: &texture, mip_level: 0, origin: wgpu::Origin3d::ZERO, aspect: wgpu::TextureAspect::All },
            bytemuck::cast_slice(&texels),
            wgpu::TexelCopyBufferLayout { offset: 0, bytes_per_row: Some(params.width * 16), rows_per_image: Some(params.height) },
            size,
        );
        let uniform = device.create_buffer_init(&wgpu::util::BufferInitDescriptor {
            label: Some("environment params"),
            contents: bytemuck::bytes_of(&params),
            usage: wgpu::BufferUsages::UNIFORM | wgpu::BufferUsages::COPY_DST,
        });
        // One binding: the marginal CDF (height + 1 entries), then the conditional ones
        // (`env_cdf` in shaders/lib/pt_env.wgsl).
        debug_assert_eq!(marginal.len(), params.height as usize + 1);
        let cdf: Vec<f32> = marginal.iter().chain(conditional).copied().collect();
        let cdf = storage_buffer(device, "environment cdfs", &cdf);
        let view = texture.create_view(&wgpu::TextureViewDescriptor::default());
        let bind_group = device.create_bind_group(&wgpu::BindGroupDescriptor {
            label: Some("environment"),
            layout,
            entries: &[
                wgpu::BindGroupEntry { binding: 0, resource: uniform.as_entire_binding() },
                wgpu::BindGroupEntry { binding: 1, resource: wgpu::BindingResource::TextureView(&view) },
                wgpu::BindGroupEntry { binding: 2, resource: cdf.as_entire_binding() },
            ],
        });
        scope.pop(|| format!("the environment ({}x{} texels, {} CDF entries)", params.width, params.height, cdf.size() / 4))?;
        Ok(Self { bind_group, params, _texture: texture, _buffers: [uniform, cdf] })
    }
}
