//! The GPU profiler: per stage, a timestamp pair and a pipeline-statistics
//! query, in one query pool per frame in flight. Stages are allocated slots in
//! the order they are recorded, never numbered by hand.
use super::owned::{destroy_query_pool, Owned};
use super::{memory_barrier, Gpu};
use crate::Result;
use ash::vk;
use std::sync::Arc;

/// Most stages one frame records besides those per light: a profiler is
/// made for this many plus its frame's per-light stages (`Profiler::new`).
pub const MAX_STAGES: u32 = 64;

/// Pipeline statistics of one stage, in the order Vulkan returns them.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
pub struct PipelineStats {
    pub vertex_shader_invocations: u64,
    pub clipping_primitives: u64,
    pub fragment_shader_invocations: u64,
    pub compute_shader_invocations: u64,
}

/// Statistics of graphics stages. Compute invocations are counted in a pool
/// of their own, used only around compute stages and only where
/// `DeviceInfo::compute_statistics` says so: lavapipe 22.3 crashes when a
/// query counting compute invocations spans an indexed draw or a dispatch.
const GRAPHICS_STATS: vk::QueryPipelineStatisticFlags = vk::QueryPipelineStatisticFlags::from_raw(
    vk::QueryPipelineStatisticFlags::VERTEX_SHADER_INVOCATIONS.as_raw()
        | vk::QueryPipelineStatisticFlags::CLIPPING_PRIMITIVES.as_raw()
        | vk::QueryPipelineStatisticFlags::FRAGMENT_SHADER_INVOCATIONS.as_raw(),
);
const COMPUTE_STATS: vk::QueryPipelineStatisticFlags = vk::QueryPipelineStatisticFlags::COMPUTE_SHADER_INVOCATIONS;

/// What a stage runs: selects the statistics pool it is counted in.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum StageKind {
    Graphics,
    Compute,
}

/// One stage of one frame, as measured.
#[derive(Clone, Debug)]
pub struct StageSample {
    pub name: String,
    pub begin_ns: f64,
    pub end_ns: f64,
    pub stats: Option<PipelineStats>,
}

impl StageSample {
    pub fn ms(&self) -> f64 {
        (self.end_ns - self.begin_ns) * 1e-6
    }
}

struct Slot {
    timestamps: Owned<vk::QueryPool>,
    /// Graphics and compute statistics pools (absent without the feature).
    stats: Option<[Owned<vk::QueryPool>; 2]>,
    stages: Vec<(String, StageKind)>,
}

pub struct Profiler {
    gpu: Arc<Gpu>,
    slots: Vec<Slot>,
    current: usize,
    period_ns: f64,
    valid_mask: u64,
    /// A full barrier before each stage (`set_serialize`).
    serialize: bool,
    /// Stages one frame may record: its pools' size.
    max_stages: u32,
}

impl Profiler {
    /// Pools for `max_stages` stages a frame.
    pub fn new(gpu: &Arc<Gpu>, frames_in_flight: usize, max_stages: u32) -> Result<Profiler> {
        if gpu.info.timestamp_valid_bits == 0 {
            return Err(crate::Error::Device(format!(
                "device {} has no timestamp support on its graphics queue; vplab cannot time stages",
                gpu.info.name
            )));
        }
        let mut slots = Vec::new();
        for i in 0..frames_in_flight {
            let info = vk::QueryPoolCreateInfo::default().query_type(vk::QueryType::TIMESTAMP).query_count(2 * max_stages);
            let timestamps = Owned::new(
                gpu,
                unsafe { gpu.device.create_query_pool(&info, None) }?,
                &format!("profiler.timestamps[{i}]"),
                destroy_query_pool,
            );
            let stats_pool = |flags, label: &str| -> Result<Owned<vk::QueryPool>> {
                let info = vk::QueryPoolCreateInfo::default()
                    .query_type(vk::QueryType::PIPELINE_STATISTICS)
                    .query_count(max_stages)
                    .pipeline_statistics(flags);
                Ok(Owned::new(
                    gpu,
                    unsafe { gpu.device.create_query_pool(&info, None) }?,
                    &format!("profiler.{label}_statistics[{i}]"),
                    destroy_query_pool,
                ))
            };
            let stats = if gpu.info.pipeline_statistics {
                Some([stats_pool(GRAPHICS_STATS, "graphics")?, stats_pool(COMPUTE_STATS, "compute")?])
            } else {
                None
            };
            slots.push(Slot { timestamps, stats, stages: Vec::new() });
        }
        let bits = gpu.info.timestamp_valid_bits;
        Ok(Profiler {
            gpu: gpu.clone(),
            slots,
            current: 0,
            period_ns: gpu.info.timestamp_period_ns as f64,
            valid_mask: if bits >= 64 { u64::MAX } else { (1u64 << bits) - 1 },
            serialize: false,
            max_stages,
        })
    }

    /// Serialises the stages (`--serialize-stages`): from the next frame
    /// recorded, a full memory barrier (ALL_COMMANDS → ALL_COMMANDS, memory
    /// read and write) comes before each stage's first timestamp, so that no
    /// stage's work starts before the earlier stages' has finished, and each
    /// span is that stage's own cost. Off by default (see `begin_stage`).
    pub fn set_serialize(&mut self, on: bool) {
        self.serialize = on;
    }

    pub fn serializes(&self) -> bool {
        self.serialize
    }

