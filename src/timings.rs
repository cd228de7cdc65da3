//! Turning stage samples into timings.json (SPEC §2, §5): per stage the
//! median, min and max over the measured frames, pipeline statistics, and
//! the frame and indirect spans measured per frame.
use crate::vk::{DeviceInfo, PipelineStats, StageSample};
use serde::Serialize;

/// Stages that make up `indirect_ms`: everything after `rsm` up to and
/// including `blur` or `upsample` (SPEC §5).
pub const INDIRECT_STAGES: &[&str] =
    &["vpl_select", "split", "gather", "splat_depth", "splat", "merge", "discontinuity", "blur", "upsample", "exhaustive"];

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
    /// First indirect stage's start to the last one's end, per frame; null
    /// when the technique has no indirect stages.
    pub indirect_ms: Option<Summary>,
    /// Pixels the upsample recomputed at full resolution, per frame; null
    /// without an upsample.
    pub upsample_recomputed_pixels: Option<Summary>,
}

impl Timings {
    pub fn from_frames(frames: &[Vec<StageSample>], warmup: u32) -> Timings {
        let mut stages: Vec<StageTiming> = Vec::new();
        if let Some(first) = frames.first() {
            for (i, s) in first.iter().enumerate() {
                let ms: Vec<f64> = frames.iter().filter_map(|f| f.get(i)).filter(|x| x.name == s.name).map(|x| x.ms()).collect();
                stages.push(StageTiming {
                    name: s.name.clone(),
                    ms: Summary::of(&ms).expect("one frame at least"),
                    statistics: frames.last().and_then(|f| f.get(i)).and_then(|x| x.stats),
                });
            }
        }
        let span = |f: &Vec<StageSample>, pick: &dyn Fn(&StageSample) -> bool| -> Option<f64> {
            let chosen: Vec<_> = f.iter().filter(|s| pick(s)).collect();
            let begin = chosen.iter().map(|s| s.begin_ns).reduce(f64::min)?;
            let end = chosen.iter().map(|s| s.end_ns).reduce(f64::max)?;
            Some((end - begin) * 1e-6)
        };
        let frame: Vec<f64> = frames.iter().filter_map(|f| span(f, &|_| true)).collect();
        let indirect: Vec<f64> = frames.iter().filter_map(|f| span(f, &|s| INDIRECT_STAGES.contains(&s.name.as_str()))).collect();
        Timings {
            frames: frames.len(),
            warmup,
            stages,
            frame_ms: Summary::of(&frame),
            indirect_ms: Summary::of(&indirect),
            upsample_recomputed_pixels: None,
        }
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
            "upsample_recomputed_pixels": self.upsample_recomputed_pixels,
            "validation": { "enabled": device.validation, "errors": validation.0, "warnings": validation.1 },
        })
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
        assert_eq!(t.frame_ms.unwrap().median, 6.0);
        assert_eq!(t.stage("gather").unwrap().ms.median, 1.5);
        assert!(Timings::from_frames(&[vec![sample("gbuffer", 0.0, 1.0)]], 0).indirect_ms.is_none());
    }
}
