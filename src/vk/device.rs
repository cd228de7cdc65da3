//! The GPU context: instance, validation messenger, physical and logical
//! device, the one graphics queue, the allocator and the deferred-deletion
//! list. Everything else holds an `Arc<Gpu>`, so the device outlives every
//! object created from it.
use crate::{Error, Result};
use ash::vk;
use gpu_allocator::vulkan::{Allocator, AllocatorCreateDesc};
use std::ffi::{c_void, CStr, CString};
use std::mem::ManuallyDrop;
use std::sync::atomic::{AtomicU32, AtomicU64, Ordering};
use std::sync::{Arc, Mutex, MutexGuard};

const VALIDATION_LAYER: &CStr = c"VK_LAYER_KHRONOS_validation";

/// Whether to load the Khronos validation layer.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Validation {
    Off,
    /// On if the layer is installed (tests).
    IfAvailable,
    /// On, and an error if the layer is missing (`--validation`).
    Required,
}

/// Set (non-empty; tools/test sets it), a test that asks for validation
/// where available fails where the layer is missing, so that "no
/// validation error" cannot pass because nothing validated.
pub const EXPECT_VALIDATION: &str = "VPLAB_EXPECT_VALIDATION";

/// Whether `EXPECT_VALIDATION` is set (non-empty).
pub fn validation_expected() -> bool {
    std::env::var_os(EXPECT_VALIDATION).is_some_and(|v| !v.is_empty())
}

/// Whether to load the layer: `option`, given whether it is installed and
/// whether `EXPECT_VALIDATION` is set.
pub fn validation_wanted(option: Validation, installed: bool, expected: bool) -> Result<bool> {
    match option {
        Validation::Off => Ok(false),
        Validation::IfAvailable if installed => Ok(true),
        Validation::IfAvailable if !expected => Ok(false),
        Validation::IfAvailable => Err(Error::Device(format!(
            "{EXPECT_VALIDATION} is set, but VK_LAYER_KHRONOS_validation is not installed (apt-get install vulkan-validationlayers)"
        ))),
        Validation::Required if installed => Ok(true),
        Validation::Required => Err(Error::Device(
            "--validation needs VK_LAYER_KHRONOS_validation, which is not installed (apt-get install vulkan-validationlayers)".into(),
        )),
    }
}

#[derive(Clone, Debug)]
pub struct GpuOptions {
    pub validation: Validation,
    /// `--device NAME|INDEX`: a substring of the device name, or an index into
    /// the enumeration order.
    pub device: Option<String>,
    /// Instance extensions a window surface needs (from `ash_window`);
    /// when non-empty the device also gets VK_KHR_swapchain.
    pub surface_extensions: &'static [*const std::ffi::c_char],
    /// Load RenderDoc before the instance (`--renderdoc-capture`).
    pub renderdoc: bool,
}

impl Default for GpuOptions {
    fn default() -> Self {
        GpuOptions { validation: Validation::Off, device: None, surface_extensions: &[], renderdoc: false }
    }
}

/// Counts of validation messages, filled in by the debug-utils callback.
#[derive(Default, Debug)]
pub struct MessageCounts {
    pub errors: AtomicU32,
    pub warnings: AtomicU32,
}

/// gpu-allocator's block sizes. A CPU device's memory is this process's,
/// and every block counts against its address-space limit at once: blocks
/// start at 16 MB (device) and 8 MB (host) and double, up to the defaults
/// of 256 and 64 MB, instead of starting there (a Cornell box render on
/// lavapipe mapped about 800 MB of address space with the defaults).
fn allocation_sizes(device: &DeviceInfo) -> gpu_allocator::AllocationSizes {
    const MB: u64 = 1 << 20;
    if !device.is_cpu() {
        return Default::default();
    }
    gpu_allocator::AllocationSizes::new(16 * MB, 8 * MB)
        .with_max_device_memblock_size(256 * MB)
        .with_max_host_memblock_size(64 * MB)
}