    /// Starts recording frame slot `slot`: resets its queries.
    pub fn begin_frame(&mut self, cb: vk::CommandBuffer, slot: usize) {
        self.current = slot;
        let s = &mut self.slots[slot];
        s.stages.clear();
        unsafe {
            self.gpu.device.cmd_reset_query_pool(cb, s.timestamps.raw, 0, 2 * self.max_stages);
            for p in s.stats.iter().flatten() {
                self.gpu.device.cmd_reset_query_pool(cb, p.raw, 0, self.max_stages);
            }
        }
    }

    /// Whether stages of `kind` are counted (see `GRAPHICS_STATS`).
    fn counts(&self, kind: StageKind) -> bool {
        kind == StageKind::Graphics || self.gpu.info.compute_statistics
    }

    /// Opens a stage's timestamp and statistics scope; returns its slot.
    pub fn begin_stage(&mut self, cb: vk::CommandBuffer, name: &str, kind: StageKind) -> u32 {
        let counted = self.counts(kind);
        let s = &mut self.slots[self.current];
        let i = s.stages.len() as u32;
        assert!(i < self.max_stages, "more than the {} stages the profiler was made for in one frame", self.max_stages);
        s.stages.push((name.to_string(), kind));
        if self.serialize {
            // Outside the span: the wait for earlier work is not this stage's cost.
            let all = (vk::PipelineStageFlags::ALL_COMMANDS, vk::AccessFlags::MEMORY_READ | vk::AccessFlags::MEMORY_WRITE);
            memory_barrier(&self.gpu.device, cb, all, all);
        }
        unsafe {
            // BOTTOM_OF_PIPE at both ends: a stage's span starts when all
            // earlier work has finished, so spans tile the frame and no stage
            // is charged for the tail of the one before it (TOP_OF_PIPE would
            // be written as soon as the command is reached). A stage's time
            // includes its barriers. This is critical-path attribution: a
            // stage's work may start before its first timestamp, alongside
            // the earlier stages' (where its barriers let it), and that part
            // is in no span of its own, so its span is what it adds to the
            // frame past the earlier work, not its own cost. `set_serialize`
            // makes the span its own cost on GPUs that overlap stages.
            self.gpu.device.cmd_write_timestamp(cb, vk::PipelineStageFlags::BOTTOM_OF_PIPE, s.timestamps.raw, 2 * i);
            if let Some(pools) = s.stats.as_ref().filter(|_| counted) {
                self.gpu.device.cmd_begin_query(cb, pools[kind as usize].raw, i, vk::QueryControlFlags::empty());
            }
        }
        i
    }

    pub fn end_stage(&mut self, cb: vk::CommandBuffer, i: u32) {
        let s = &self.slots[self.current];
        let kind = s.stages[i as usize].1;
        unsafe {
            if let Some(pools) = s.stats.as_ref().filter(|_| self.counts(kind)) {
                self.gpu.device.cmd_end_query(cb, pools[kind as usize].raw, i);
            }
            self.gpu.device.cmd_write_timestamp(cb, vk::PipelineStageFlags::BOTTOM_OF_PIPE, s.timestamps.raw, 2 * i + 1);
        }
    }

    /// Reads the results of the frame recorded in `slot`, whose fence has
    /// signalled. Times are relative to the frame's first timestamp.
    pub fn resolve(&self, slot: usize) -> Result<Vec<StageSample>> {
        let s = &self.slots[slot];
        let n = s.stages.len();
        if n == 0 {
            return Ok(Vec::new());
        }
        let mut ticks = vec![0u64; 2 * n];
        unsafe {
            self.gpu.device.get_query_pool_results(
                s.timestamps.raw,
                0,
                &mut ticks,
                vk::QueryResultFlags::TYPE_64 | vk::QueryResultFlags::WAIT,
            )
        }?;
        // Only the queries a stage began are available: read them one by one.
        let mut stats = vec![None; n];
        if let Some(pools) = &s.stats {
            let flags = vk::QueryResultFlags::TYPE_64 | vk::QueryResultFlags::WAIT;
            for (i, (_, kind)) in s.stages.iter().enumerate() {
                if !self.counts(*kind) {
                    continue;
                }
                let pool = pools[*kind as usize].raw;
                stats[i] = Some(match kind {
                    StageKind::Graphics => {
                        let mut v = [[0u64; 3]];
                        unsafe { self.gpu.device.get_query_pool_results(pool, i as u32, &mut v, flags) }?;
                        PipelineStats {
                            vertex_shader_invocations: v[0][0],
                            clipping_primitives: v[0][1],
                            fragment_shader_invocations: v[0][2],
                            compute_shader_invocations: 0,
                        }
                    }
                    StageKind::Compute => {
                        let mut v = [0u64; 1];
                        unsafe { self.gpu.device.get_query_pool_results(pool, i as u32, &mut v, flags) }?;
                        PipelineStats { compute_shader_invocations: v[0], ..Default::default() }
                    }
                });
            }
        }
        let t0 = ticks[0] & self.valid_mask;
        let ns = |t: u64| ((t & self.valid_mask).wrapping_sub(t0) & self.valid_mask) as f64 * self.period_ns;
        Ok((0..n)
            .map(|i| StageSample {
                name: s.stages[i].0.clone(),
                begin_ns: ns(ticks[2 * i]),
                end_ns: ns(ticks[2 * i + 1]),
                stats: stats[i],
            })
            .collect())
    }
}
