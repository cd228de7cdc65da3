//! trace.json: one frame of every configuration in Chrome's trace-event
//! format (opens in Perfetto and chrome://tracing). Each configuration is a
//! track of its own, its median frame starting at 0, its stages as slices
//! inside a `frame` slice, so configurations line up for comparison.
use super::row::Row;
use serde_json::json;

pub fn chrome_trace(rows: &[Row]) -> serde_json::Value {
    let mut events = vec![
        json!({"name": "process_name", "ph": "M", "pid": 1, "args": {"name": "vplab bench (GPU timestamps, median frame)"}}),
    ];
    for (i, r) in rows.iter().enumerate() {
        let tid = i + 1;
        events.push(json!({"name": "thread_name", "ph": "M", "pid": 1, "tid": tid, "args": {"name": r.label()}}));
        events.push(json!({"name": "thread_sort_index", "ph": "M", "pid": 1, "tid": tid, "args": {"sort_index": tid}}));
        let end = r.trace.iter().map(|s| s.begin_ms + s.dur_ms).fold(0.0, f64::max);
        events.push(json!({
            "name": "frame", "cat": "frame", "ph": "X", "pid": 1, "tid": tid, "ts": 0.0, "dur": end * 1e3,
            "args": {"config": r.id, "indirect_ms_median": r.indirect_ms.median, "thesis_ms_median": r.thesis_ms.median, "frame_ms_median": r.frame_ms.median},
        }));
        for s in &r.trace {
            let stats = r.stage(&s.name).and_then(|st| st.statistics);
            events.push(json!({
                "name": s.name, "cat": "stage", "ph": "X", "pid": 1, "tid": tid,
                "ts": s.begin_ms * 1e3, "dur": s.dur_ms * 1e3,
                "args": {
                    "median_ms": r.stage(&s.name).map(|st| st.ms.median),
                    "statistics": stats,
                },
            }));
        }
    }
    json!({ "traceEvents": events, "displayTimeUnit": "ms" })
}
