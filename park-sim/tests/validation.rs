//! Scenario and track files are checked when they load: every value out of range is refused
//! with its file, line, column and field, and a run cannot be made to allocate gigabytes, last
//! for hours or panic on a control period it cannot step.

#[path = "../../lane-vision/tests/located/mod.rs"]
mod located;

use std::path::{Path, PathBuf};

use lane_vision::Camera;
use park_sim::scenario::{Start, MAX_RUN_S};
use park_sim::track::{Element, TrackConfig};
use park_sim::{Appearance, Scenario, SimError, Simulation, Track, VehicleParams};

fn dir(sub: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join(sub)
}

fn read(sub: &str, name: &str) -> String {
    std::fs::read_to_string(dir(sub).join(name)).expect("file")
}

use located::{edited, line_column};

/// Asserts that `e` is a located value error at `at` naming `field`, and returns its message.
fn assert_located(e: &SimError, file: &str, field: &str, at: (usize, usize)) -> String {
    match e {
        SimError::Value(l) => located::assert_located(l, file, field, at),
        other => panic!("not a located value error: {other}"),
    }
}

fn track_error(file: &str, from: &str, to: &str, field: &str) -> String {
    let (text, at) = edited(&read("tracks", file), from, to);
    let e = Track::from_ron(&text, file).expect_err("refused");
    assert_located(&e, file, field, at)
}

fn scenario_error(file: &str, text: &str, from: &str, to: &str, field: &str) -> String {
    let (text, at) = edited(text, from, to);
    let e = Scenario::from_ron(&text, file).expect_err("refused");
    assert_located(&e, file, field, at)
}

fn camera() -> Camera {
    let file = dir("../lane-vision/cameras").join("shuttle.ron");
    Camera::from_ron(
        &std::fs::read_to_string(file).expect("camera"),
        "shuttle.ron",
    )
    .expect("camera")
}

#[test]
fn the_shipped_files_load() {
    for f in ["park-loop.ron", "curve20.ron", "turn5.ron"] {
        Track::load(&dir("tracks").join(f)).unwrap_or_else(|e| panic!("{e}"));
    }
    for f in ["e-v.ron", "e-vn.ron", "se.ron", "set-v.ron"] {
        let s = Scenario::load(&dir("scenarios").join(f)).unwrap_or_else(|e| panic!("{e}"));
        Track::load(&s.track).unwrap_or_else(|e| panic!("{e}"));
    }
}

#[test]
fn a_straight_of_1e9_m_is_refused_before_any_allocation() {
    // It used to build a grid of 1e9 x 28 cells: an allocation failure that aborts the run.
    let m = track_error(
        "turn5.ron",
        "Straight(length_m: 25.0)",
        "Straight(length_m: 1e9)",
        "elements[2].length_m",
    );
    assert!(m.contains("10000"), "{m}");
}

#[test]
fn a_track_of_many_moderate_elements_is_refused_by_its_length() {
    let mut text = read("tracks", "curve20.ron");
    let at = text
        .find("Straight(length_m: 30.0)")
        .expect("last straight");
    let extra = "Straight(length_m: 9000.0), Straight(length_m: 2000.0), ";
    text.insert_str(at, extra);
    let e = Track::from_ron(&text, "curve20.ron").expect_err("too long");
    let m = assert_located(
        &e,
        "curve20.ron",
        "elements[5]",
        line_column(
            &text,
            at + extra.find("Straight(length_m: 2000").expect("2000"),
        ),
    );
    assert!(m.contains("more than 10000 m"), "{m}");
}

#[test]
fn track_values_out_of_range_are_refused_where_they_are_written() {
    for (file, from, to, field) in [
        (
            "curve20.ron",
            "Straight(length_m: 20.0)",
            "Straight(length_m: NaN)",
            "elements[0].length_m",
        ),
        (
            "curve20.ron",
            "Straight(length_m: 20.0)",
            "Straight(length_m: -1.0)",
            "elements[0].length_m",
        ),
        (
            "curve20.ron",
            "radius_m: 20.0, angle_deg: 90.0",
            "radius_m: 1.0, angle_deg: 90.0",
            "elements[1].radius_m",
        ),
        (
            "curve20.ron",
            "radius_m: 20.0, angle_deg: 90.0",
            "radius_m: inf, angle_deg: 90.0",
            "elements[1].radius_m",
        ),
        (
            "turn5.ron",
            "angle_deg: 90.0",
            "angle_deg: 0.0",
            "elements[1].angle_deg",
        ),
        (
            "turn5.ron",
            "angle_deg: 90.0",
            "angle_deg: 1e308",
            "elements[1].angle_deg",
        ),
        ("turn5.ron", "x_m: 0.0", "x_m: NaN", "start.x_m"),
        ("turn5.ron", "yaw_deg: 0.0", "yaw_deg: inf", "start.yaw_deg"),
        (
            "turn5.ron",
            "elements: [",
            "road_width_m: 0.5, elements: [",
            "road_width_m",
        ),
        (
            "turn5.ron",
            "elements: [",
            "line_width_m: -0.1, elements: [",
            "line_width_m",
        ),
        (
            "turn5.ron",
            "elements: [",
            "road_width_m: 1e9, elements: [",
            "road_width_m",
        ),
    ] {
        track_error(file, from, to, field);
    }
    let e = Track::from_ron(
        "(name: \"t\", start: (x_m: 0.0, y_m: 0.0, yaw_deg: 0.0), elements: [])",
        "t.ron",
    )
    .expect_err("empty");
    assert_located(&e, "t.ron", "elements", (1, 66));
}

