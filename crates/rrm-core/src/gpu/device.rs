//! Adapter and device selection: "auto" prefers a real GPU and falls back to lavapipe, "cpu"
//! forces lavapipe, anything else picks the adapter whose name contains it.

use crate::error::{Error, Result};
use std::sync::{Arc, Mutex};

/// An adapter as the user sees it.
#[derive(Debug, Clone, PartialEq)]
pub struct AdapterSummary {
    pub name: String,
    pub backend: String,
    pub device_type: String,
    pub driver: String,
}

impl From<&wgpu::AdapterInfo> for AdapterSummary {
    fn from(i: &wgpu::AdapterInfo) -> Self {
        AdapterSummary {
            name: i.name.clone(),
            backend: format!("{:?}", i.backend),
            device_type: format!("{:?}", i.device_type),
            driver: format!("{} {}", i.driver, i.driver_info).trim().to_string(),
        }
    }
}

#[derive(Clone)]
pub struct Gpu {
    pub device: wgpu::Device,
    pub queue: wgpu::Queue,
    pub info: wgpu::AdapterInfo,
    pub limits: wgpu::Limits,
    pub timestamps: bool,
    /// Ray queries and acceleration structures (`Traversal::Hardware`) are available.
    pub ray_queries: bool,
    /// 64-bit integers and their atomic max on storage buffers: reprojection scatters in one
    /// pass instead of two (shaders/reproject_scatter.wgsl).
    pub int64_atomics: bool,
    /// Subgroup operations in compute shaders: the subgroups' packet walk
    /// (shaders/common/mesh_subgroup.wgsl).
    pub subgroups: bool,
    /// Validation errors wgpu reported outside an error scope; checked after every frame so a
    /// failure becomes an `Error`, never a panic.
    errors: Arc<Mutex<Vec<String>>>,
    /// Why the device was lost (driver reset, `destroy()`), once it has been: every later call
    /// fails with it instead of reaching wgpu.
    lost: Arc<Mutex<Option<String>>>,
}

/// The instance settings every rrm device is made with (the viewer opens its window with them).
pub fn instance_descriptor() -> wgpu::InstanceDescriptor {
    let mut desc = wgpu::InstanceDescriptor::new_without_display_handle_from_env();
    desc.backends = wgpu::Backends::VULKAN;
    // Indirect-dispatch validation adds a pass before every indirect dispatch; our producers
    // never count more workgroups than the queue holds, so it is off unless asked for.
    if std::env::var_os("WGPU_VALIDATION_INDIRECT_CALL").is_none() {
        desc.flags
            .remove(wgpu::InstanceFlags::VALIDATION_INDIRECT_CALL);
    }
    if super::validation::enabled() {
        // DEBUG too: without it wgpu-hal does not ask for VK_EXT_debug_utils, and the layer's
        // messages never reach its messenger (nor this crate's logger).
        desc.flags |= wgpu::InstanceFlags::VALIDATION | wgpu::InstanceFlags::DEBUG;
    }
    desc
}

fn instance() -> wgpu::Instance {
    wgpu::Instance::new(instance_descriptor())
}

/// 64-bit atomic max needs 64-bit integers too.
const INT64_ATOMICS: wgpu::Features =
    wgpu::Features::SHADER_INT64.union(wgpu::Features::SHADER_INT64_ATOMIC_MIN_MAX);

/// The features and limits the renderer needs from `adapter`: timestamps, ray queries, 64-bit
/// atomic max and subgroup operations where it has them, and the adapter's own limits (the
/// defaults cap storage bindings at 128 MiB everywhere).
pub fn device_descriptor(adapter: &wgpu::Adapter) -> wgpu::DeviceDescriptor<'static> {
    let wanted = wgpu::Features::TIMESTAMP_QUERY
        | wgpu::Features::EXPERIMENTAL_RAY_QUERY
        | INT64_ATOMICS
        | wgpu::Features::SUBGROUP;
    let mut features = adapter.features() & wanted;
    if !features.contains(INT64_ATOMICS) {
        features.remove(INT64_ATOMICS);
    }
    let ray_queries = features.contains(wgpu::Features::EXPERIMENTAL_RAY_QUERY);
    wgpu::DeviceDescriptor {
        label: Some("rrm"),
        required_features: features,
        // Acceleration-structure limits included, where the adapter has ray queries.
        required_limits: adapter.limits(),
        // SAFETY: wgpu's ray queries are experimental (its docs: possible undefined behaviour
        // "when used incorrectly"). rrm builds each acceleration structure once from validated,
        // finite triangles and only reads it in ray queries; the hardware traversal is tested
        // against the WGSL one and the CPU oracle.
        experimental_features: if ray_queries {
            unsafe { wgpu::ExperimentalFeatures::enabled() }
        } else {
            wgpu::ExperimentalFeatures::disabled()
        },
        ..Default::default()
    }
}

