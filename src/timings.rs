//! Turning stage samples into timings.json (SPEC §2, §5): per stage the
//! median, min and max over the measured frames, pipeline statistics, and
//! the frame, indirect and thesis spans measured per frame.
//!
//! Frames are summarised as they retire (`TimingsAccumulator`), in memory
//! that does not grow with the run: a 100,000-frame render holds what a
//! 4,096-frame one does. Min, max and count are exact; medians are exact up
//! to `EXACT_MEDIAN_VALUES` frames and within `MEDIAN_RESOLUTION` beyond.
use crate::vk::{DeviceInfo, PipelineStats, StageSample};
use serde::Serialize;
use std::collections::{BTreeMap, VecDeque};

/// Values an `Accumulator` keeps for an exact median; past this it bins them.
pub const EXACT_MEDIAN_VALUES: usize = 4096;

/// Largest relative error of a median taken from the bins: bins are
/// (1 + MEDIAN_RESOLUTION)² wide on a log scale and each stands for its
/// geometric centre, within a factor 1 + MEDIAN_RESOLUTION of any value in it.
pub const MEDIAN_RESOLUTION: f64 = 1e-3;

/// Binned values below this (ms, pixels) count as 0: a median among them is
/// off by less than this, absolutely. Above `BIN_CEILING` they share the
/// top bin. Between the two lie a fixed number of bins (`MAX_BINS`).
const BIN_FLOOR: f64 = 1e-6;
const BIN_CEILING: f64 = 1e12;
const BIN_RATIO: f64 = (1.0 + MEDIAN_RESOLUTION) * (1.0 + MEDIAN_RESOLUTION);

/// Most bins an `Accumulator` holds: bins 0 to MAX_BINS − 2 cover
/// [BIN_FLOOR, BIN_CEILING] (ln(10¹⁸) / ln(BIN_RATIO) = 20,733.6), and bin −1
/// what lies below.
pub const MAX_BINS: usize = 20_736;

/// Frames of per-stage samples a run keeps for traces: the first and the last
/// `KEPT_FRAMES / 2` measured (all of them in shorter runs).
pub const KEPT_FRAMES: usize = 512;

/// min, max and the median of a stream of values, in bounded memory: every
/// value up to `EXACT_MEDIAN_VALUES` of them (an exact median), then a
/// log-spaced histogram of at most `MAX_BINS` bins (a median within
/// `MEDIAN_RESOLUTION`). Min, max and the count are always exact.
#[derive(Clone, Debug, Default)]
pub struct Accumulator {
    count: u64,
    min: f64,
    max: f64,
    /// Every value while there are at most `EXACT_MEDIAN_VALUES`.
    values: Vec<f64>,
    /// Counts per bin once there were more; bin -1 holds values below
    /// `BIN_FLOOR`, bin i ≥ 0 those in [BIN_FLOOR·r^i, BIN_FLOOR·r^(i+1)).
    bins: BTreeMap<i32, u64>,
}

impl Accumulator {
    pub fn push(&mut self, value: f64) {
        if self.count == 0 {
            (self.min, self.max) = (value, value);
        } else {
            (self.min, self.max) = (self.min.min(value), self.max.max(value));
        }
        self.count += 1;
        if self.bins.is_empty() && self.values.len() < EXACT_MEDIAN_VALUES {
            self.values.push(value);
            return;
        }
        for v in std::mem::take(&mut self.values) {
            *self.bins.entry(bin(v)).or_default() += 1;
        }
        *self.bins.entry(bin(value)).or_default() += 1;
    }

    /// Values pushed.
    pub fn count(&self) -> u64 {
        self.count
    }

    /// Whether `summary`'s median is exact (no more than
    /// `EXACT_MEDIAN_VALUES` values).
    pub fn is_exact(&self) -> bool {
        self.bins.is_empty()
    }

    /// Entries held (values or bins): its memory, which stays below
    /// `EXACT_MEDIAN_VALUES + MAX_BINS` however many values were pushed.
    pub fn stored(&self) -> usize {
        self.values.len() + self.bins.len()
    }

