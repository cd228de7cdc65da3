//! The validation messenger counts what the layer reports: a deliberate
//! misuse must raise the error count (else every "validation clean" check in
//! the suite would pass vacuously).
use ash::vk;
use vplab::vk::{Gpu, GpuOptions, Validation};

#[test]
fn a_deliberate_misuse_is_counted() {
    let gpu = Gpu::new(&GpuOptions { validation: Validation::IfAvailable, device: None, ..Default::default() }).unwrap();
    if !gpu.info.validation {
        eprintln!("VK_LAYER_KHRONOS_validation is not installed: nothing to check");
        return;
    }
    assert_eq!(gpu.validation_errors(), 0);
    // VUID-VkBufferCreateInfo-size-00912: size must be greater than 0.
    let info = vk::BufferCreateInfo::default().size(0).usage(vk::BufferUsageFlags::UNIFORM_BUFFER);
    let buffer = unsafe { gpu.device.create_buffer(&info, None) };
    if let Ok(b) = buffer {
        unsafe { gpu.device.destroy_buffer(b, None) };
    }
    assert!(gpu.validation_errors() >= 1, "the misuse was not counted");
}

#[test]
fn nothing_leaks_and_the_device_is_described() {
    let gpu = Gpu::new(&GpuOptions { validation: Validation::IfAvailable, device: None, ..Default::default() }).unwrap();
    assert!(!gpu.info.name.is_empty());
    assert!(gpu.info.timestamp_valid_bits > 0, "timestamps are needed for profiling");
    {
        let _b = vplab::vk::Buffer::new(
            &gpu,
            "test.buffer",
            256,
            vk::BufferUsageFlags::STORAGE_BUFFER,
            gpu_allocator::MemoryLocation::GpuOnly,
        )
        .unwrap();
        assert_eq!(gpu.live_allocations(), vec!["test.buffer".to_string()]);
    }
    gpu.wait_idle().unwrap();
    assert!(gpu.live_allocations().is_empty());
    assert_eq!(gpu.validation_errors(), 0);
}