/// No driver loaded: missing packages, unless this process has too little
/// memory to load one (under `ulimit -v 200000` the loader finds "no
/// driver" when lavapipe cannot map itself).
fn no_vulkan(detail: String) -> Error {
    let limits = crate::memory::Limits::read();
    match limits.allowance() {
        Some(bytes) if bytes < 256_000_000 => Error::Memory(format!(
            "no Vulkan driver could be loaded ({detail}), and {}: too little to load one",
            limits.may_use()
        )),
        _ => Error::NoVulkan(detail),
    }
}

/// What the device is, for reports and timings.json.
#[derive(Clone, Debug, Default, serde::Serialize)]
pub struct DeviceInfo {
    pub index: usize,
    pub name: String,
    pub device_type: String,
    pub driver_name: String,
    pub driver_info: String,
    pub vulkan_version: String,
    pub timestamp_period_ns: f32,
    pub timestamp_valid_bits: u32,
    pub pipeline_statistics: bool,
    /// Whether compute-shader invocations are queried: not on lavapipe,
    /// whose queue thread (Mesa 22.3) crashes when a compute-statistics
    /// query spans a dispatch. Compute stages then report no statistics.
    pub compute_statistics: bool,
    pub validation: bool,
    /// Whether fragment shaders may write storage buffers (the VPL
    /// visibility rays' counters are written from the splats and the gather).
    #[serde(skip)]
    pub fragment_stores: bool,
}

/// llvmpipe (lavapipe, Mesa 22.3) ends every loop of a shader invocation
/// once all of its loops together have iterated this many times (gallivm's
/// LP_MAX_TGSI_LOOP_ITERATIONS, one limiter shared by every loop), and
/// carries on after them: a sum whose loops iterate more misses the rest of
/// its VPLs, silently (shaders/common/visibility.glsl counts such
/// invocations with rays: 50 of 3072 pixels lost up to 5 % of their light
/// summing 4096 texels with rays in one band).
pub const CPU_LOOP_ITERATIONS: u64 = 65535;

impl DeviceInfo {
    /// A CPU driver (lavapipe): its memory is this process's, and its
    /// timestamps measure CPU execution.
    pub fn is_cpu(&self) -> bool {
        self.device_type == type_name(vk::PhysicalDeviceType::CPU)
    }

    /// The most iterations all loops of one shader invocation may run
    /// together before the driver ends them (`CPU_LOOP_ITERATIONS` on a CPU
    /// driver); None where no limit is known.
    pub fn loop_iteration_limit(&self) -> Option<u64> {
        self.is_cpu().then_some(CPU_LOOP_ITERATIONS)
    }
}

type Deferred = Box<dyn FnOnce(&ash::Device, &mut Allocator) + Send>;

pub struct Gpu {
    /// RenderDoc, loaded before the instance when a capture was asked for.
    pub renderdoc: Option<crate::renderdoc::RenderDoc>,
    pub entry: ash::Entry,
    pub instance: ash::Instance,
    debug_instance: ash::ext::debug_utils::Instance,
    messenger: vk::DebugUtilsMessengerEXT,
    counts: Box<MessageCounts>,
    pub physical_device: vk::PhysicalDevice,
    pub device: ash::Device,
    pub debug: ash::ext::debug_utils::Device,
    pub queue: vk::Queue,
    pub queue_family: u32,
    pub info: DeviceInfo,
    pub limits: vk::PhysicalDeviceLimits,
    allocator: ManuallyDrop<Mutex<Allocator>>,
    /// Objects dropped while frames may still use them, tagged with the frame
    /// counter at the time; freed by `collect` once that frame has retired.
    deferred: Mutex<Vec<(u64, Deferred)>>,
    frame: AtomicU64,
}

unsafe extern "system" fn debug_callback(
    severity: vk::DebugUtilsMessageSeverityFlagsEXT,
    kind: vk::DebugUtilsMessageTypeFlagsEXT,
    data: *const vk::DebugUtilsMessengerCallbackDataEXT<'_>,
    user: *mut c_void,
) -> vk::Bool32 {
    // SAFETY: `user` is the `MessageCounts` boxed in `Gpu`, which outlives the
    // messenger; `data` is valid for the duration of the callback.
    let counts = &*(user as *const MessageCounts);
    let message = if data.is_null() || (*data).p_message.is_null() {
        std::borrow::Cow::Borrowed("(no message)")
    } else {
        CStr::from_ptr((*data).p_message).to_string_lossy()
    };
    let is_validation = kind.intersects(vk::DebugUtilsMessageTypeFlagsEXT::VALIDATION);
    let source = if is_validation { "validation" } else { "loader/driver" };
    if severity.contains(vk::DebugUtilsMessageSeverityFlagsEXT::ERROR) {
        counts.errors.fetch_add(1, Ordering::Relaxed);
        eprintln!("vulkan {source} error: {message}");
    } else if severity.contains(vk::DebugUtilsMessageSeverityFlagsEXT::WARNING) && is_validation {
        counts.warnings.fetch_add(1, Ordering::Relaxed);
        eprintln!("vulkan validation warning: {message}");
    }
    vk::FALSE
}

