//! Mutation fuzz of the files and text the controller reads: vehicle configurations, frame
//! descriptions, DBC files and candump frames, 2000 seeded mutants per kind through the
//! workspace's mutation harness (lane-vision's `tests/mutate`, included by path). Each mutant
//! is read and, when it reads, used (assembled; encoded and decoded); none may panic or hang,
//! and a refused vehicle file must name its file.

#[path = "../../lane-vision/tests/mutate/mod.rs"]
mod mutate;

use std::path::Path;
use std::time::Duration;

use controller::can::{CanFrame, FrameSpec};
use controller::run::VehicleConfig;

use mutate::Outcome;

const CASES: usize = 2000;
const LIMIT: Duration = Duration::from_secs(10);

fn seeds(paths: &[&str]) -> Vec<(String, String)> {
    paths
        .iter()
        .map(|p| {
            let text = std::fs::read_to_string(p).unwrap_or_else(|e| panic!("{p}: {e}"));
            ((*p).to_string(), text)
        })
        .collect()
}

fn use_frame(spec: &FrameSpec) {
    for s in &spec.signals {
        for v in [0.0, 1.0, -1.0, 1e308, f64::NAN] {
            if let Ok(f) = spec.encode(&[(s.name.as_str(), v)], 3) {
                let _ = spec.decode(&f);
            }
        }
    }
}

#[test]
fn mutated_vehicle_configurations_never_panic() {
    let seeds = seeds(&["configs/vehicle.ron"]);
    let seed = 0x7E81_C1E0;
    let report = mutate::run("vehicle", &seeds, CASES, seed, LIMIT, |_, file, text| {
        let cfg = match VehicleConfig::from_ron(text, Path::new(file)) {
            Ok(c) => c,
            Err(e) if e.starts_with(file) => return Outcome::Refused,
            Err(e) => return Outcome::Unlocated(e),
        };
        match cfg.assemble(Path::new("configs")) {
            Ok(_) => Outcome::Used,
            Err(_) => Outcome::Refused,
        }
    });
    mutate::assert_clean("vehicle", &report, &seeds, seed, CASES / 50);
}

#[test]
fn mutated_frame_descriptions_never_panic() {
    let seeds = seeds(&["frames/park_steering.ron", "frames/toyota_steering_lka.ron"]);
    let seed = 0xF4A3_E001;
    let report =
        mutate::run(
            "frame",
            &seeds,
            CASES,
            seed,
            LIMIT,
            |_, _, text| match FrameSpec::from_ron(text) {
                Ok(spec) => {
                    use_frame(&spec);
                    Outcome::Used
                }
                Err(_) => Outcome::Refused,
            },
        );
    mutate::assert_clean("frame", &report, &seeds, seed, CASES / 50);
}

#[test]
fn mutated_dbc_files_never_panic() {
    let seeds = seeds(&[
        "../testdata/can/toyota_prius_2010_pt.dbc",
        "../testdata/can/toyota_nodsu_pt.dbc",
    ]);
    let seed = 0xDBC0_0001;
    let report = mutate::run("dbc", &seeds, CASES, seed, LIMIT, |_, _, text| {
        let mut used = false;
        for name in ["STEERING_LKA", "STEERING_LTA", "GEAR_PACKET"] {
            if let Ok(spec) = FrameSpec::from_dbc(text, name) {
                use_frame(&spec);
                used = true;
            }
        }
        if used {
            Outcome::Used
        } else {
            Outcome::Refused
        }
    });
    mutate::assert_clean("dbc", &report, &seeds, seed, CASES / 50);
}

#[test]
fn mutated_candump_frames_never_panic() {
    let seeds: Vec<(String, String)> = [
        "2E4#81FA24008D000000",
        "120#0000010000000A5C",
        "1FFFFFFF#",
        "000002E4#8500000073000000",
        "7FF#00",
    ]
    .iter()
    .map(|s| ("candump".to_string(), (*s).to_string()))
    .collect();
    let spec = FrameSpec::from_ron(
        &std::fs::read_to_string("frames/park_steering.ron").expect("frame description"),
    )
    .expect("the shipped frame description");
    let seed = 0xCA4D_0001;
    let report = mutate::run(
        "candump",
        &seeds,
        CASES,
        seed,
        LIMIT,
        move |_, _, text| match text.parse::<CanFrame>() {
            Ok(f) => {
                let _ = spec.decode(&f);
                let _ = f.to_string();
                Outcome::Used
            }
            Err(_) => Outcome::Refused,
        },
    );
    mutate::assert_clean("candump", &report, &seeds, seed, CASES / 50);
}
