//! GPU timestamps around each pass, read back only when stats are asked for.

use crate::error::Result;
use crate::gpu::Gpu;

pub struct Timer {
    pub set: wgpu::QuerySet,
    resolve: wgpu::Buffer,
    readback: wgpu::Buffer,
    capacity: u32,
    period_ns: f64,
}

impl Timer {
    pub fn new(gpu: &Gpu, max_passes: u32) -> Option<Timer> {
        if !gpu.timestamps {
            return None;
        }
        let n = 2 * max_passes;
        let set = gpu.device.create_query_set(&wgpu::QuerySetDescriptor {
            label: Some("pass timestamps"),
            ty: wgpu::QueryType::Timestamp,
            count: n,
        });
        let size = u64::from(n) * 8;
        let resolve = gpu.device.create_buffer(&wgpu::BufferDescriptor {
            label: Some("timestamp resolve"),
            size,
            usage: wgpu::BufferUsages::QUERY_RESOLVE | wgpu::BufferUsages::COPY_SRC,
            mapped_at_creation: false,
        });
        let readback = super::buffers::readback_buffer(gpu, "timestamp readback", size);
        Some(Timer {
            set,
            resolve,
            readback,
            capacity: max_passes,
            period_ns: f64::from(gpu.queue.get_timestamp_period()),
        })
    }

    pub fn writes(&self, pass: u32) -> Option<wgpu::ComputePassTimestampWrites<'_>> {
        (pass < self.capacity).then_some(wgpu::ComputePassTimestampWrites {
            query_set: &self.set,
            beginning_of_pass_write_index: Some(2 * pass),
            end_of_pass_write_index: Some(2 * pass + 1),
        })
    }

    /// Records the copy of the first `passes` passes' timestamps for readback.
    pub fn resolve(&self, encoder: &mut wgpu::CommandEncoder, passes: u32) {
        let n = 2 * passes.min(self.capacity);
        if n == 0 {
            return;
        }
        encoder.resolve_query_set(&self.set, 0..n, &self.resolve, 0);
        encoder.copy_buffer_to_buffer(&self.resolve, 0, &self.readback, 0, u64::from(n) * 8);
    }

    /// Milliseconds of each of the first `passes` passes of the last frame.
    pub fn read_ms(&self, gpu: &Gpu, passes: u32) -> Result<Vec<f64>> {
        let n = 2 * passes.min(self.capacity);
        let bytes = gpu.read_buffer(&self.readback, u64::from(n) * 8)?;
        let ticks: Vec<u64> = bytemuck::pod_collect_to_vec(&bytes);
        Ok(ticks
            .chunks(2)
            .map(|p| p[1].saturating_sub(p[0]) as f64 * self.period_ns * 1e-6)
            .collect())
    }
}
