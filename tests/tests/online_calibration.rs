//! The online calibration in the closed loop: the simulated camera pitched 2 deg off the
//! vehicle's camera file, the paper's controller driving through the vehicle's own loop. On a
//! shortened E-V (a straight, then one of the park loop's 8 m turns, with its tree shadows)
//! the estimator recovers the pitch and tracking stays within 0.02 m of the run without the
//! error (the "within 0.02 m of Table 2"); so it does in SET-V's 5 m turn (with the
//! 20 m straight before it, and 14 m after), where at -2 deg the loop stopped the car after 7 s
//! while the pipeline kept its lines' filters across the warp's rebuild.

mod common;

use std::path::Path;

use common::root;
use controller::sim::{RunOptions, SimRun};
use lane_vision::online::OnlineConfig;
use park_sim::Scenario;

/// One run of `scenario` (a file under park-sim/scenarios) with `controller` (under
/// controller/configs) on `track_file`, the camera pitched `error_deg` off its file.
fn run_on(
    scenario: &str,
    controller: &str,
    track_file: &Path,
    error_deg: f64,
    online: bool,
) -> SimRun {
    run_drawing(
        scenario,
        controller,
        track_file,
        error_deg,
        online,
        (0.0, false),
    )
}

/// [`run_on`] with a vision latency (seconds), drawing every pixel of every frame where
/// `full_frames` is set.
fn run_drawing(
    scenario: &str,
    controller: &str,
    track_file: &Path,
    error_deg: f64,
    online: bool,
    (latency_s, full_frames): (f64, bool),
) -> SimRun {
    let mut scenario = Scenario::load(&root().join("park-sim/scenarios").join(scenario)).unwrap();
    scenario.track = track_file.to_path_buf();
    scenario.vehicle.camera_pitch_error_deg = error_deg;
    scenario.vision_latency_s = latency_s;
    let controller_file = root().join("controller/configs").join(controller);
    let controller = controller::sim::load_controller(&controller_file).unwrap();
    controller::sim::run(
        &format!("{} short", scenario.name),
        &root().join("controller/configs/vehicle.ron"),
        scenario,
        &controller,
        controller_file.parent().unwrap(),
        RunOptions {
            online_calibration: online.then(OnlineConfig::default),
            full_frames,
            ..RunOptions::default()
        },
    )
    .unwrap()
}

/// Runs without the error, then at +2 and -2 deg with the estimator off and on; asserts the
/// runs with the estimator on complete on the road, apply a pitch within 0.3 deg of the
/// rendering camera's, and keep the midpoint's max error within 0.02 m of the run without
/// the error.
fn check_both_errors(scenario: &str, controller: &str, track_file: &Path) {
    let run = |error, online| run_on(scenario, controller, track_file, error, online);
    let base = run(0.0, false);
    let mut report = vec![format!(
        "{scenario}: no error, estimator off: mid max {:.3} m, RMS {:.3} m",
        base.summary.mid_max_m, base.summary.mid_rms_m
    )];
    for error in [2.0, -2.0] {
        let off = run(error, false);
        let on = run(error, true);
        let est = on.online.expect("the estimator ran");
        report.push(format!(
            "{error:+} deg: estimator off mid max {:.3} m, RMS {:.3} m; on {:.3} m, RMS {:.3} m; {}",
            off.summary.mid_max_m,
            off.summary.mid_rms_m,
            on.summary.mid_max_m,
            on.summary.mid_rms_m,
            est.summary()
        ));
        assert!(
            on.completed() && !on.summary.left_road,
            "{error}: {report:?}"
        );
        assert!(
            (est.applied_pitch_deg - (30.0 + error)).abs() <= 0.3,
            "{error}: {report:?}"
        );
        assert!(
            on.summary.mid_max_m <= base.summary.mid_max_m + 0.02,
            "{error}: {report:?}"
        );
    }
    eprintln!("{}", report.join("\n"));
}

#[test]
fn a_camera_pitched_2_deg_off_tracks_the_park_loops_turn_as_well_with_the_online_calibration() {
    // 15 m of straight (108 frames at 10 km/h) before the 8 m turn: the estimate settles there.
    let (dir, track_file) = common::left_turn_track("vpt-online-e-v", 15.0, 8.0);
    check_both_errors("e-v.ron", "e-v.ron", &track_file);
    std::fs::remove_dir_all(&dir).ok();
}

#[test]
fn a_camera_pitched_2_deg_off_tracks_the_5_m_turn_as_well_with_the_online_calibration() {
    // Table 2's SET-V: 20 m of straight (144 frames at 10 km/h) before the turn, where the
    // estimate settles. (With 12 m the -2 deg estimate was applied only after the turn: it
    // needs 30 frames with straight lines, and the turn is in the view 5 m before it.)
    let (dir, track_file) = common::turn_track("vpt-online", 20.0);
    check_both_errors("set-v.ron", "set-v.ron", &track_file);
    std::fs::remove_dir_all(&dir).ok();
}

#[test]
fn frames_drawn_only_where_the_view_reads_them_change_nothing_even_when_the_view_is_corrected() {
    // The simulator draws a frame only where the pipeline's bird's-eye view samples it; the
    // online calibration replaces the view within the first seconds, and the drawn pixels
    // must follow it (a frame drawn for the old view would leave the new one's pixels black).
    // With 50 ms of latency a frame is delivered a control period after it was taken, so a
    // frame taken before the correction is read by the corrected view.
    let (dir, track_file) = common::left_turn_track("vpt-drawn", 15.0, 8.0);
    for latency_s in [0.0, 0.05] {
        let run = |full| {
            let how = (latency_s, full);
            run_drawing("e-v.ron", "e-v.ron", &track_file, 2.0, true, how)
        };
        let (part, whole) = (run(false), run(true));
        let est = part.online.expect("the estimator ran");
        assert!(
            est.rebuilds > 0,
            "the view was never corrected: {}",
            est.summary()
        );
        assert_eq!(part.records.len(), whole.records.len());
        for (k, (p, w)) in part.records.iter().zip(&whole.records).enumerate() {
            let what = |r: &controller::run::FrameRecord| {
                (r.measurement, r.cte, r.command_deg, r.stopping)
            };
            assert_eq!(what(p), what(w), "latency {latency_s} s, frame {k}");
        }
        assert!(part.samples == whole.samples, "latency {latency_s} s");
        // The pictures are drawn whole either way.
        assert!(
            part.worst.as_ref().map(|w| (w.0, &w.2.data))
                == whole.worst.as_ref().map(|w| (w.0, &w.2.data)),
            "latency {latency_s} s"
        );
    }
    std::fs::remove_dir_all(&dir).ok();
}