#[test]
fn a_track_spread_over_kilometres_is_refused_by_its_grid() {
    // 9.6 km of track, but its 2.4 km square spiral needs a grid of 5.8 million cells.
    let mut elements = Vec::new();
    for _ in 0..4 {
        elements.push(Element::Straight { length_m: 2390.0 });
        elements.push(Element::Arc {
            radius_m: 5.0,
            angle_deg: 90.0,
        });
    }
    let e = Track::new(TrackConfig::open("spiral", elements)).expect_err("grid");
    assert!(e.starts_with("elements: ") && e.contains("cells"), "{e}");
}

#[test]
fn a_speed_of_a_thousandth_km_h_is_refused() {
    let m = scenario_error(
        "se.ron",
        &read("scenarios", "se.ron"),
        "speed_kmh: 20.0",
        "speed_kmh: 0.001",
        "speed_kmh",
    );
    assert!(m.contains("[1, 60]"), "{m}");
}

#[test]
fn scenario_values_out_of_range_are_refused_where_they_are_written() {
    let ev = read("scenarios", "e-v.ron");
    let evn = read("scenarios", "e-vn.ron");
    let se = read("scenarios", "se.ron");
    for (file, text, from, to, field) in [
        (
            "se.ron",
            &se,
            "speed_kmh: 20.0",
            "speed_kmh: NaN",
            "speed_kmh",
        ),
        (
            "se.ron",
            &se,
            "speed_kmh: 20.0",
            "speed_kmh: -5.0",
            "speed_kmh",
        ),
        (
            "e-v.ron",
            &ev,
            "per_100m: 6.0",
            "per_100m: 1e308",
            "appearance.shadows.per_100m",
        ),
        (
            "e-v.ron",
            &ev,
            "darkness: 0.45",
            "darkness: NaN",
            "appearance.shadows.darkness",
        ),
        (
            "e-vn.ron",
            &evn,
            "ambient: 0.08",
            "ambient: inf",
            "appearance.night.ambient",
        ),
        (
            "e-vn.ron",
            &evn,
            "noise_sigma: 6.0",
            "noise_sigma: -1.0",
            "appearance.night.noise_sigma",
        ),
        (
            "e-vn.ron",
            &evn,
            "half_angle_deg: 32.0",
            "half_angle_deg: 90.0",
            "appearance.night.half_angle_deg",
        ),
        (
            "se.ron",
            &se,
            "speed_kmh: 20.0",
            "speed_kmh: 20.0, physics_step_s: 1e-300",
            "physics_step_s",
        ),
        (
            "se.ron",
            &se,
            "speed_kmh: 20.0",
            "speed_kmh: 20.0, laps: inf",
            "laps",
        ),
        (
            "se.ron",
            &se,
            "speed_kmh: 20.0",
            "speed_kmh: 20.0, end_margin_m: NaN",
            "end_margin_m",
        ),
        (
            "se.ron",
            &se,
            "speed_kmh: 20.0",
            "speed_kmh: 20.0, start: (s_m: NaN)",
            "start.s_m",
        ),
        (
            "se.ron",
            &se,
            "speed_kmh: 20.0",
            "speed_kmh: 20.0, start: (offset_m: 1e9)",
            "start.offset_m",
        ),
        (
            "se.ron",
            &se,
            "speed_kmh: 20.0",
            "speed_kmh: 20.0, vehicle: (wheelbase_m: -2.0)",
            "vehicle.wheelbase_m",
        ),
        (
            "se.ron",
            &se,
            "speed_kmh: 20.0",
            "speed_kmh: 20.0, vehicle: (camera_ahead_m: NaN)",
            "vehicle.camera_ahead_m",
        ),
        (
            "se.ron",
            &se,
            "speed_kmh: 20.0",
            "speed_kmh: 20.0, vehicle: (actuator_rate_deg_s: -60.0)",
            "vehicle.actuator_rate_deg_s",
        ),
        (
            "se.ron",
            &se,
            "speed_kmh: 20.0",
            "speed_kmh: 20.0, appearance: (samples: 9)",
            "appearance.samples",
        ),
        (
            "se.ron",
            &se,
            "speed_kmh: 20.0",
            "speed_kmh: 20.0, appearance: (centre_dash_m: Some((1.0, 0.0)))",
            "appearance.centre_dash_m[0][1]",
        ),
    ] {
        // The value is the last `key: value` of `to`, or the second number of a pair.
        let (new, _) = edited(text, from, to);
        let start = new.find(to).expect("edited");
        let value = if field.ends_with(']') {
            to.rfind(", ").expect("pair") + 2
        } else {
            to.rfind(": ").expect("key") + 2
        };
        let at = line_column(&new, start + value);
        let e = Scenario::from_ron(&new, file).expect_err(field);
        assert_located(&e, file, field, at);
    }
}