/// Every Vulkan adapter on this machine.
pub fn adapters() -> Vec<AdapterSummary> {
    pollster::block_on(instance().enumerate_adapters(wgpu::Backends::VULKAN))
        .iter()
        .map(|a| AdapterSummary::from(&a.get_info()))
        .collect()
}

/// The adapter `selector` names: "auto", "cpu" or part of an adapter's name.
pub fn pick(all: Vec<wgpu::Adapter>, selector: &str) -> Result<wgpu::Adapter> {
    let names = || {
        all.iter()
            .map(|a| format!("'{}'", a.get_info().name))
            .collect::<Vec<_>>()
            .join(", ")
    };
    if all.is_empty() {
        return Err(Error::Device(
            "no Vulkan adapter found: install a GPU driver, or Mesa's lavapipe for the CPU \
             (apt-get install mesa-vulkan-drivers libvulkan1)"
                .into(),
        ));
    }
    let is_cpu = |a: &wgpu::Adapter| a.get_info().device_type == wgpu::DeviceType::Cpu;
    let env = std::env::var("WGPU_ADAPTER_NAME")
        .ok()
        .filter(|s| !s.is_empty());
    let sel = match (selector, env.as_deref()) {
        ("auto", Some(name)) => name.to_string(),
        _ => selector.to_string(),
    };
    let found = match sel.as_str() {
        "auto" => {
            let rank = |a: &wgpu::Adapter| match a.get_info().device_type {
                wgpu::DeviceType::DiscreteGpu => 0,
                wgpu::DeviceType::IntegratedGpu => 1,
                wgpu::DeviceType::VirtualGpu => 2,
                wgpu::DeviceType::Other => 3,
                wgpu::DeviceType::Cpu => 4,
            };
            let best = all.iter().map(rank).min();
            all.iter().position(|a| Some(rank(a)) == best)
        }
        "cpu" => all.iter().position(is_cpu),
        name => {
            let n = name.to_lowercase();
            all.iter()
                .position(|a| a.get_info().name.to_lowercase().contains(&n))
        }
    };
    match found {
        Some(i) => Ok(all.into_iter().nth(i).expect("index from position")),
        None if sel == "cpu" => Err(Error::Device(format!(
            "device='cpu' needs Mesa's lavapipe (apt-get install mesa-vulkan-drivers); adapters here: {}",
            names()
        ))),
        None => Err(Error::Device(format!(
            "no adapter matches '{sel}'; use 'auto', 'cpu' or part of one of: {}",
            names()
        ))),
    }
}

impl Gpu {
    pub fn open(selector: &str) -> Result<Gpu> {
        let inst = instance();
        let all = pollster::block_on(inst.enumerate_adapters(wgpu::Backends::VULKAN));
        let adapter = pick(all, selector)?;
        let info = adapter.get_info();
        let (device, queue) =
            pollster::block_on(adapter.request_device(&device_descriptor(&adapter)))
                .map_err(|e| Error::Device(format!("could not open '{}': {e}", info.name)))?;
        Ok(Gpu::from_device(&adapter, device, queue))
    }

    /// A `Gpu` on a device someone else opened (the viewer's, shared with egui-wgpu), which
    /// must have been made with [`device_descriptor`]'s features and limits.
    pub fn from_device(adapter: &wgpu::Adapter, device: wgpu::Device, queue: wgpu::Queue) -> Gpu {
        let errors = Arc::new(Mutex::new(Vec::new()));
        let sink = errors.clone();
        device.on_uncaptured_error(Arc::new(move |e: wgpu::Error| {
            sink.lock().expect("error sink").push(e.to_string());
        }));
        let info = adapter.get_info();
        let lost = Arc::new(Mutex::new(None));
        let why = lost.clone();
        let name = info.name.clone();
        device.set_device_lost_callback(move |reason, msg| {
            *why.lock().expect("lost flag") = Some(format!(
                "the GPU device '{name}' was lost ({reason:?}{}{msg}); make a new Renderer",
                if msg.is_empty() { "" } else { ": " }
            ));
        });
        let features = device.features();
        Gpu {
            info,
            limits: device.limits(),
            timestamps: features.contains(wgpu::Features::TIMESTAMP_QUERY),
            ray_queries: features.contains(wgpu::Features::EXPERIMENTAL_RAY_QUERY),
            int64_atomics: features.contains(INT64_ATOMICS),
            subgroups: features.contains(wgpu::Features::SUBGROUP),
            device,
            queue,
            errors,
            lost,
        }
    }