/// The layer's `enables` flag that makes synchronisation validation also
/// check hazards between command buffers and submissions at vkQueueSubmit.
const SYNC_QUEUE_SUBMIT: &str = "VALIDATION_CHECK_ENABLE_SYNCHRONIZATION_VALIDATION_QUEUE_SUBMIT";

/// Adds `SYNC_QUEUE_SUBMIT` to VK_LAYER_ENABLES (':'-separated, as the
/// layer splits it), keeping whatever the user set there.
///
/// An environment variable because nothing else reaches this flag on the
/// layer the project runs with (vulkan-validationlayers 1.3.239): it has no
/// VK_EXT_layer_settings, and VkValidationFeatureEnableEXT has no value for
/// it, only for synchronisation validation itself. The layer reads
/// VK_LAYER_ENABLES (or vk_layer_settings.txt) in vkCreateInstance, so
/// setting it here, before the first instance, gives tests and
/// `--validation` the check without any setup. Set once per process, behind a `Once`, so that concurrent
/// `Gpu::new` calls (tests sharing a process) do not write the environment
/// while another reads it for its instance.
fn enable_submit_time_sync_validation() {
    static ONCE: std::sync::Once = std::sync::Once::new();
    ONCE.call_once(|| {
        let current = std::env::var("VK_LAYER_ENABLES").unwrap_or_default();
        if !current.split(':').any(|flag| flag == SYNC_QUEUE_SUBMIT) {
            let value = if current.is_empty() { SYNC_QUEUE_SUBMIT.to_string() } else { format!("{current}:{SYNC_QUEUE_SUBMIT}") };
            std::env::set_var("VK_LAYER_ENABLES", value);
        }
    });
}

fn version_string(v: u32) -> String {
    format!("{}.{}.{}", vk::api_version_major(v), vk::api_version_minor(v), vk::api_version_patch(v))
}

fn cstr_field(raw: &[std::ffi::c_char]) -> String {
    // SAFETY: Vulkan guarantees these fixed-size strings are NUL-terminated.
    unsafe { CStr::from_ptr(raw.as_ptr()) }.to_string_lossy().into_owned()
}

fn type_rank(t: vk::PhysicalDeviceType) -> u32 {
    match t {
        vk::PhysicalDeviceType::DISCRETE_GPU => 0,
        vk::PhysicalDeviceType::INTEGRATED_GPU => 1,
        vk::PhysicalDeviceType::VIRTUAL_GPU => 2,
        vk::PhysicalDeviceType::CPU => 3,
        _ => 4,
    }
}

fn type_name(t: vk::PhysicalDeviceType) -> &'static str {
    match t {
        vk::PhysicalDeviceType::DISCRETE_GPU => "discrete",
        vk::PhysicalDeviceType::INTEGRATED_GPU => "integrated",
        vk::PhysicalDeviceType::VIRTUAL_GPU => "virtual",
        vk::PhysicalDeviceType::CPU => "cpu",
        _ => "other",
    }
}

