//! VPL-to-receiver visibility (`--vpl-visibility`, shaders/common/visibility.glsl):
//! what the estimators with visibility bind at set 2, and the shader
//! variant each compiles to (build.rs's VARIANTS).
//!
//! - `rays`: the ground truth's BVH (bindings 0-5, `TraceScene`) and the
//!   rays cast, counted on the GPU per stage (binding 6): zeroed at the
//!   start of every frame, copied to the frame slot's host-visible buffer
//!   after the upsample, read after the frame's fence.
//! - `ism`: the imperfect shadow maps (binding 0, a storage buffer), which
//!   the `ism` stage (passes/ism.rs) renders.
use crate::domain::VplVisibility;
use crate::scene::Scene;
use crate::timings::FrameRays;
use crate::trace::TraceScene;
use crate::vk::{memory_barrier, write_set, Buffer, DescriptorSets, Gpu, Resource, SetLayout};
use crate::Result;
use ash::vk;
use gpu_allocator::MemoryLocation;
use std::sync::Arc;

/// The stages whose rays are counted apart (VISIBILITY_STAGE_* of visibility.glsl).
pub const RAY_STAGES: [&str; 2] = ["lighting", "upsample"];
/// Counters per stage (VISIBILITY_SPREAD): each a 64-bit count in two words.
const SPREAD: usize = 32;
/// The stages' counters, then one of the rays not cast because an end was
/// not finite (VISIBILITY_NON_FINITE_SLOT), then one word: the invocations
/// whose estimator loops lavapipe cut short (VISIBILITY_CUT_SLOT).
const COUNT_WORDS: usize = RAY_STAGES.len() * SPREAD * 2 + 3;
const COUNT_BYTES: u64 = (COUNT_WORDS * 4) as u64;

/// Shader stages that read set 2: the gather's and the splats' fragment
/// shaders, the exhaustive sum and the upsample's recomputation.
const STAGES: vk::ShaderStageFlags =
    vk::ShaderStageFlags::from_raw(vk::ShaderStageFlags::FRAGMENT.as_raw() | vk::ShaderStageFlags::COMPUTE.as_raw());

/// Set 2 of the estimators with visibility.
pub struct Visibility {
    pub mode: VplVisibility,
    layout: SetLayout,
    set: DescriptorSets,
    /// Rays: the scene they traverse and the counters.
    rays: Option<RayCounters>,
    /// The BVH's specialization constants (bvh.glsl), for every stage that traces.
    constants: Vec<u32>,
}

struct RayCounters {
    trace: TraceScene,
    counts: Buffer,
    /// Per frame slot, the counters copied after its upsample.
    readback: Buffer,
}

impl Visibility {
    /// Shadow rays through `scene`'s BVH (built here, as the ground truth's),
    /// cast and counted from fragment shaders too where `from_fragments`.
    pub fn rays(gpu: &Arc<Gpu>, scene: &Scene, slots: usize, from_fragments: bool) -> Result<Visibility> {
        if from_fragments && !gpu.info.fragment_stores {
            return Err(crate::Error::Unsupported(
                "--vpl-visibility rays counts the gather's and the splats' rays from fragment shaders, and this device has no fragmentStoresAndAtomics (exhaustive counts from compute)"
                    .to_string(),
            ));
        }
        let trace = TraceScene::new(gpu, scene)?;
        let counts = Buffer::new(
            gpu,
            "visibility.rays",
            COUNT_BYTES,
            vk::BufferUsageFlags::STORAGE_BUFFER | vk::BufferUsageFlags::TRANSFER_DST | vk::BufferUsageFlags::TRANSFER_SRC,
            MemoryLocation::GpuOnly,
        )?;
        let readback = Buffer::new(
            gpu,
            "visibility.rays.readback",
            COUNT_BYTES * slots as u64,
            vk::BufferUsageFlags::TRANSFER_DST,
            MemoryLocation::GpuToCpu,
        )?;
        readback.write(0, &vec![0u32; (COUNT_BYTES as usize / 4) * slots]);
        let mut resources: Vec<(u32, Resource)> = trace.resources().iter().map(|&(b, r)| (b - 2, r)).collect();
        resources.push((6, Resource::Storage(counts.handle)));
        let constants = trace.specialization().to_vec();
        let (layout, set) = set_of(gpu, &resources)?;
        Ok(Visibility { mode: VplVisibility::Rays, layout, set, rays: Some(RayCounters { trace, counts, readback }), constants })
    }