    /// None before the first value. As `Summary::of` over every value pushed,
    /// but for a binned median (see `is_exact`).
    pub fn summary(&self) -> Option<Summary> {
        if self.count == 0 {
            return None;
        }
        if self.is_exact() {
            return Summary::of(&self.values);
        }
        let n = self.count;
        // Each middle value is represented by its bin's centre, clamped to
        // [min, max] (which holds the value too, so clamping only helps).
        let ranked = |rank: u64| -> f64 {
            let mut below = 0;
            for (&b, &c) in &self.bins {
                below += c;
                if below > rank {
                    return bin_value(b).clamp(self.min, self.max);
                }
            }
            self.max
        };
        let median = if n % 2 == 1 { ranked(n / 2) } else { 0.5 * (ranked(n / 2 - 1) + ranked(n / 2)) };
        Some(Summary { median, min: self.min, max: self.max })
    }
}

fn bin(value: f64) -> i32 {
    // NaN lands below the floor too.
    if value.is_nan() || value < BIN_FLOOR {
        return -1;
    }
    let i = ((value.min(BIN_CEILING) / BIN_FLOOR).ln() / BIN_RATIO.ln()).floor() as i32;
    i.clamp(0, MAX_BINS as i32 - 2)
}

/// The value a bin stands for: its geometric centre (0 below the floor).
fn bin_value(b: i32) -> f64 {
    if b < 0 {
        0.0
    } else {
        BIN_FLOOR * BIN_RATIO.powf(b as f64 + 0.5)
    }
}

/// Stages that make up `thesis_ms` (SPEC §5): every stage after `rsm` up to
/// and including the interleaving's `blur`, or the lighting stage when not
/// interleaved, without the `upsample` — the span the thesis timed. A span
/// is chosen by stage name: a stage a frame does not record (`merge` or
/// `discontinuity` in a reconstruction without them) simply does not count.
pub const THESIS_STAGES: &[&str] =
    &["vpl_select", "ism", "split", "gather", "splat_depth", "splat", "merge", "discontinuity", "blur", "exhaustive", "trace"];

/// The stage `indirect_ms` adds to `thesis_ms`.
pub const UPSAMPLE_STAGE: &str = "upsample";

/// The stages that light the receivers from the VPLs, whose shadow rays
/// `--vpl-visibility rays` counts as the lighting's.
pub const LIGHTING_STAGES: &[&str] = &["gather", "splat", "exhaustive"];

/// `--vpl-visibility rays`: one frame's shadow rays, counted on the GPU.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct FrameRays {
    /// Cast, by stage (`passes::visibility::RAY_STAGES`: lighting, upsample).
    pub by_stage: [u64; 2],
    /// Not cast: an end was not finite (shaders/common/ray_offset.glsl).
    pub non_finite_origins: u64,
    /// Invocations whose loop over VPLs the driver ended early
    /// (shaders/common/visibility.glsl's vpl_loops_cut).
    pub loops_cut: u64,
}

/// `--vpl-visibility rays` over a run's measured frames.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize)]
pub struct VisibilityRays {
    /// The last measured frame's rays, by stage.
    pub last: [u64; 2],
    /// Every measured frame's rays, by stage.
    pub total: [u64; 2],
    /// The lighting stages' (`LIGHTING_STAGES`) time over every measured frame, ms.
    pub lighting_ms: f64,
    /// Origins that were not finite, over every measured frame.
    pub non_finite_origins: u64,
    /// Invocations whose loop over VPLs was cut, over every measured frame.
    pub loops_cut: u64,
}

impl VisibilityRays {
    /// The lighting's shadow rays per second: every measured frame's rays
    /// over the same frames' lighting time.
    pub fn lighting_rays_per_second(&self) -> f64 {
        self.total[0] as f64 / (self.lighting_ms * 1e-3).max(1e-9)
    }
}

/// Whether stage `name` is in `thesis_ms`.
pub fn in_thesis_span(name: &str) -> bool {
    THESIS_STAGES.contains(&name)
}

/// Whether stage `name` is in `indirect_ms`: the thesis' stages and the
/// upsample, the whole cost of the indirect light.
pub fn in_indirect_span(name: &str) -> bool {
    in_thesis_span(name) || name == UPSAMPLE_STAGE
}

#[derive(Clone, Copy, Debug, PartialEq, Serialize, serde::Deserialize)]
pub struct Summary {
    pub median: f64,
    pub min: f64,
    pub max: f64,
}

impl Summary {
    /// None for an empty slice. The median of an even count is the mean of
    /// the two middle values.
    pub fn of(values: &[f64]) -> Option<Summary> {
        if values.is_empty() {
            return None;
        }
        let mut v = values.to_vec();
        v.sort_by(f64::total_cmp);
        let n = v.len();
        let median = if n % 2 == 1 { v[n / 2] } else { 0.5 * (v[n / 2 - 1] + v[n / 2]) };
        Some(Summary { median, min: v[0], max: v[n - 1] })
    }
}