impl Gpu {
    pub fn new(options: &GpuOptions) -> Result<Arc<Gpu>> {
        // RenderDoc hooks only instances created after it is loaded.
        let renderdoc = if options.renderdoc { Some(crate::renderdoc::RenderDoc::load()?) } else { None };
        // SAFETY: loading the system Vulkan loader; no other Vulkan state exists yet.
        let entry = unsafe { ash::Entry::load() }.map_err(|e| no_vulkan(e.to_string()))?;
        let layers = unsafe { entry.enumerate_instance_layer_properties() }?;
        let has_validation = layers.iter().any(|l| l.layer_name_as_c_str() == Ok(VALIDATION_LAYER));
        let validation = validation_wanted(options.validation, has_validation, validation_expected())?;
        if validation {
            enable_submit_time_sync_validation();
        }
        let app_name = c"vplab";
        let app =
            vk::ApplicationInfo::default().application_name(app_name).engine_name(app_name).api_version(vk::API_VERSION_1_2);
        let layer_ptrs: Vec<*const std::ffi::c_char> = if validation { vec![VALIDATION_LAYER.as_ptr()] } else { vec![] };
        let mut ext_ptrs = vec![ash::ext::debug_utils::NAME.as_ptr()];
        ext_ptrs.extend_from_slice(options.surface_extensions);
        // With validation, also check synchronisation (barriers derived by
        // `Image::transition`, hazards between frames in flight) within each
        // command buffer; `enable_submit_time_sync_validation` extends it
        // across submissions.
        let sync_validation = [vk::ValidationFeatureEnableEXT::SYNCHRONIZATION_VALIDATION];
        let mut features = vk::ValidationFeaturesEXT::default().enabled_validation_features(&sync_validation);
        if validation {
            ext_ptrs.push(ash::ext::validation_features::NAME.as_ptr());
        }
        let counts = Box::new(MessageCounts::default());
        let mut messenger_info = vk::DebugUtilsMessengerCreateInfoEXT::default()
            .message_severity(vk::DebugUtilsMessageSeverityFlagsEXT::ERROR | vk::DebugUtilsMessageSeverityFlagsEXT::WARNING)
            .message_type(
                vk::DebugUtilsMessageTypeFlagsEXT::GENERAL
                    | vk::DebugUtilsMessageTypeFlagsEXT::VALIDATION
                    | vk::DebugUtilsMessageTypeFlagsEXT::PERFORMANCE,
            )
            .pfn_user_callback(Some(debug_callback))
            .user_data(&*counts as *const MessageCounts as *mut c_void);
        let mut instance_info = vk::InstanceCreateInfo::default()
            .application_info(&app)
            .enabled_layer_names(&layer_ptrs)
            .enabled_extension_names(&ext_ptrs)
            .push_next(&mut messenger_info);
        if validation {
            instance_info = instance_info.push_next(&mut features);
        }
        let instance = unsafe { entry.create_instance(&instance_info, None) }.map_err(|e| match e {
            vk::Result::ERROR_INCOMPATIBLE_DRIVER | vk::Result::ERROR_INITIALIZATION_FAILED => {
                no_vulkan(format!("vkCreateInstance: {e}"))
            }
            vk::Result::ERROR_EXTENSION_NOT_PRESENT if !options.surface_extensions.is_empty() => Error::Device(
                "the Vulkan loader offers no window-surface extensions for this display (VK_KHR_surface and its platform's)"
                    .into(),
            ),
            e => Error::Vk(e),
        })?;
        let debug_instance = ash::ext::debug_utils::Instance::new(&entry, &instance);
        let messenger = unsafe { debug_instance.create_debug_utils_messenger(&messenger_info, None) }?;

        let physical = unsafe { instance.enumerate_physical_devices() }?;
        if physical.is_empty() {
            return Err(Error::NoVulkan("no Vulkan physical device found".into()));
        }
        let props: Vec<_> = physical.iter().map(|&p| unsafe { instance.get_physical_device_properties(p) }).collect();
        let index = match &options.device {
            Some(sel) => {
                if let Ok(i) = sel.parse::<usize>() {
                    if i >= physical.len() {
                        return Err(Error::arg(
                            "--device",
                            format!("index {i} out of range: {} device(s) found", physical.len()),
                        ));
                    }
                    i
                } else {
                    let needle = sel.to_lowercase();
                    props.iter().position(|p| cstr_field(&p.device_name).to_lowercase().contains(&needle)).ok_or_else(|| {
                        let names: Vec<_> = props.iter().map(|p| cstr_field(&p.device_name)).collect();
                        Error::arg("--device", format!("no device named '{sel}' (found: {})", names.join(", ")))
                    })?
                }
            }
            None => (0..physical.len()).min_by_key(|&i| (type_rank(props[i].device_type), i)).unwrap(),
        };
        let pd = physical[index];
        let p = &props[index];
        let families = unsafe { instance.get_physical_device_queue_family_properties(pd) };
        let queue_family = families
            .iter()
            .position(|f| {
                f.queue_flags.contains(vk::QueueFlags::GRAPHICS | vk::QueueFlags::COMPUTE) && f.timestamp_valid_bits > 0
            })
            .or_else(|| families.iter().position(|f| f.queue_flags.contains(vk::QueueFlags::GRAPHICS | vk::QueueFlags::COMPUTE)))
            .ok_or_else(|| Error::Device(format!("device {} has no graphics+compute queue", cstr_field(&p.device_name))))?
            as u32;
        let timestamp_valid_bits = families[queue_family as usize].timestamp_valid_bits;

        let supported = unsafe { instance.get_physical_device_features(pd) };
        let features = vk::PhysicalDeviceFeatures::default()
            .pipeline_statistics_query(supported.pipeline_statistics_query == vk::TRUE)
            .sampler_anisotropy(supported.sampler_anisotropy == vk::TRUE)
            .fragment_stores_and_atomics(supported.fragment_stores_and_atomics == vk::TRUE);
        let priorities = [1.0f32];
        let queue_info = [vk::DeviceQueueCreateInfo::default().queue_family_index(queue_family).queue_priorities(&priorities)];
        let device_exts = if options.surface_extensions.is_empty() { vec![] } else { vec![ash::khr::swapchain::NAME.as_ptr()] };
        let device_info = vk::DeviceCreateInfo::default()
            .queue_create_infos(&queue_info)
            .enabled_extension_names(&device_exts)
            .enabled_features(&features);
        let device = unsafe { instance.create_device(pd, &device_info, None) }?;
        let queue = unsafe { device.get_device_queue(queue_family, 0) };
        let debug = ash::ext::debug_utils::Device::new(&instance, &device);

        let mut driver = vk::PhysicalDeviceDriverProperties::default();
        let mut props2 = vk::PhysicalDeviceProperties2::default().push_next(&mut driver);
        unsafe { instance.get_physical_device_properties2(pd, &mut props2) };
        let info = DeviceInfo {
            index,
            name: cstr_field(&p.device_name),
            device_type: type_name(p.device_type).into(),
            driver_name: cstr_field(&driver.driver_name),
            driver_info: cstr_field(&driver.driver_info),
            vulkan_version: version_string(p.api_version),
            timestamp_period_ns: p.limits.timestamp_period,
            timestamp_valid_bits,
            pipeline_statistics: supported.pipeline_statistics_query == vk::TRUE,
            compute_statistics: supported.pipeline_statistics_query == vk::TRUE
                && driver.driver_id != vk::DriverId::MESA_LLVMPIPE,
            validation,
            fragment_stores: supported.fragment_stores_and_atomics == vk::TRUE,
        };
        let allocator = Allocator::new(&AllocatorCreateDesc {
            instance: instance.clone(),
            device: device.clone(),
            physical_device: pd,
            debug_settings: Default::default(),
            buffer_device_address: false,
            allocation_sizes: allocation_sizes(&info),
        })?;
        let gpu = Gpu {
            renderdoc,
            entry,
            instance,
            debug_instance,
            messenger,
            counts,
            physical_device: pd,
            device,
            debug,
            queue,
            queue_family,
            info,
            limits: p.limits,
            allocator: ManuallyDrop::new(Mutex::new(allocator)),
            deferred: Mutex::new(Vec::new()),
            frame: AtomicU64::new(0),
        };
        gpu.set_name(gpu.queue, "main_queue");
        gpu.set_name(gpu.device.handle(), &format!("device {}", gpu.info.name));
        Ok(Arc::new(gpu))
    }

