//! GPU timestamps around passes (when the adapter has TIMESTAMP_QUERY).

use crate::util::read_buffer;
use crate::GpuError;

pub struct GpuTimer {
    pub query_set: wgpu::QuerySet,
    pub resolve: wgpu::Buffer,
    pub period_ns: f32,
}

impl GpuTimer {
    /// `None` when the device lacks timestamp queries.
    pub fn new(device: &wgpu::Device, queue: &wgpu::Queue) -> Option<Self> {
        if !device.features().contains(wgpu::Features::TIMESTAMP_QUERY) {
            return None;
        }
        let query_set = device.create_query_set(&wgpu::QuerySetDescriptor { label: Some("timestamps"), ty: wgpu::QueryType::Timestamp, count: 2 });
        let resolve = device.create_buffer(&wgpu::BufferDescriptor {
            label: Some("timestamp resolve"),
            size: 16,
            usage: wgpu::BufferUsages::QUERY_RESOLVE | wgpu::BufferUsages::COPY_SRC,
            mapped_at_creation: false,
        });
        Some(Self { query_set, resolve, period_ns: queue.get_timestamp_period() })
    }

    pub fn writes(&self) -> wgpu::ComputePassTimestampWrites<'_> {
        wgpu::ComputePassTimestampWrites { query_set: &self.query_set, beginning_of_pass_write_index: Some(0), end_of_pass_write_index: Some(1) }
    }

    pub fn resolve(&self, enc: &mut wgpu::CommandEncoder) {
        enc.resolve_query_set(&self.query_set, 0..2, &self.resolve, 0);
    }

    /// Milliseconds between the two timestamps of the last resolved frame (blocking read).
    pub fn read_ms(&self, device: &wgpu::Device, queue: &wgpu::Queue) -> Result<f64, GpuError> {
        let b = read_buffer(device, queue, &self.resolve, 16)?;
        let t: &[u64] = bytemuck::cast_slice(&b);
        Ok(t[1].saturating_sub(t[0]) as f64 * self.period_ns as f64 * 1e-6)
    }
}