fn scenario(track: &str, speed_kmh: f64) -> Scenario {
    Scenario {
        name: "test".into(),
        track: dir("tracks").join(track),
        speed_kmh,
        appearance: Appearance::default(),
        vehicle: VehicleParams::default(),
        start: Start::default(),
        physics_step_s: 0.001,
        end_margin_m: 10.0,
        laps: 1.0,
        vision_latency_s: 0.0,
    }
}

#[test]
fn a_run_that_would_last_over_an_hour_is_refused() {
    // 100 laps of the 558.5 m loop at 10 km/h: 5.6 hours.
    let mut s = scenario("park-loop.ron", 10.0);
    s.laps = 100.0;
    let e = Simulation::new(s, &camera()).expect_err("hours");
    assert!(
        e.to_string().contains(&format!("more than {MAX_RUN_S} s")),
        "{e}"
    );
    // One lap is 201 s.
    Simulation::new(scenario("park-loop.ron", 10.0), &camera()).expect("one lap");
}

#[test]
fn a_negative_control_rate_ends_the_run_instead_of_panicking() {
    // `vpt` steps by 1 / rate_hz: a rate of -20 Hz asked for -0.05 s, and the actuator's rate
    // limit `clamp(-rate, rate)` panicked on its reversed bounds.
    for period_s in [-0.05, 0.0, f64::NAN, f64::INFINITY, 1e6] {
        let mut sim = Simulation::new(scenario("turn5.ron", 10.0), &camera()).expect("sim");
        sim.step(5.0, 0.05);
        let (t, pose) = (sim.time_s(), sim.pose());
        assert!(!sim.finished() && sim.fault().is_none());
        sim.step(5.0, period_s);
        assert!(sim.finished(), "{period_s}");
        assert!(
            sim.fault().is_some_and(|f| f.contains("control period")),
            "{period_s}"
        );
        assert_eq!((sim.time_s(), sim.pose()), (t, pose), "nothing moved");
    }
}

#[test]
fn the_vehicle_ignores_a_backward_step() {
    let mut v = park_sim::Vehicle::new(VehicleParams::default(), 0.0, 0.0, 0.0);
    v.step(10.0, 2.0, 0.05);
    let before = v.state;
    v.step(10.0, 2.0, -0.05);
    v.step(10.0, 2.0, f64::NAN);
    assert_eq!(v.state, before);
    // Parameters that skipped their check do not panic either.
    let mut odd = park_sim::Vehicle::new(
        VehicleParams {
            max_steer_deg: f64::NAN,
            actuator_rate_deg_s: -1.0,
            ..VehicleParams::default()
        },
        0.0,
        0.0,
        0.0,
    );
    odd.step(10.0, 2.0, 0.05);
}

#[test]
fn an_infinite_rate_summary_does_not_overflow() {
    let mut sim = Simulation::new(scenario("turn5.ron", 10.0), &camera()).expect("sim");
    for _ in 0..5 {
        sim.step(0.0, 0.05);
    }
    let s = sim.metrics().summary(f64::INFINITY, 2.78);
    assert_eq!(s.frames, 5);
    assert!(s.tightest_radius_m.is_infinite());
}

#[test]
fn a_renderer_of_too_many_samples_is_refused() {
    let text = "Mounted(d_m: 0.0, l_m: 0.0, h_m: 0.8, yaw_deg: 0.0, pitch_deg: 30.0, half_fov_u_deg: 30.0, half_fov_v_deg: 22.5, width_px: 4096, height_px: 4096)";
    let big = Camera::from_ron(text, "big.ron").expect("a 4096x4096 camera is allowed");
    let track = Track::load(&dir("tracks").join("turn5.ron")).expect("track");
    let a = Appearance {
        samples: 8,
        ..Appearance::default()
    };
    // 4096 x 4096 x 64 ground points, 8.6 GB, were allocated before.
    let e = park_sim::Renderer::new(&big, 2.0, &track, &a).expect_err("samples");
    assert!(e.starts_with("appearance: samples: "), "{e}");
}
