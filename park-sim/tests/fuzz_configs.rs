//! Mutation fuzzing of the scenario and track files: 2000 seeded mutants of the files in
//! `scenarios/` and `tracks/` per kind, each loaded and, when it loads, used once (the track
//! sampled and located; a simulation built, rendered and stepped), with no panic, no abort
//! and no case slower than a few seconds.

#[path = "../../lane-vision/tests/mutate/mod.rs"]
mod mutate;

use std::path::{Path, PathBuf};
use std::time::Duration;

use lane_vision::image::Rgb;
use lane_vision::Camera;
use park_sim::scenario::Start;
use park_sim::{Appearance, Scenario, Simulation, Track, VehicleParams};

use mutate::Outcome;

const CASES: usize = 2000;
const LIMIT: Duration = Duration::from_secs(10);

fn dir(sub: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join(sub)
}

fn files(sub: &str) -> Vec<(String, String)> {
    let mut out: Vec<(String, String)> = std::fs::read_dir(dir(sub))
        .expect("dir")
        .map(|e| e.expect("entry").path())
        .filter(|p| p.extension().is_some_and(|x| x == "ron"))
        .map(|p| {
            let name = p.file_name().expect("name").to_string_lossy().into_owned();
            (name, std::fs::read_to_string(&p).expect("readable"))
        })
        .collect();
    out.sort();
    out
}

/// The shuttle camera at 64 x 48 pixels (the same fields of view): the renderer's tables are
/// per pixel, and 2000 full-size ones would take minutes.
fn small_camera() -> Camera {
    Camera::from_ron(
        "Mounted(d_m: 0.0, l_m: 0.0, h_m: 0.8, yaw_deg: 0.0, pitch_deg: 30.0, half_fov_u_deg: 30.0, half_fov_v_deg: 22.5, width_px: 64, height_px: 48)",
        "small.ron",
    )
    .expect("camera")
}

fn refused(file: &str, message: String) -> Outcome {
    if message.starts_with(&format!("{file}:")) {
        Outcome::Refused
    } else {
        Outcome::Unlocated(message)
    }
}

/// Renders and steps `sim` a few periods, turning left.
fn drive(mut sim: Simulation) {
    let mut img = Rgb::default();
    sim.render(&mut img);
    assert_eq!((img.width, img.height), (64, 48));
    for _ in 0..3 {
        sim.step(5.0, 0.05);
    }
    let _ = sim.true_line(4.0);
    let s = sim.metrics().summary(20.0, sim.scenario().speed_mps());
    assert_eq!(s.frames, 3);
}

#[test]
fn mutated_scenarios_never_panic() {
    let seeds = files("scenarios");
    assert!(seeds.len() >= 4, "{seeds:?}");
    let camera = small_camera();
    let seed = 0x5CE7_0001;
    let report = mutate::run(
        "scenario",
        &seeds,
        CASES,
        seed,
        LIMIT,
        move |_, file, text| {
            let mut s = match Scenario::from_ron(text, file) {
                Ok(s) => s,
                Err(e) => return refused(file, e.to_string()),
            };
            if s.track.is_relative() {
                s.track = dir("scenarios").join(&s.track);
            }
            // A mutated track path, or a run over an hour long, is refused here.
            if let Ok(sim) = Simulation::new(s, &camera) {
                drive(sim);
            }
            Outcome::Used
        },
    );
    mutate::assert_clean("scenario", &report, &seeds, seed, CASES / 20);
}

#[test]
fn mutated_tracks_never_panic() {
    let seeds = files("tracks");
    assert!(seeds.len() >= 3, "{seeds:?}");
    let camera = small_camera();
    let seed = 0x7AC4_0001;
    let report = mutate::run("track", &seeds, CASES, seed, LIMIT, move |_, file, text| {
        let track = match Track::from_ron(text, file) {
            Ok(t) => t,
            Err(e) => return refused(file, e.to_string()),
        };
        let len = track.length_m();
        assert!(len > 0.0 && len.is_finite(), "{len}");
        for k in 0..=10 {
            let (x, y, h) = track.pose_at(len * f64::from(k) / 10.0);
            // 1 m left of the centre line is on the road world, whatever the shape.
            let p = track.locate(x - h.sin(), y + h.cos());
            assert!(p.is_some_and(|p| p.d_m.is_finite()), "{p:?}");
            let _ = track.locate_approx(x, y);
        }
        assert!(track.polyline(1.0).len() >= 2);
        let scenario = Scenario {
            name: file.to_string(),
            track: PathBuf::new(),
            speed_kmh: 10.0,
            appearance: Appearance::default(),
            vehicle: VehicleParams::default(),
            start: Start::default(),
            physics_step_s: 0.001,
            end_margin_m: 10.0,
            laps: 1.0,
            vision_latency_s: 0.0,
        };
        if let Ok(sim) = Simulation::with_track(scenario, track, &camera) {
            drive(sim);
        }
        Outcome::Used
    });
    mutate::assert_clean("track", &report, &seeds, seed, CASES / 20);
}
