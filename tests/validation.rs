//! The validation messenger counts what the layer reports: a deliberate
//! misuse must raise the error count (else every "validation clean" check in
//! the suite would pass vacuously).
mod common;
use ash::vk;
use common::validated_gpu;
use vplab::vk::Gpu;

#[test]
fn a_deliberate_misuse_is_counted() {
    let gpu = validated_gpu();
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
    let gpu = validated_gpu();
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

/// Two fills of one buffer, each in a submission of its own, back to back
/// on the queue; with `barrier`, the second submission's command buffer
/// first waits for earlier transfer writes (a barrier's first scope covers
/// every command submitted before it, in earlier submissions too).
fn fill_twice_in_two_submissions(gpu: &std::sync::Arc<Gpu>, barrier: bool) {
    let buffer = vplab::vk::Buffer::new(
        gpu,
        "test.filled",
        256,
        vk::BufferUsageFlags::TRANSFER_DST,
        gpu_allocator::MemoryLocation::GpuOnly,
    )
    .unwrap();
    let mut ring = vplab::vk::FrameRing::new(gpu, "test.submissions", 2).unwrap();
    for slot in 0..2 {
        let cb = ring.begin(slot).unwrap();
        if slot == 1 && barrier {
            let transfer_write = (vk::PipelineStageFlags::TRANSFER, vk::AccessFlags::TRANSFER_WRITE);
            vplab::vk::memory_barrier(&gpu.device, cb, transfer_write, transfer_write);
        }
        unsafe { gpu.device.cmd_fill_buffer(cb, buffer.handle, 0, vk::WHOLE_SIZE, slot as u32) };
        // Submitted without waiting: nothing orders the two on the queue
        // but what the command buffers themselves record.
        ring.submit(slot, gpu.current_frame()).unwrap();
    }
    ring.wait(0).unwrap();
    ring.wait(1).unwrap();
}

#[test]
fn a_hazard_between_submissions_is_counted_and_a_barrier_clears_it() {
    let gpu = validated_gpu();
    if !gpu.info.validation {
        eprintln!("VK_LAYER_KHRONOS_validation is not installed: nothing to check");
        return;
    }
    // The control first: with the barrier, nothing is reported.
    fill_twice_in_two_submissions(&gpu, true);
    assert_eq!(gpu.validation_errors(), 0, "a barrier in the second submission still reported a hazard");
    // Without it, the second fill writes after the first with nothing
    // between them: SYNC-HAZARD-WRITE-AFTER-WRITE, which only the layer's
    // submit-time synchronisation validation sees (each command buffer
    // alone is clean).
    fill_twice_in_two_submissions(&gpu, false);
    assert!(gpu.validation_errors() >= 1, "the hazard between two submissions was not counted");
    gpu.wait_idle().unwrap();
}