#[derive(Clone, Debug, Serialize)]
pub struct StageTiming {
    pub name: String,
    pub ms: Summary,
    /// Statistics of the last measured frame (they do not vary between frames
    /// of a static scene).
    pub statistics: Option<PipelineStats>,
}

#[derive(Clone, Debug, Serialize)]
pub struct Timings {
    pub frames: usize,
    pub warmup: u32,
    pub stages: Vec<StageTiming>,
    /// First stage's start to last stage's end, per frame.
    pub frame_ms: Option<Summary>,
    /// First indirect stage's start to the last one's end (`upsample`
    /// included), per frame; null when the technique has no indirect stages.
    pub indirect_ms: Option<Summary>,
    /// The thesis' span (`THESIS_STAGES`: as `indirect_ms` without the
    /// upsample), per frame; null when the technique has none of its stages.
    pub thesis_ms: Option<Summary>,
    /// Pixels the upsample recomputed at full resolution, per frame; null
    /// without an upsample.
    pub upsample_recomputed_pixels: Option<Summary>,
    /// `--vpl-visibility rays`: the shadow rays of the measured frames;
    /// None without.
    pub visibility_rays: Option<VisibilityRays>,
}

impl Timings {
    /// The timings of `frames`, the measured frames in order.
    pub fn from_frames(frames: &[Vec<StageSample>], warmup: u32) -> Timings {
        let mut acc = TimingsAccumulator::new(0);
        for f in frames {
            acc.push(f, None, None);
        }
        acc.timings(warmup)
    }

    pub fn stage(&self, name: &str) -> Option<&StageTiming> {
        self.stages.iter().find(|s| s.name == name)
    }

    /// The timings.json document.
    pub fn to_json(&self, device: &DeviceInfo, parameters: serde_json::Value, validation: (u32, u32)) -> serde_json::Value {
        serde_json::json!({
            "vplab_version": env!("CARGO_PKG_VERSION"),
            "device": device,
            "parameters": parameters,
            "frames": self.frames,
            "warmup": self.warmup,
            // SPEC §5: never time a single frame. A one-frame run (the
            // exhaustive reference's default) says its times are not a measurement.
            "timed": self.frames >= 2,
            "stages": self.stages,
            "frame_ms": self.frame_ms,
            "indirect_ms": self.indirect_ms,
            "thesis_ms": self.thesis_ms,
            "upsample_recomputed_pixels": self.upsample_recomputed_pixels,
            // Runs are summarised in bounded memory (TimingsAccumulator).
            "medians": {
                "exact": self.frames <= EXACT_MEDIAN_VALUES,
                "exact_up_to_frames": EXACT_MEDIAN_VALUES,
                "relative_resolution_beyond": MEDIAN_RESOLUTION,
            },
            "validation": { "enabled": device.validation, "errors": validation.0, "warnings": validation.1 },
        })
    }
}

/// One stage's times, accumulated.
#[derive(Debug)]
struct StageAccumulator {
    name: String,
    ms: Accumulator,
    statistics: Option<PipelineStats>,
}

/// `Timings` built frame by frame, in memory that stays flat over a run:
/// per-stage `Accumulator`s, and the stage samples of at most `kept` frames
/// (the first and the last `kept / 2`) for traces.
#[derive(Debug)]
pub struct TimingsAccumulator {
    frames: usize,
    /// The stages of the first frame: later frames are matched to them by
    /// position and name.
    stages: Vec<StageAccumulator>,
    frame_ms: Accumulator,
    indirect_ms: Accumulator,
    thesis_ms: Accumulator,
    recomputed_pixels: Accumulator,
    visibility_rays: Option<VisibilityRays>,
    kept: usize,
    first: Vec<Vec<StageSample>>,
    last: VecDeque<Vec<StageSample>>,
}

impl TimingsAccumulator {
    /// Keeps the samples of up to `kept` frames (see `kept_frames`).
    pub fn new(kept: usize) -> TimingsAccumulator {
        TimingsAccumulator {
            frames: 0,
            stages: Vec::new(),
            frame_ms: Accumulator::default(),
            indirect_ms: Accumulator::default(),
            thesis_ms: Accumulator::default(),
            recomputed_pixels: Accumulator::default(),
            visibility_rays: None,
            kept,
            first: Vec::new(),
            last: VecDeque::new(),
        }
    }

