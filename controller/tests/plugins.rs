//! The four lateral controllers, chosen by name in RON, and their sign conventions: a vehicle
//! right of its line or path steers left (> 0), and the other way round.

use std::path::Path;

use controller::plugins::{build, ControllerConfig, Observation, Pose, ReferencePath, PLUGINS};
use lane_vision::LaneMeasurement;

fn from_ron(text: &str) -> Box<dyn controller::plugins::LateralController> {
    let cfg = ControllerConfig::from_ron(text, "test.ron").unwrap_or_else(|e| panic!("{e}"));
    build(&cfg, Path::new("configs")).unwrap_or_else(|e| panic!("{e}"))
}

fn lane(eod: f64, eoa: f64) -> LaneMeasurement {
    LaneMeasurement::ideal(eod, eoa, 0.0)
}

#[test]
fn fuzzy_pid_first_step_is_the_hand_computed_one() {
    let text = std::fs::read_to_string("configs/se-fc.ron").expect("config");
    let mut c = from_ron(&text);
    assert_eq!(c.name(), "FuzzyPid");
    let l = lane(0.3, -2.0);
    let obs = Observation {
        lane: Some(&l),
        ..Observation::default()
    };
    let deg = c.update(&obs, 0.05).expect("steers");
    // CTE = 0.344156 (see fuzzy-engine's tests); first step: -(Kp + Ki + Kd) CTE, with
    // se-fc.ron's Kp = 11.94, Ki = 16.2, Kd = 4.6 (sum 32.74).
    let cte = c.last_cte().expect("cte");
    assert!((cte - 0.344_155_844_155_844).abs() < 1e-12);
    assert!((deg + 32.74 * cte).abs() < 1e-12, "{deg}");
    assert!(deg < 0.0, "line to the right: steer right");
    c.reset();
    assert_eq!(
        c.update(&obs, 0.05).expect("steers"),
        deg,
        "reset restores the start"
    );
    let missing = c
        .update(&Observation::default(), 0.05)
        .expect_err("no lane");
    assert_eq!(missing.to_string(), "FuzzyPid needs a lane measurement");
}

#[test]
fn crisp_pid_uses_the_fuzzy_stages_average_slopes() {
    let mut c = from_ron("Pid(pid: (kp: 10.0, ki: 10.0, kd: 4.0))");
    let l = lane(0.35, 20.0);
    let deg = c
        .update(
            &Observation {
                lane: Some(&l),
                ..Observation::default()
            },
            0.05,
        )
        .expect("steers");
    assert!((c.last_cte().expect("cte") - 1.0).abs() < 1e-12);
    assert!((deg + 24.0).abs() < 1e-12);
}

fn straight_path() -> ReferencePath {
    ReferencePath::new((0..=50).map(|i| (f64::from(i), 0.0)).collect()).expect("path")
}

#[test]
fn pure_pursuit_and_stanley_steer_back_to_the_path() {
    let path = straight_path();
    for text in [
        "PurePursuit(lookahead: Fixed(8.0))",
        "PurePursuit(lookahead: Speed(gain_s: 1.0, min_m: 2.0, max_m: 10.0))",
        "Stanley(k: 1.0)",
    ] {
        let mut c = from_ron(text);
        // Right of the path (y < 0), heading along it: steer left.
        let right = Observation {
            pose: Some(Pose {
                x_m: 5.0,
                y_m: -0.5,
                yaw_rad: 0.0,
            }),
            path: Some(&path),
            speed_mps: 2.8,
            ..Observation::default()
        };
        let left = Observation {
            pose: Some(Pose {
                x_m: 5.0,
                y_m: 0.5,
                yaw_rad: 0.0,
            }),
            ..right
        };
        let on = Observation {
            pose: Some(Pose {
                x_m: 5.0,
                y_m: 0.0,
                yaw_rad: 0.0,
            }),
            ..right
        };
        let (r, l, o) = (
            c.update(&right, 0.05).expect("steers"),
            c.update(&left, 0.05).expect("steers"),
            c.update(&on, 0.05).expect("steers"),
        );
        assert!(r > 0.0 && l < 0.0 && o.abs() < 1e-9, "{text}: {r} {l} {o}");
        assert!((r + l).abs() < 1e-9, "{text}: symmetric");
        assert!(
            c.update(&Observation::default(), 0.05).is_err(),
            "{text} needs a pose"
        );
    }
}

#[test]
fn pure_pursuit_matches_the_bicycle_geometry() {
    // Vehicle at the origin heading +x, goal 8 m along the path y = 1 ... arc through the goal.
    let path = ReferencePath::new(vec![(0.0, 1.0), (100.0, 1.0)]).expect("path");
    let mut c = from_ron("PurePursuit(lookahead: Fixed(8.0), wheelbase_m: 2.0)");
    let obs = Observation {
        pose: Some(Pose {
            x_m: 0.0,
            y_m: 0.0,
            yaw_rad: 0.0,
        }),
        path: Some(&path),
        speed_mps: 2.8,
        ..Observation::default()
    };
    let deg = c.update(&obs, 0.05).expect("steers");
    let (gx, gy) = (8.0f64, 1.0f64);
    let alpha = gy.atan2(gx);
    let want = (2.0 * 2.0 * alpha.sin() / gx.hypot(gy)).atan().to_degrees();
    assert!((deg - want).abs() < 1e-9, "{deg} vs {want}");
}

#[test]
fn stanley_heading_term() {
    let path = straight_path();
    let mut c = from_ron("Stanley(k: 1.0, wheelbase_m: 2.0)");
    // On the path but yawed 10 deg to the right: steer 10 deg left (plus nothing lateral).
    let yaw = -10f64.to_radians();
    let obs = Observation {
        pose: Some(Pose {
            x_m: 5.0 - 2.0 * yaw.cos(),
            y_m: -2.0 * yaw.sin(),
            yaw_rad: yaw,
        }),
        path: Some(&path),
        speed_mps: 2.8,
        ..Observation::default()
    };
    let deg = c.update(&obs, 0.05).expect("steers");
    assert!((deg - 10.0).abs() < 1e-9, "{deg}");
}

#[test]
fn configuration_errors_name_the_problem() {
    let e = ControllerConfig::from_ron("Lqr(q: 1.0)", "vehicle.ron").expect_err("unknown plugin");
    let s = e.to_string();
    assert!(
        s.starts_with("vehicle.ron:1:1:")
            && s.contains("Lqr")
            && s.contains("plugins: FuzzyPid, Pid, PurePursuit, Stanley"),
        "{s}"
    );
    let e = ControllerConfig::from_ron("Stanley(k: 1.0, gain: 2.0)", "v.ron")
        .expect_err("unknown field");
    assert!(e.to_string().contains("gain"), "{e}");
    let cfg = ControllerConfig::from_ron("Stanley(k: -1.0)", "v.ron").expect("parses");
    assert!(build(&cfg, Path::new(".")).is_err());
    let cfg = ControllerConfig::from_ron(
        r#"FuzzyPid(ruleset: "missing.ron", pid: (kp: 1.0, ki: 1.0, kd: 0.0))"#,
        "v.ron",
    )
    .expect("parses");
    let e = build(&cfg, Path::new("configs"))
        .err()
        .expect("missing ruleset");
    assert!(e.to_string().contains("missing.ron: cannot read"), "{e}");
    assert_eq!(PLUGINS.len(), 4);
}