    /// The size of the device's largest device-local memory heap, bytes.
    pub fn device_local_bytes(&self) -> u64 {
        // SAFETY: the physical device belongs to this instance.
        let props = unsafe { self.instance.get_physical_device_memory_properties(self.physical_device) };
        props.memory_heaps[..props.memory_heap_count as usize]
            .iter()
            .filter(|h| h.flags.contains(vk::MemoryHeapFlags::DEVICE_LOCAL))
            .map(|h| h.size)
            .max()
            .unwrap_or(0)
    }

    pub fn validation_errors(&self) -> u32 {
        self.counts.errors.load(Ordering::Relaxed)
    }
    pub fn validation_warnings(&self) -> u32 {
        self.counts.warnings.load(Ordering::Relaxed)
    }

    pub fn allocator(&self) -> MutexGuard<'_, Allocator> {
        self.allocator.lock().unwrap_or_else(|e| e.into_inner())
    }

    /// Names of the allocations still alive: empty at shutdown when nothing leaks.
    pub fn live_allocations(&self) -> Vec<String> {
        self.allocator().generate_report().allocations.into_iter().map(|a| a.name).collect()
    }

    /// Gives a Vulkan object a debug-utils name (shown by validation and RenderDoc).
    pub fn set_name<H: vk::Handle>(&self, handle: H, name: &str) {
        let name = CString::new(name).unwrap_or_else(|_| c"(invalid name)".into());
        let info = vk::DebugUtilsObjectNameInfoEXT::default().object_handle(handle).object_name(&name);
        // SAFETY: the handle belongs to this device; naming has no other effect.
        let _ = unsafe { self.debug.set_debug_utils_object_name(&info) };
    }

    /// The frame counter used to tag deferred deletions.
    pub fn current_frame(&self) -> u64 {
        self.frame.load(Ordering::Relaxed)
    }
    pub fn advance_frame(&self) -> u64 {
        self.frame.fetch_add(1, Ordering::Relaxed) + 1
    }

    /// Queues a destruction until the frames that might use the object have
    /// retired (see `collect`).
    pub fn defer(&self, f: impl FnOnce(&ash::Device, &mut Allocator) + Send + 'static) {
        let frame = self.current_frame();
        self.deferred.lock().unwrap_or_else(|e| e.into_inner()).push((frame, Box::new(f)));
    }

    /// Frees every deferred object queued at or before `retired_frame`.
    pub fn collect(&self, retired_frame: u64) {
        let ready: Vec<Deferred> = {
            let mut list = self.deferred.lock().unwrap_or_else(|e| e.into_inner());
            let (ready, keep): (Vec<_>, Vec<_>) = list.drain(..).partition(|(f, _)| *f <= retired_frame);
            *list = keep;
            ready.into_iter().map(|(_, d)| d).collect()
        };
        let mut alloc = self.allocator();
        for d in ready {
            d(&self.device, &mut alloc);
        }
    }

    /// Waits for the device to finish all work and frees everything deferred.
    pub fn wait_idle(&self) -> Result<()> {
        unsafe { self.device.device_wait_idle() }?;
        self.collect(u64::MAX);
        Ok(())
    }
}

