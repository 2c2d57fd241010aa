//! Opening a wgpu device. The renderer never does this itself: it takes a device and queue, so
//! tests, the viewer and the benchmark bring their own. This is the convenience for binaries.

use crate::GpuError;

/// A device and queue with the adapter they came from.
pub struct GpuContext {
    pub instance: wgpu::Instance,
    pub adapter: wgpu::Adapter,
    pub device: wgpu::Device,
    pub queue: wgpu::Queue,
}

/// Environment variable naming the adapter (case-insensitive substring of its name or backend).
pub const ADAPTER_ENV: &str = "VRT_ADAPTER";

/// Features vrt uses when the adapter has them; none is required.
pub fn wanted_features(adapter: &wgpu::Adapter) -> wgpu::Features {
    // FLOAT32_FILTERABLE: volumes of precision f32 (R32Float, filtered).
    let want = wgpu::Features::TIMESTAMP_QUERY | wgpu::Features::TIMESTAMP_QUERY_INSIDE_ENCODERS | wgpu::Features::FLOAT32_FILTERABLE;
    adapter.features() & want
}

/// One line describing an adapter: name, type, backend, driver.
pub fn describe_adapter(info: &wgpu::AdapterInfo) -> String {
    format!("{} ({:?}, {:?}, driver {} {})", info.name, info.device_type, info.backend, info.driver, info.driver_info)
}

/// Preference of an adapter: discrete GPU first, Vulkan/Metal/DX12 before GL (higher is better).
pub fn rank(info: &wgpu::AdapterInfo) -> i32 {
    let ty = match info.device_type {
        wgpu::DeviceType::DiscreteGpu => 40,
        wgpu::DeviceType::IntegratedGpu => 30,
        wgpu::DeviceType::VirtualGpu => 20,
        wgpu::DeviceType::Cpu => 10,
        wgpu::DeviceType::Other => 0,
    };
    let be = match info.backend {
        wgpu::Backend::Vulkan | wgpu::Backend::Metal | wgpu::Backend::Dx12 => 2,
        _ => 0,
    };
    ty + be
}

impl GpuContext {
    /// Lists the adapters wgpu can reach.
    pub fn adapters(instance: &wgpu::Instance) -> Vec<wgpu::Adapter> {
        pollster::block_on(instance.enumerate_adapters(wgpu::Backends::all()))
    }

    /// Opens a device. `wanted` (or else `$VRT_ADAPTER`) picks an adapter by a case-insensitive
    /// substring of its name or backend; otherwise the best ranked (discrete GPU on Vulkan first).
    pub fn new(wanted: Option<&str>) -> Result<Self, GpuError> {
        let instance = wgpu::Instance::new(wgpu::InstanceDescriptor::new_without_display_handle().with_env());
        let env = std::env::var(ADAPTER_ENV).ok().filter(|s| !s.is_empty());
        let wanted = wanted.map(str::to_string).or(env);
        let mut adapters = Self::adapters(&instance);
        if adapters.is_empty() {
            return Err(GpuError::NoAdapter(String::new()));
        }
        if let Some(w) = &wanted {
            let wl = w.to_lowercase();
            let avail = adapters.iter().map(|a| describe_adapter(&a.get_info())).collect::<Vec<_>>().join("; ");
            adapters.retain(|a| {
                let i = a.get_info();
                i.name.to_lowercase().contains(&wl) || format!("{:?}", i.backend).to_lowercase() == wl
            });
            if adapters.is_empty() {
                return Err(GpuError::AdapterNotFound { wanted: w.clone(), available: avail });
            }
        }
        adapters.sort_by_key(|a| -rank(&a.get_info()));
        let adapter = adapters.into_iter().next().expect("non-empty");
        let (device, queue) = Self::open(&adapter)?;
        Ok(Self { instance, adapter, device, queue })
    }

    /// Requests a device on `adapter` with the adapter's own limits and vrt's optional features.
    pub fn open(adapter: &wgpu::Adapter) -> Result<(wgpu::Device, wgpu::Queue), GpuError> {
        let desc = wgpu::DeviceDescriptor {
            label: Some("vrt"),
            required_features: wanted_features(adapter),
            required_limits: adapter.limits(),
            experimental_features: wgpu::ExperimentalFeatures::disabled(),
            memory_hints: wgpu::MemoryHints::Performance,
            trace: wgpu::Trace::Off,
        };
        let (device, queue) = pollster::block_on(adapter.request_device(&desc))
            .map_err(|e| GpuError::RequestDevice { adapter: describe_adapter(&adapter.get_info()), msg: e.to_string() })?;
        // wgpu's default uncaptured-error handler panics; record instead (a Renderer made on
        // this device installs its own record, see `gpu_error`).
        crate::gpu_error::DeviceHealth::install(&device).install_error_handler(&device);
        Ok((device, queue))
    }

    pub fn info(&self) -> wgpu::AdapterInfo {
        self.adapter.get_info()
    }
}