    /// Adds the next measured frame: its stages, the pixels the upsample
    /// recomputed (None without an upsample) and the shadow rays cast by
    /// stage (None without rays).
    pub fn push(&mut self, samples: &[StageSample], recomputed: Option<u32>, rays: Option<FrameRays>) {
        if let Some(r) = rays {
            let v = self.visibility_rays.get_or_insert_with(VisibilityRays::default);
            v.last = r.by_stage;
            for (total, n) in v.total.iter_mut().zip(r.by_stage) {
                *total += n;
            }
            v.non_finite_origins += r.non_finite_origins;
            v.loops_cut += r.loops_cut;
            v.lighting_ms += samples.iter().filter(|s| LIGHTING_STAGES.contains(&s.name.as_str())).map(|s| s.ms()).sum::<f64>();
        }
        if self.frames == 0 {
            self.stages = samples
                .iter()
                .map(|s| StageAccumulator { name: s.name.clone(), ms: Accumulator::default(), statistics: None })
                .collect();
        }
        self.frames += 1;
        for (i, stage) in self.stages.iter_mut().enumerate() {
            let sample = samples.get(i);
            if let Some(x) = sample.filter(|x| x.name == stage.name) {
                stage.ms.push(x.ms());
            }
            // The last frame's (they do not vary between frames of a static scene).
            stage.statistics = sample.and_then(|x| x.stats);
        }
        let span = |pick: &dyn Fn(&StageSample) -> bool| -> Option<f64> {
            let chosen: Vec<_> = samples.iter().filter(|s| pick(s)).collect();
            let begin = chosen.iter().map(|s| s.begin_ns).reduce(f64::min)?;
            let end = chosen.iter().map(|s| s.end_ns).reduce(f64::max)?;
            Some((end - begin) * 1e-6)
        };
        if let Some(ms) = span(&|_| true) {
            self.frame_ms.push(ms);
        }
        if let Some(ms) = span(&|s| in_indirect_span(&s.name)) {
            self.indirect_ms.push(ms);
        }
        if let Some(ms) = span(&|s| in_thesis_span(&s.name)) {
            self.thesis_ms.push(ms);
        }
        if let Some(n) = recomputed {
            self.recomputed_pixels.push(n as f64);
        }
        if self.first.len() < self.kept.div_ceil(2) {
            self.first.push(samples.to_vec());
        } else if self.kept / 2 > 0 {
            if self.last.len() == self.kept / 2 {
                self.last.pop_front();
            }
            self.last.push_back(samples.to_vec());
        }
    }

    /// Frames pushed.
    pub fn frames(&self) -> usize {
        self.frames
    }

    /// Entries held by the accumulators (see `Accumulator::stored`), and
    /// frames of samples kept: both bounded whatever the run's length.
    pub fn stored(&self) -> (usize, usize) {
        let accumulators = [&self.frame_ms, &self.indirect_ms, &self.thesis_ms, &self.recomputed_pixels];
        let values =
            self.stages.iter().map(|s| s.ms.stored()).sum::<usize>() + accumulators.iter().map(|a| a.stored()).sum::<usize>();
        (values, self.first.len() + self.last.len())
    }

    pub fn timings(&self, warmup: u32) -> Timings {
        Timings {
            frames: self.frames,
            warmup,
            stages: self
                .stages
                .iter()
                .map(|s| StageTiming {
                    name: s.name.clone(),
                    ms: s.ms.summary().expect("one frame at least"),
                    statistics: s.statistics,
                })
                .collect(),
            frame_ms: self.frame_ms.summary(),
            indirect_ms: self.indirect_ms.summary(),
            thesis_ms: self.thesis_ms.summary(),
            upsample_recomputed_pixels: self.recomputed_pixels.summary(),
            visibility_rays: self.visibility_rays,
        }
    }

