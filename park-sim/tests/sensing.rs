//! The sensing errors a scenario may add: a camera pitched other than the pipeline believes
//! and vision latency. Bad values are located errors; the latency is whole control periods;
//! a pitch error changes the rendered image and moves the measured line the way the docs say.

#[path = "../../lane-vision/tests/located/mod.rs"]
mod located;

use std::path::{Path, PathBuf};

use lane_vision::image::Rgb;
use lane_vision::{Camera, LaneMeasurement, LanePipeline, PipelineConfig};
use park_sim::scenario::Start;
use park_sim::track::{Element, TrackConfig};
use park_sim::{Appearance, Scenario, SimError, Simulation, Track, VehicleParams};

fn root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("..")
}

fn camera() -> Camera {
    let file = root().join("lane-vision/cameras/shuttle.ron");
    Camera::from_ron(
        &std::fs::read_to_string(file).expect("camera"),
        "shuttle.ron",
    )
    .expect("camera")
}

fn pipeline_config() -> PipelineConfig {
    let file = root().join("lane-vision/cameras/shuttle-pipeline.ron");
    PipelineConfig::from_ron(
        &std::fs::read_to_string(file).expect("pipeline"),
        "shuttle-pipeline.ron",
    )
    .expect("pipeline")
}

#[test]
fn bad_pitch_errors_and_latencies_are_located() {
    let file = "se.ron";
    let se = std::fs::read_to_string(root().join("park-sim/scenarios/se.ron")).expect("se");
    for (to, field) in [
        (
            "speed_kmh: 20.0, vehicle: (camera_pitch_error_deg: 10.5)",
            "vehicle.camera_pitch_error_deg",
        ),
        (
            "speed_kmh: 20.0, vehicle: (camera_pitch_error_deg: NaN)",
            "vehicle.camera_pitch_error_deg",
        ),
        (
            "speed_kmh: 20.0, vision_latency_s: -0.05",
            "vision_latency_s",
        ),
        ("speed_kmh: 20.0, vision_latency_s: 1.5", "vision_latency_s"),
        ("speed_kmh: 20.0, vision_latency_s: inf", "vision_latency_s"),
    ] {
        let (new, _) = located::edited(&se, "speed_kmh: 20.0", to);
        let start = new.find(to).expect("edited");
        let at = located::line_column(&new, start + to.rfind(": ").expect("key") + 2);
        match Scenario::from_ron(&new, file).expect_err(to) {
            SimError::Value(l) => {
                located::assert_located(&l, file, field, at);
            }
            other => panic!("{to}: not a located error: {other}"),
        }
    }
    // In range they load, and the scene keeps them.
    let (ok, _) = located::edited(
        &se,
        "speed_kmh: 20.0",
        "speed_kmh: 20.0, vehicle: (camera_pitch_error_deg: -2.0), vision_latency_s: 0.05",
    );
    let s = Scenario::from_ron(&ok, file).expect("in range");
    assert_eq!(
        (s.vehicle.camera_pitch_error_deg, s.vision_latency_s),
        (-2.0, 0.05)
    );
}

#[test]
fn latency_is_rounded_to_whole_control_periods() {
    let mut s = scenario(0.0);
    for (latency_s, rate_hz, frames) in [
        (0.0, 20.0, 0),
        (0.05, 20.0, 1),
        (0.02, 20.0, 0),
        (0.025, 20.0, 1),
        (0.2, 20.0, 4),
        (0.05, 30.0, 2),
        (0.05, 0.0, 0),
        (0.05, f64::NAN, 0),
    ] {
        s.vision_latency_s = latency_s;
        assert_eq!(
            s.latency_frames(rate_hz),
            frames,
            "{latency_s} s at {rate_hz} Hz"
        );
    }
}

/// A 40 m straight, the shuttle 10 m along and `offset_m` left of the centre line, parallel.
fn scenario(pitch_error_deg: f64) -> Scenario {
    Scenario {
        name: "straight".into(),
        track: PathBuf::new(),
        speed_kmh: 10.0,
        appearance: Appearance::default(),
        vehicle: VehicleParams {
            camera_pitch_error_deg: pitch_error_deg,
            ..VehicleParams::default()
        },
        start: Start {
            s_m: 10.0,
            offset_m: 0.4,
            yaw_deg: 0.0,
        },
        physics_step_s: 0.001,
        end_margin_m: 10.0,
        laps: 1.0,
        vision_latency_s: 0.0,
    }
}

fn straight() -> Track {
    Track::new(TrackConfig::open(
        "straight",
        vec![Element::Straight { length_m: 40.0 }],
    ))
    .expect("track")
}

/// The frame the scene renders with a pitch error, and what the pipeline (which believes the
/// camera unpitched) measures in it.
fn seen(pitch_error_deg: f64) -> (Rgb, LaneMeasurement) {
    let camera = camera();
    let sim =
        Simulation::with_track(scenario(pitch_error_deg), straight(), &camera).expect("scene");
    let mut pipeline = LanePipeline::new(camera, pipeline_config()).expect("pipeline");
    let mut img = Rgb::default();
    let mut m = None;
    for _ in 0..4 {
        sim.render(&mut img);
        m = Some(pipeline.process(&img).expect("frame").measurement);
    }
    let m = m.expect("measured");
    assert!(!m.lost, "pitch error {pitch_error_deg}: lost");
    (img, m)
}

#[test]
fn a_pitch_error_changes_the_image_and_moves_the_measured_line_as_documented() {
    let (level, m0) = seen(0.0);
    let (down, m_down) = seen(2.0);
    let (up, m_up) = seen(-2.0);
    let differ = |a: &Rgb, b: &Rgb| a.data.iter().zip(&b.data).filter(|(x, y)| x != y).count();
    assert!(differ(&level, &down) > level.data.len() / 20);
    assert!(differ(&level, &up) > level.data.len() / 20);
    // The centre line is 0.4 m to the right (EOD > 0), parallel. Pitched down more than the
    // pipeline believes, the ground seems farther away and the line fans out away from the
    // shuttle: EOA turns towards the line's side (> 0, right) and |EOD| grows; pitched up,
    // the opposite.
    assert!((m0.eod_m - 0.4).abs() < 0.04, "{m0:?}");
    assert!(m0.eoa_deg.abs() < 1.0, "{m0:?}");
    assert!(
        m_down.eoa_deg > m0.eoa_deg + 0.2 && m_up.eoa_deg < m0.eoa_deg - 0.2,
        "EOA: up {:.3}, level {:.3}, down {:.3} deg",
        m_up.eoa_deg,
        m0.eoa_deg,
        m_down.eoa_deg
    );
    assert!(
        m_down.eod_m > m0.eod_m && m_up.eod_m < m0.eod_m,
        "EOD: up {:.4}, level {:.4}, down {:.4} m",
        m_up.eod_m,
        m0.eod_m,
        m_down.eod_m
    );
}

#[test]
fn a_pitch_error_needs_a_camera_with_a_pitch() {
    let text = "Homography(width_px: 320, height_px: 240, image_points: [(0.0, 239.0), (319.0, 239.0), (319.0, 120.0), (0.0, 120.0)], ground_points: [(-1.0, 1.0), (1.0, 1.0), (3.0, 8.0), (-3.0, 8.0)])";
    let homography = Camera::from_ron(text, "h.ron").expect("camera");
    let e = Simulation::with_track(scenario(2.0), straight(), &homography)
        .expect_err("no pitch to change");
    assert!(e.to_string().contains("camera_pitch_error_deg"), "{e}");
    assert!(Simulation::with_track(scenario(0.0), straight(), &homography).is_ok());
}