    /// Imperfect shadow maps: `maps`, which the `ism` stage renders.
    pub fn ism(gpu: &Arc<Gpu>, maps: &Buffer) -> Result<Visibility> {
        let (layout, set) = set_of(gpu, &[(0, Resource::Storage(maps.handle))])?;
        Ok(Visibility { mode: VplVisibility::Ism, layout, set, rays: None, constants: Vec::new() })
    }

    /// The variant of `shader` ("gather.frag") with this visibility ("gather.rays.frag").
    pub fn shader(&self, shader: &str) -> String {
        let (stem, ext) = shader.rsplit_once('.').unwrap_or((shader, ""));
        format!("{stem}.{}.{ext}", self.mode.name())
    }

    pub fn layout(&self) -> &SetLayout {
        &self.layout
    }

    pub fn set(&self) -> vk::DescriptorSet {
        self.set.sets[0]
    }

    /// The specialization constants of the stages that bind this set.
    pub fn constants(&self) -> &[u32] {
        &self.constants
    }

    /// The BVH the rays traverse (None for imperfect shadow maps).
    pub fn trace_scene(&self) -> Option<&TraceScene> {
        self.rays.as_ref().map(|r| &r.trace)
    }

    /// Zeroes the ray counters before the frame's lighting (after the last
    /// frame's stages added to them and its copy read them).
    pub fn record_reset(&self, gpu: &Gpu, cb: vk::CommandBuffer) {
        let Some(r) = &self.rays else { return };
        use vk::{AccessFlags as A, PipelineStageFlags as S};
        let shaders = S::FRAGMENT_SHADER | S::COMPUTE_SHADER;
        memory_barrier(
            &gpu.device,
            cb,
            (shaders | S::TRANSFER, A::SHADER_WRITE | A::TRANSFER_READ),
            (S::TRANSFER, A::TRANSFER_WRITE),
        );
        // SAFETY: `cb` is recording outside a render pass; the range is the whole buffer.
        unsafe { gpu.device.cmd_fill_buffer(cb, r.counts.handle, 0, vk::WHOLE_SIZE, 0) };
        memory_barrier(&gpu.device, cb, (S::TRANSFER, A::TRANSFER_WRITE), (shaders, A::SHADER_READ | A::SHADER_WRITE));
    }

    /// Copies the counters to frame slot `slot`'s host-visible buffer, after
    /// the last stage that casts rays (the upsample).
    pub fn record_readback(&self, gpu: &Gpu, cb: vk::CommandBuffer, slot: usize) {
        let Some(r) = &self.rays else { return };
        use vk::{AccessFlags as A, PipelineStageFlags as S};
        let shaders = S::FRAGMENT_SHADER | S::COMPUTE_SHADER;
        memory_barrier(&gpu.device, cb, (shaders, A::SHADER_WRITE), (S::TRANSFER, A::TRANSFER_READ));
        let region = vk::BufferCopy { src_offset: 0, dst_offset: COUNT_BYTES * slot as u64, size: COUNT_BYTES };
        // SAFETY: `cb` is recording outside a render pass; both ranges lie in their buffers.
        unsafe { gpu.device.cmd_copy_buffer(cb, r.counts.handle, r.readback.handle, &[region]) };
        memory_barrier(&gpu.device, cb, (S::TRANSFER, A::TRANSFER_WRITE), (S::HOST, A::HOST_READ));
    }