    /// The kept frames' samples, in frame order: every frame of a run of at
    /// most `kept` frames, else its first and last `kept / 2`.
    pub fn kept_frames(self) -> Vec<Vec<StageSample>> {
        let mut frames = self.first;
        frames.extend(self.last);
        frames
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn median_of_odd_and_even_counts() {
        assert_eq!(Summary::of(&[3.0, 1.0, 2.0]), Some(Summary { median: 2.0, min: 1.0, max: 3.0 }));
        assert_eq!(Summary::of(&[4.0, 1.0, 2.0, 3.0]).unwrap().median, 2.5);
        assert_eq!(Summary::of(&[]), None);
    }

    /// Deterministic values spread like frame times: 1 to ~20 ms, with ties
    /// (timestamps are ticks) and a few outliers.
    fn times(n: usize) -> Vec<f64> {
        let mut state = 0x9e37_79b9_7f4a_7c15u64;
        (0..n)
            .map(|i| {
                state ^= state << 13;
                state ^= state >> 7;
                state ^= state << 17;
                let u = (state >> 11) as f64 / (1u64 << 53) as f64;
                let ms = ((1.0 + 3.0 * u * u) * 1e3).round() * 1e-3;
                if i % 997 == 0 {
                    ms * 20.0
                } else {
                    ms
                }
            })
            .collect()
    }

    fn accumulate(values: &[f64]) -> Accumulator {
        let mut a = Accumulator::default();
        for &v in values {
            a.push(v);
        }
        a
    }

    #[test]
    fn accumulated_medians_are_exact_up_to_the_cap() {
        for n in [1, 2, 3, 100, EXACT_MEDIAN_VALUES - 1, EXACT_MEDIAN_VALUES] {
            let v = times(n);
            let a = accumulate(&v);
            assert!(a.is_exact());
            assert_eq!(a.count(), n as u64);
            assert_eq!(a.summary(), Summary::of(&v), "{n} values");
        }
        assert_eq!(Accumulator::default().summary(), None);
    }

    #[test]
    fn accumulated_medians_are_within_the_resolution_beyond_the_cap() {
        for n in [EXACT_MEDIAN_VALUES + 1, EXACT_MEDIAN_VALUES + 2, 99_999, 100_000] {
            let v = times(n);
            let a = accumulate(&v);
            assert!(!a.is_exact());
            let (got, exact) = (a.summary().unwrap(), Summary::of(&v).unwrap());
            assert_eq!((got.min, got.max), (exact.min, exact.max), "{n} values");
            let error = (got.median - exact.median).abs() / exact.median;
            assert!(error <= MEDIAN_RESOLUTION * (1.0 + 1e-9), "{n} values: median {} for {}", got.median, exact.median);
        }
        // Counts of 0 (pixels recomputed) stay 0; values past the top bin
        // are represented by the max at worst.
        let zeros = accumulate(&vec![0.0; 10_000]);
        assert_eq!(zeros.summary(), Some(Summary { median: 0.0, min: 0.0, max: 0.0 }));
        let huge = accumulate(&vec![1e15; 10_000]);
        assert_eq!(huge.summary().unwrap().median, 1e15);
    }

    #[test]
    fn accumulators_stay_bounded() {
        let a = accumulate(&times(100_000));
        assert_eq!(a.count(), 100_000);
        // Frame times between 1 and 80 ms fill a few thousand bins at most.
        assert!(a.stored() < 5_000, "{} entries", a.stored());
        // Values across every bin: no more than MAX_BINS.
        let spread: Vec<f64> = (0..100_000).map(|i| 10f64.powf(-8.0 + 22.0 * i as f64 / 100_000.0)).collect();
        let a = accumulate(&spread);
        assert!(a.stored() <= MAX_BINS, "{} entries", a.stored());
        assert!(bin(BIN_CEILING) < MAX_BINS as i32 - 2, "the clamp below the top bin is a safeguard only");

        let frame = |i: usize| {
            let t = 1.0 + (i % 7) as f64;
            vec![sample("rsm", 0.0, t), sample("gather", t, 2.0 * t), sample("upsample", 2.0 * t, 3.0 * t)]
        };
        let mut acc = TimingsAccumulator::new(KEPT_FRAMES);
        for i in 0..100_000 {
            acc.push(&frame(i), Some(i as u32 % 5), None);
        }
        let (values, kept) = acc.stored();
        assert!(values < 100, "{values} entries");
        assert_eq!(kept, KEPT_FRAMES);
        let t = acc.timings(0);
        assert_eq!(t.frames, 100_000);
        let near = |s: Summary, median: f64, min: f64, max: f64| {
            (s.median - median).abs() <= MEDIAN_RESOLUTION * median && (s.min, s.max) == (min, max)
        };
        assert!(near(t.stage("rsm").unwrap().ms, 4.0, 1.0, 7.0), "{:?}", t.stage("rsm"));
        assert!(near(t.frame_ms.unwrap(), 12.0, 3.0, 21.0), "{:?}", t.frame_ms);
        assert!(near(t.upsample_recomputed_pixels.unwrap(), 2.0, 0.0, 4.0), "{:?}", t.upsample_recomputed_pixels);
        let kept = acc.kept_frames();
        // The first and the last 256 frames, in order.
        assert_eq!(kept[255][0].end_ns, frame(255)[0].end_ns);
        assert_eq!(kept[256][0].end_ns, frame(100_000 - 256)[0].end_ns);
        assert_eq!(kept[511][0].end_ns, frame(99_999)[0].end_ns);
    }

    fn sample(name: &str, begin: f64, end: f64) -> StageSample {
        StageSample { name: name.into(), begin_ns: begin * 1e6, end_ns: end * 1e6, stats: None }
    }

    #[test]
    fn spans_are_measured_per_frame() {
        let frames = vec![
            vec![
                sample("rsm", 0.0, 1.0),
                sample("gather", 1.0, 3.0),
                sample("upsample", 3.5, 4.0),
                sample("composite", 4.0, 5.0),
            ],
            vec![
                sample("rsm", 0.0, 2.0),
                sample("gather", 2.0, 3.0),
                sample("upsample", 3.0, 6.0),
                sample("composite", 6.0, 7.0),
            ],
        ];
        let t = Timings::from_frames(&frames, 1);
        assert_eq!(t.indirect_ms.unwrap().min, 3.0);
        assert_eq!(t.indirect_ms.unwrap().max, 4.0);
        // Without the upsample: the gather alone (2 ms, then 1 ms).
        assert_eq!(t.thesis_ms.unwrap(), Summary { median: 1.5, min: 1.0, max: 2.0 });
        assert_eq!(t.frame_ms.unwrap().median, 6.0);
        assert_eq!(t.stage("gather").unwrap().ms.median, 1.5);
        let direct = Timings::from_frames(&[vec![sample("gbuffer", 0.0, 1.0)]], 0);
        assert!(direct.indirect_ms.is_none() && direct.thesis_ms.is_none());
    }

    /// An interleaved frame: `thesis_ms` runs from the first stage after
    /// `rsm` (SII's `vpl_select`) to the end of `blur`, `indirect_ms` on to
    /// the end of `upsample`; stages outside both (`direct`, `composite`) and
    /// stages a reconstruction leaves out (no `merge`, no `discontinuity`)
    /// change neither.
    #[test]
    fn the_thesis_span_ends_at_the_blur_and_the_indirect_span_at_the_upsample() {
        let interleaved = |with_merge: bool| {
            let mut f = vec![
                sample("rsm", 0.0, 1.0),
                sample("gbuffer", 1.0, 2.0),
                sample("direct", 2.0, 3.0),
                sample("vpl_select", 3.0, 3.5),
                sample("split", 3.5, 4.0),
                sample("splat_depth", 4.0, 4.25),
                sample("splat", 4.25, 6.0),
            ];
            if with_merge {
                f.push(sample("merge", 6.0, 6.5));
                f.push(sample("discontinuity", 6.5, 7.0));
            }
            f.extend([sample("blur", 7.0, 8.0), sample("upsample", 8.0, 10.0), sample("composite", 10.0, 11.0)]);
            f
        };
        for with_merge in [true, false] {
            let t = Timings::from_frames(&[interleaved(with_merge)], 0);
            assert_eq!(t.thesis_ms.unwrap().median, 5.0, "vpl_select's start (3) to blur's end (8)");
            assert_eq!(t.indirect_ms.unwrap().median, 7.0, "vpl_select's start (3) to upsample's end (10)");
            assert_eq!(t.frame_ms.unwrap().median, 11.0);
        }
        for name in THESIS_STAGES {
            assert!(in_thesis_span(name) && in_indirect_span(name), "{name}");
        }
        assert!(!in_thesis_span(UPSAMPLE_STAGE) && in_indirect_span(UPSAMPLE_STAGE));
        for outside in ["rsm", "gbuffer", "shadow", "direct", "composite", "display", "present"] {
            assert!(!in_indirect_span(outside), "{outside}");
        }
        // The exhaustive technique's span is its sum; its upsample is not the thesis'.
        let exhaustive = [sample("rsm", 0.0, 1.0), sample("exhaustive", 1.0, 9.0), sample("upsample", 9.0, 10.0)];
        let t = Timings::from_frames(&[exhaustive.to_vec()], 0);
        assert_eq!((t.thesis_ms.unwrap().median, t.indirect_ms.unwrap().median), (8.0, 9.0));
    }
}