    /// Fails, naming the adapter, unless it traces through ray queries (`Traversal::Hardware`).
    pub fn require_ray_queries(&self) -> Result<()> {
        if self.ray_queries {
            return Ok(());
        }
        Err(Error::InvalidArgument(format!(
            "traversal 'hardware' needs ray queries, which '{}' does not offer: use 'stack', \
             'stackless' or 'wide'",
            self.info.name
        )))
    }

    /// Fails, naming the adapter, unless it has subgroup operations (`Traversal::Subgroup`).
    pub fn require_subgroups(&self) -> Result<()> {
        if self.subgroups {
            return Ok(());
        }
        Err(Error::InvalidArgument(format!(
            "traversal 'subgroup' needs subgroup operations, which '{}' does not offer: use \
             'packet', 'stack', 'stackless' or 'wide'",
            self.info.name
        )))
    }

    /// Whether `traversal` can run on this device (the hardware walk needs ray queries, the
    /// subgroup walk subgroup operations): a clear error where it cannot.
    pub fn require_traversal(&self, traversal: crate::bvh::Traversal) -> Result<()> {
        match traversal {
            crate::bvh::Traversal::Hardware => self.require_ray_queries(),
            crate::bvh::Traversal::Subgroup => self.require_subgroups(),
            _ => Ok(()),
        }
    }

    /// Fails once the device has been lost.
    pub fn alive(&self) -> Result<()> {
        match self.lost.lock().expect("lost flag").as_ref() {
            Some(why) => Err(Error::Device(why.clone())),
            None => Ok(()),
        }
    }

    /// Destroys the device, as a driver reset would lose it: for tests of that path.
    pub fn destroy(&self) {
        self.device.destroy();
    }

    /// Fails with the first wgpu error reported since the last call.
    pub fn take_error(&self) -> Result<()> {
        self.alive()?;
        if let Some(v) = super::validation::take() {
            return Err(Error::Device(format!("Vulkan validation: {v}")));
        }
        let mut errs = self.errors.lock().expect("error sink");
        if errs.is_empty() {
            Ok(())
        } else {
            let first = errs.remove(0);
            errs.clear();
            Err(Error::Device(format!("GPU error: {first}")))
        }
    }

    /// Blocks until all submitted work has finished.
    pub fn wait(&self) -> Result<()> {
        self.alive()?;
        self.device
            .poll(wgpu::PollType::wait_indefinitely())
            .map_err(|e| Error::Device(format!("waiting for the GPU failed: {e}")))?;
        self.take_error()
    }

    /// Copies `size` bytes of `src` back to the host through `staging` (MAP_READ).
    pub fn read_buffer(&self, staging: &wgpu::Buffer, size: u64) -> Result<Vec<u8>> {
        self.map_read(staging, size, |b| b.to_vec())
    }

    /// Maps the first `size` bytes of `staging` (MAP_READ) once the GPU is done with it and
    /// hands them to `f`, without copying them first.
    pub fn map_read<R>(
        &self,
        staging: &wgpu::Buffer,
        size: u64,
        f: impl FnOnce(&[u8]) -> R,
    ) -> Result<R> {
        self.map(staging, wgpu::MapMode::Read, size)?;
        let r = staging
            .get_mapped_range(0..size)
            .map_err(|e| Error::Device(format!("readback: {e}")))
            .map(|b| f(&b));
        staging.unmap();
        r
    }

    /// Maps the first `size` bytes of `upload` (MAP_WRITE) for `f` to fill, then unmaps it
    /// for a copy on the GPU: data goes to the device in one write, with no staging copy.
    pub fn map_write<R>(
        &self,
        upload: &wgpu::Buffer,
        size: u64,
        f: impl FnOnce(wgpu::WriteOnly<'_, [u8]>) -> R,
    ) -> Result<R> {
        self.map(upload, wgpu::MapMode::Write, size)?;
        let r = upload
            .get_mapped_range_mut(0..size)
            .map_err(|e| Error::Device(format!("upload: {e}")))
            .map(|mut b| f(b.slice(..)));
        upload.unmap();
        r
    }

    fn map(&self, buffer: &wgpu::Buffer, mode: wgpu::MapMode, size: u64) -> Result<()> {
        self.alive()?;
        let slot: Arc<Mutex<Option<std::result::Result<(), wgpu::BufferAsyncError>>>> =
            Arc::new(Mutex::new(None));
        let s = slot.clone();
        buffer.map_async(mode, 0..size, move |r| {
            *s.lock().expect("map slot") = Some(r);
        });
        self.wait()?;
        let mapped = slot.lock().expect("map slot").take();
        match mapped {
            Some(Ok(())) => Ok(()),
            other => Err(Error::Device(format!(
                "mapping a buffer for {mode:?} failed: {other:?}"
            ))),
        }
    }
}
