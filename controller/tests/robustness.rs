//! The robustness matrix (`vpt experiments --robustness`): its file's bad values are located
//! errors, the vision latency reaches the controller exactly its frames late through the
//! vehicle's own loop, and a tiny matrix runs end to end.

#![cfg(feature = "sim")]

use std::path::{Path, PathBuf};
use std::process::Command;

use controller::robustness::RobustnessFile;
use controller::sim::{self, RunOptions};
use park_sim::Scenario;

const MATRIX: &str = "experiments/robustness.ron";

fn temp_dir(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("vpt-robust-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).expect("temp dir");
    dir
}

/// Line and column (from 1) of byte `at` of `text`.
fn line_column(text: &str, at: usize) -> (usize, usize) {
    let before = &text[..at];
    (
        before.matches('\n').count() + 1,
        before.rsplit('\n').next().unwrap_or("").chars().count() + 1,
    )
}

#[test]
fn the_matrix_loads_and_its_bad_values_are_located() {
    let text = std::fs::read_to_string(MATRIX).expect("robustness.ron");
    let f = RobustnessFile::from_ron(&text, Path::new(MATRIX)).expect("the shipped matrix");
    assert!(f.controllers.len() >= 6 && f.conditions.len() >= 6);
    for (from, to, field) in [
        (
            "actuator_lag_s: 0.2",
            "actuator_lag_s: -0.2",
            "conditions[2].actuator_lag_s",
        ),
        (
            "camera_pitch_error_deg: 2.0",
            "camera_pitch_error_deg: 20.0",
            "conditions[3].camera_pitch_error_deg",
        ),
        (
            "vision_latency_s: 0.05",
            "vision_latency_s: NaN",
            "conditions[4].vision_latency_s",
        ),
        (
            "ambient: 0.08",
            "ambient: -1.0",
            "conditions[5].night.ambient",
        ),
        ("mass_kg: 800.0", "mass_kg: 0.0", "conditions[1].model"),
        (
            "(name: \"lag 0.2 s\"",
            "(name: \"Baseline\"",
            "conditions[2].name",
        ),
        (
            "(name: \"SE-NFC\"",
            "(name: \"SE,NFC\"",
            "controllers[1].name",
        ),
    ] {
        let at = text.find(from).unwrap_or_else(|| panic!("{from}"));
        let new = format!("{}{to}{}", &text[..at], &text[at + from.len()..]);
        let value = at + to.find(": ").expect("key") + 2;
        let (line, column) = line_column(&new, value);
        let e = RobustnessFile::from_ron(&new, Path::new("m.ron")).expect_err(to);
        let want = format!("m.ron:{line}:{column}: {field}: ");
        // A model's problem is the model's own value (the Dynamic(...) it sits in).
        if field.ends_with(".model") {
            assert!(
                e.contains(&format!(": {field}: ")) && e.starts_with("m.ron:"),
                "{e}"
            );
        } else {
            assert!(e.starts_with(&want), "{to}: {e}\nwanted {want}");
        }
    }
    // An unknown condition field is ron's error, with its position.
    let new = text.replacen("(name: \"baseline\")", "(name: \"baseline\", fog: 1.0)", 1);
    let e = RobustnessFile::from_ron(&new, Path::new("m.ron")).expect_err("fog");
    assert!(e.starts_with("m.ron:") && e.contains("fog"), "{e}");
}

/// A short scenario (a 30 deg bend of 8 m radius between straights, about 60 frames at
/// 10 km/h), written beside its track in `dir`.
fn short_scenario(dir: &Path, extra: &str) -> PathBuf {
    std::fs::write(
        dir.join("bend.ron"),
        "(name: \"bend\", start: (x_m: 0.0, y_m: 0.0, yaw_deg: 0.0), elements: [Straight(length_m: 4.0), Arc(radius_m: 8.0, angle_deg: 30.0), Straight(length_m: 10.0)])",
    )
    .expect("track");
    let file = dir.join("short.ron");
    std::fs::write(
        &file,
        format!(
            "(name: \"short\", track: \"bend.ron\", speed_kmh: 10.0, start: (offset_m: 0.3){extra})"
        ),
    )
    .expect("scenario");
    file
}

#[test]
fn a_step_in_the_measurement_reaches_the_controller_exactly_the_latency_later() {
    let dir = temp_dir("latency");
    let vehicle = Path::new("configs/vehicle.ron");
    let controller = sim::load_controller(Path::new("configs/set-v.ron")).expect("set-v");
    let run = |latency_s: f64| {
        let mut s = Scenario::load(&short_scenario(&dir, "")).expect("scenario");
        s.vision_latency_s = latency_s;
        sim::run(
            "latency",
            vehicle,
            s,
            &controller,
            Path::new("configs"),
            // Ideal perception: the measurement is a function of the pose the frame was taken
            // at alone (the pipeline's line tracker would carry the frames before it along).
            RunOptions {
                ideal_perception: true,
                ..RunOptions::default()
            },
        )
        .expect("run")
    };
    let lane = |r: &sim::SimRun, k: usize| {
        let m = r.records[k].measurement.expect("measured");
        (m.eod_m, m.eoa_deg)
    };
    let now = run(0.0);
    // The shuttle moves between frame 0 and 1 (0.3 m off the line, steering back): the
    // measurement steps.
    assert_ne!(lane(&now, 0), lane(&now, 1));
    // 0.1 s at the loop's 20 Hz is 2 frames: frames 0..=2 all see the first frame, and frame
    // 3 sees frame 1, taken where the shuttle was after one command, the same in both runs
    // (the first command came from the same frame 0).
    let late = run(0.1);
    for k in 0..=2 {
        assert_eq!(lane(&late, k), lane(&now, 0), "frame {k}");
    }
    assert_eq!(lane(&late, 3), lane(&now, 1));
    assert_ne!(lane(&late, 3), lane(&late, 2));
    // And 50 ms is 1 frame.
    let one = run(0.05);
    assert_eq!(lane(&one, 1), lane(&now, 0));
    assert_eq!(lane(&one, 2), lane(&now, 1));
}

#[test]
fn a_tiny_matrix_runs_end_to_end() {
    let dir = temp_dir("tiny");
    let scenario = short_scenario(&dir, "");
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let matrix = dir.join("tiny.ron");
    std::fs::write(
        &matrix,
        format!(
            "(vehicle: {:?}, controllers: [(name: \"SET-V\", controller: {:?}, scenario: {:?})], conditions: [(name: \"baseline\"), (name: \"pitch +2 deg\", camera_pitch_error_deg: 2.0)])",
            root.join("configs/vehicle.ron"),
            root.join("configs/set-v.ron"),
            scenario
        ),
    )
    .expect("matrix");
    let out_dir = dir.join("out");
    let run = |jobs: &str| {
        let out = Command::new(env!("CARGO_BIN_EXE_vpt"))
            .args(["experiments", "--robustness"])
            .arg(&matrix)
            .args(["--jobs", jobs, "--out"])
            .arg(&out_dir)
            .output()
            .expect("vpt");
        let stdout = String::from_utf8_lossy(&out.stdout).to_string();
        assert!(
            out.status.success(),
            "{stdout}{}",
            String::from_utf8_lossy(&out.stderr)
        );
        stdout
    };
    let stdout = run("2");
    assert!(
        stdout.contains("pitch +2 deg") && stdout.contains("SET-V"),
        "{stdout}"
    );
    let csv = std::fs::read_to_string(out_dir.join("robustness.csv")).expect("csv");
    let lines: Vec<&str> = csv.lines().collect();
    assert_eq!(lines.len(), 3, "{csv}");
    assert!(
        lines[1].starts_with("SET-V,FuzzyPid,short,baseline,"),
        "{csv}"
    );
    assert!(
        lines[2].starts_with("SET-V,FuzzyPid,short,pitch +2 deg,"),
        "{csv}"
    );
    let json: serde_json::Value = serde_json::from_str(
        &std::fs::read_to_string(out_dir.join("robustness.json")).expect("json"),
    )
    .expect("json");
    let cells = json["cells"].as_array().expect("cells");
    assert_eq!(cells.len(), 2);
    let max: Vec<f64> = cells
        .iter()
        .map(|c| c["mid_max_m"].as_f64().expect("number"))
        .collect();
    // Starting 0.3 m off the line, the midpoint's largest error is that at the start (so the
    // same in both runs), and the pitched camera makes a different run (its RMS error).
    assert!(max.iter().all(|m| (0.25..1.0).contains(m)), "{max:?}");
    let rms: Vec<f64> = cells
        .iter()
        .map(|c| c["mid_rms_m"].as_f64().expect("number"))
        .collect();
    assert_ne!(rms[0], rms[1]);
    let png = out_dir.join("robustness.png");
    assert!(std::fs::metadata(&png).expect("picture").len() > 5_000);
    // One run at a time gives the same numbers.
    run("1");
    assert_eq!(
        std::fs::read_to_string(out_dir.join("robustness.csv")).expect("csv"),
        csv
    );
}
