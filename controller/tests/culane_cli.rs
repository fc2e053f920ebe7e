//! The figure issue 13 counts, taken the way it is taken: `vpt frames --lanes-out` over the
//! CULane sequence, the command's file scored by the real-image tests' TuSimple metric on the
//! ego lane's two lines, rows 330-480 (lane-vision's `tests/common`, shared, not copied).

#[path = "../../lane-vision/tests/common/mod.rs"]
mod common;

use std::process::Command;

/// The command's own file through the shipped camera and pipeline: measured 72/76 lines, 0.975
/// on the tuning part and 77/80, 0.970 on the validation part (the real-image test scores the
/// same lines unrounded: 73/76, 0.976; one line at the tolerance falls to whole pixels).
#[test]
fn the_culane_sequence_scored_from_the_commands_file() {
    let dir = std::env::temp_dir().join(format!("vpt-culane-cli-{}", std::process::id()));
    let lanes = dir.join("lanes.json");
    let rows: Vec<f64> = (33..=48).map(|r| f64::from(r) * 10.0).collect();
    let h_samples: Vec<String> = rows.iter().map(|r| format!("{r}")).collect();
    let out = Command::new(env!("CARGO_BIN_EXE_vpt"))
        .current_dir("..")
        .args(["frames", "testdata/lanes/culane-seq"])
        .args(["--camera", "lane-vision/cameras/culane.ron"])
        .args(["--pipeline", "lane-vision/cameras/culane-pipeline.ron"])
        .arg("--out")
        .arg(dir.join("m"))
        .arg("--lanes-out")
        .arg(&lanes)
        .args(["--h-samples", &h_samples.join(",")])
        .output()
        .expect("vpt runs");
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let text = std::fs::read_to_string(&lanes).expect("lanes");
    let mut split = common::Split::default();
    for line in text.lines() {
        let v: serde_json::Value = serde_json::from_str(line).expect("JSON");
        let raw = v["raw_file"].as_str().expect("raw_file");
        let frame: u32 = raw
            .trim_end_matches(".jpg")
            .parse()
            .expect("frames are named by number");
        let Some(labelled) = common::culane_lines(&common::data().join("culane-seq").join(raw))
        else {
            continue;
        };
        let labels: Vec<Vec<Option<f64>>> = labelled
            .iter()
            .map(|pts| rows.iter().map(|&r| common::label_x(pts, r)).collect())
            .collect();
        if labels.is_empty() {
            continue;
        }
        // -2: not seen at that row (TuSimple's convention).
        let preds: Vec<Vec<Option<f64>>> = v["lanes"]
            .as_array()
            .expect("lanes")
            .iter()
            .map(|l| {
                l.as_array()
                    .expect("a lane")
                    .iter()
                    .map(|x| x.as_f64().filter(|&x| x != -2.0))
                    .collect()
            })
            .collect();
        let part = if frame <= common::CULANE_LAST_TUNING_FRAME {
            &mut split.tune
        } else {
            &mut split.validate
        };
        part.add(&preds, &labels, &rows, 1.0);
    }
    println!(
        "{}; {}",
        split.tune.line("tuning part"),
        split.validate.line("validation part")
    );
    assert_eq!(
        (split.tune.labels, split.validate.labels),
        (76, 80),
        "every labelled line scored"
    );
    assert!(
        split.tune.matched >= 71 && split.tune.accuracy() >= 0.96,
        "{}",
        split.tune.line("tuning part")
    );
    assert!(
        split.validate.matched >= 77 && split.validate.accuracy() >= 0.96,
        "{}",
        split.validate.line("validation part")
    );
    let _ = std::fs::remove_dir_all(&dir);
}