impl Drop for Gpu {
    fn drop(&mut self) {
        // SAFETY: every object created from the device holds an Arc<Gpu>, so
        // none is alive now; the deferred list holds the last of them.
        unsafe {
            let _ = self.device.device_wait_idle();
            self.collect(u64::MAX);
            let leaks = self.live_allocations();
            if !leaks.is_empty() {
                eprintln!("vplab: GPU memory leaked at shutdown: {}", leaks.join(", "));
            }
            ManuallyDrop::drop(&mut self.allocator);
            self.device.destroy_device(None);
            self.debug_instance.destroy_debug_utils_messenger(self.messenger, None);
            self.instance.destroy_instance(None);
        }
    }
}

#[cfg(test)]
mod validation_tests {
    use super::*;

    #[test]
    fn a_missing_layer_fails_only_where_it_is_expected_or_required() {
        use Validation::*;
        assert!(!validation_wanted(Off, true, true).unwrap());
        assert!(validation_wanted(IfAvailable, true, false).unwrap());
        assert!(!validation_wanted(IfAvailable, false, false).unwrap());
        let e = validation_wanted(IfAvailable, false, true).unwrap_err().to_string();
        assert!(e.contains(EXPECT_VALIDATION) && e.contains("not installed"), "{e}");
        assert!(validation_wanted(Required, true, false).unwrap());
        assert!(validation_wanted(Required, false, false).is_err());
    }
}