    /// The rays of the frame last recorded in `slot`, read after its
    /// fence: cast per stage (RAY_STAGES), and those whose ends were not
    /// finite; None without rays.
    pub fn rays_cast(&self, slot: usize) -> Option<FrameRays> {
        let r = self.rays.as_ref()?;
        let bytes = &r.readback.read_bytes()[(COUNT_BYTES as usize) * slot..(COUNT_BYTES as usize) * (slot + 1)];
        let words: Vec<u64> = bytes.chunks_exact(4).map(|b| u32::from_le_bytes([b[0], b[1], b[2], b[3]]) as u64).collect();
        let count = |w: &[u64]| w.chunks_exact(2).map(|w| w[0] | w[1] << 32).sum();
        let stages = RAY_STAGES.len() * SPREAD * 2;
        Some(FrameRays {
            by_stage: std::array::from_fn(|stage| count(&words[2 * SPREAD * stage..2 * SPREAD * (stage + 1)])),
            non_finite_origins: count(&words[stages..stages + 2]),
            loops_cut: words[stages + 2],
        })
    }
}

fn set_of(gpu: &Arc<Gpu>, resources: &[(u32, Resource)]) -> Result<(SetLayout, DescriptorSets)> {
    let bindings: Vec<_> = resources.iter().map(|(b, r)| (*b, r.descriptor_type(), STAGES)).collect();
    let layout = SetLayout::new(gpu, "visibility.inputs_layout", &bindings)?;
    let set = DescriptorSets::new(gpu, "visibility.inputs", &layout, 1)?;
    write_set(gpu, set.sets[0], resources);
    Ok((layout, set))
}

/// timings.json's `visibility`: how the VPLs' visibility was evaluated (with
/// `ism`, the maps' parameters, `IsmLayout::parameters_json`) and, with
/// rays, how many the measured frames cast and how fast.
pub fn parameters_json(
    s: &crate::domain::Settings,
    t: &crate::timings::Timings,
    ism: Option<serde_json::Value>,
) -> serde_json::Value {
    let mode = s.vpl_visibility;
    let mut v = serde_json::json!({
        "mode": mode,
        "what": match mode {
            VplVisibility::None => "none: every VPL lights every receiver it faces (the thesis)",
            VplVisibility::Rays => "a shadow ray for every (receiver, VPL) pair whose kernel is positive, through the ground truth's BVH (any hit ends it; alpha masks honoured), between the two points each offset off its surface as the ground truth's rays",
            VplVisibility::Ism => "imperfect shadow maps (Ritschel et al. 2008): per VPL a paraboloid map of its hemisphere rendered from its own subset of points spread over the scene, holes filled by pull-push; a receiver is lit where it is no farther than the map's distance plus the bias: bias_fraction_of_diagonal × the diagonal + its distance × 4 × 2^level/map_size × tan(its angle to the VPL, at most 8), level: the pyramid level the texel's value came from",
        },
    });
    if let Some(ism) = ism {
        v["ism"] = ism;
    }
    if let Some(rays) = t.visibility_rays {
        let [lighting, upsample] = rays.last;
        let pixels = (s.indirect_width as u64 * s.indirect_height as u64).max(1);
        v["rays"] = serde_json::json!({
            "lighting": lighting,
            "upsample": upsample,
            "per_indirect_pixel": lighting as f64 / pixels as f64,
            "lighting_rays_per_second": rays.lighting_rays_per_second(),
            "measured_frames_lighting": rays.total[0],
            "measured_frames_upsample": rays.total[1],
            "non_finite_origins": rays.non_finite_origins,
            "loops_cut": rays.loops_cut,
            "counted": "on the GPU, where each ray is cast (one atomic add per invocation); lighting and upsample: the last measured frame's; lighting_rays_per_second: every measured frame's lighting rays over the same frames' lighting stages (gather, splat, exhaustive); non_finite_origins: over every measured frame, pairs whose ray was not cast because an end was not finite (0 unless a point or normal was); loops_cut: over every measured frame, invocations whose loop over VPLs the driver ended early (lavapipe ends every loop of an invocation after 65535 iterations of all of them together: their sums miss VPLs)",
        });
    }
    v
}
