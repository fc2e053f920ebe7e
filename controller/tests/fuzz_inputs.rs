//! Mutation fuzz of the files and text the controller reads: vehicle configurations, frame
//! descriptions, DBC files and candump frames, 2000 seeded mutants per kind through the
//! workspace's mutation harness (lane-vision's `tests/mutate`, included by path). Each mutant
//! is read and, when it reads, used (assembled; encoded and decoded); none may panic or hang,
//! and a refused vehicle file must name its file.

#[path = "../../lane-vision/tests/mutate/mod.rs"]
mod mutate;

use std::path::Path;
use std::time::Duration;

use controller::can::candump::{self, Line};
use controller::can::dbc::Database;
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
    // Each signal in turn at a few values, the others at 0 (an omitted one is refused); and
    // each signal alone, which is refused unless something fills the rest.
    for s in &spec.signals {
        for v in [0.0, 1.0, -1.0, 1e308, f64::NAN] {
            let values: Vec<(&str, f64)> = spec
                .signals
                .iter()
                .map(|o| (o.name.as_str(), if o.name == s.name { v } else { 0.0 }))
                .collect();
            if let Ok(f) = spec.encode(&values, 3) {
                let _ = spec.decode(&f);
                for o in &spec.signals {
                    let _ = o.format_value(spec.get(&f.data, &o.name).unwrap_or(v));
                }
            }
            let _ = spec.encode(&[(s.name.as_str(), v)], 3);
        }
        let _ = s.parse_value("1");
        let _ = s.parse_value("D");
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
        // The whole file as `vpt can decode` and `vpt can dump` read it.
        if let Ok(db) = Database::parse(text) {
            for m in &db.messages {
                let _ = db.by_id(m.id, m.extended);
                if let Err(e) = &m.spec {
                    let _ = e.to_string();
                }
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
    // Every format `vpt can decode` reads: cansend's ID#DATA, `candump -l`/`-L` log lines,
    // candump's default output (with timestamps, -a's ASCII, -x's columns), and the frames it
    // sets aside (remote, CAN FD, error frames).
    let seeds: Vec<(String, String)> = [
        "2E4#81FA24008D000000",
        "120#0000010000000A5C",
        "1FFFFFFF#",
        "000002E4#8500000073000000",
        "7FF#00",
        "2E4#81.FA.24.00",
        "(1436509052.249713) vcan0 2E4#81FA24008D000000",
        "(1436509052.249713) can0 120#0000010000000A5C R",
        "  vcan0  2E4   [8]  81 FA 24 00 8D 00 00 00",
        "  vcan0  127   [8]  00 00 00 00 00 30 00 00   '.....0..'",
        " (000.000000)  vcan0  0C8   [8]  F0 00 00 00 00 00 00 00",
        " (2020-12-19 12:04:45.485261)  vcan0  120   [2]  00 01",
        "  can0  TX - -  000002E4   [3]  11 22 33",
        "  can0  20000004   [8]  00 00 00 00 00 00 00 00   ERRORFRAME",
        "(1.0) can0 14C##16A0FFE00606E02",
        "(1.0) can0 2E4#R8",
    ]
    .iter()
    .map(|s| ("candump".to_string(), (*s).to_string()))
    .collect();
    let spec = FrameSpec::from_ron(
        &std::fs::read_to_string("frames/park_steering.ron").expect("frame description"),
    )
    .expect("the shipped frame description");
    let db = Database::from_file(Path::new("../testdata/can/toyota_prius_2010_pt.dbc"))
        .expect("the Prius DBC");
    let seed = 0xCA4D_0001;
    let report = mutate::run("candump", &seeds, CASES, seed, LIMIT, move |_, _, text| {
        let _ = text.parse::<CanFrame>().map(|f| f.to_string());
        match candump::parse_line(text) {
            Ok(Line::Frame(f)) => {
                for spec in [
                    Some(&spec),
                    db.by_id(f.frame.id, f.frame.extended)
                        .and_then(|m| m.spec.as_ref().ok()),
                ]
                .into_iter()
                .flatten()
                {
                    if let Ok(d) = spec.decode(&f.frame) {
                        for (s, (_, v)) in spec.signals.iter().zip(&d.values) {
                            let _ = s.format_value(*v);
                        }
                    }
                }
                let _ = f.frame.to_string();
                Outcome::Used
            }
            Ok(_) => Outcome::Used,
            Err(_) => Outcome::Refused,
        }
    });
    mutate::assert_clean("candump", &report, &seeds, seed, CASES / 50);
}
