//! tools/gpu-check, the prepared device check, at tiny sizes: it renders
//! every row, counts the rays, and writes one report whose numbers are the
//! rows' own timings.json.
use std::process::Command;

#[test]
fn the_gpu_check_writes_one_report_of_every_row() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("check");
    let script = concat!(env!("CARGO_MANIFEST_DIR"), "/tools/gpu-check");
    let run = Command::new(script)
        .args(["--binary", env!("CARGO_BIN_EXE_vplab"), "--sizes", "40x24,16x16,24x24", "--spp", "2"])
        .args(["--frames", "2", "--warmup", "0", "--out"])
        .arg(&out)
        .output()
        .expect("run tools/gpu-check");
    let stderr = String::from_utf8_lossy(&run.stderr);
    assert!(run.status.success(), "tools/gpu-check failed: {stderr}");
    let results: serde_json::Value = serde_json::from_slice(&std::fs::read(out.join("results.json")).unwrap()).unwrap();
    let rows = results["rows"].as_array().unwrap();
    let ids: Vec<&str> = rows.iter().map(|r| r["id"].as_str().unwrap()).collect();
    for technique in ["rsm", "sii"] {
        for pattern in ["1x1", "8x8"] {
            for visibility in ["none", "rays"] {
                let id = format!("{technique}-1024-{pattern}-{visibility}");
                let row = rows.iter().find(|r| r["id"] == id.as_str()).unwrap_or_else(|| panic!("no row {id} in {ids:?}"));
                // The row's numbers are its timings.json's.
                let timings: serde_json::Value =
                    serde_json::from_slice(&std::fs::read(out.join("rows").join(&id).join("timings.json")).unwrap()).unwrap();
                assert_eq!(row["thesis_ms"], timings["thesis_ms"]["median"], "{id}");
                let rays = row["lighting_rays"].as_u64();
                if visibility == "rays" {
                    assert!(rays.unwrap() > 0, "{id}: {row}");
                    assert!(row["lighting_rays_per_second"].as_f64().unwrap() > 0.0, "{id}");
                } else {
                    assert_eq!(rays, None, "{id}");
                }
            }
        }
    }
    let gt = rows.iter().find(|r| r["id"] == "groundtruth-2").expect("the ground truth's row");
    assert!(gt["groundtruth_rays"].as_u64().unwrap() > 0 && gt["groundtruth_rays_per_second"].as_f64().unwrap() > 0.0);
    // Validation on wherever the layer is installed (tools/test installs it).
    let validated = results["device"]["validation"].as_bool().unwrap();
    if std::env::var_os("VPLAB_EXPECT_VALIDATION").is_some() {
        assert!(validated, "the check ran without validation: {stderr}");
    }
    assert_eq!(results["validation_errors"], 0);
    let report = std::fs::read_to_string(out.join("report.md")).unwrap();
    assert!(report.contains(results["device"]["name"].as_str().unwrap()), "{report}");
    assert_eq!(report.lines().filter(|l| l.starts_with("| rsm-") || l.starts_with("| sii-")).count(), 8, "{report}");
}
