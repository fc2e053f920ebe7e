//! The online calibration (lane_vision::online) on the simulated shuttle: the rendering camera
//! pitched off its file (`vehicle.camera_pitch_error_deg`), the pipeline reading the file, the
//! car driven straight along a straight road. The estimate converges to the rendering camera's
//! pitch; without the estimator, the pitch error shows as a wrong lane width.

use std::path::{Path, PathBuf};

use lane_vision::camera::{CameraConfig, MountedCamera};
use lane_vision::image::Rgb;
use lane_vision::online::{OnlineConfig, OnlineEstimate};
use lane_vision::{Camera, LanePipeline, PipelineConfig};
use park_sim::track::{Element, TrackConfig};
use park_sim::{Scenario, Simulation, Track};

fn root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("..")
}

fn camera() -> Camera {
    let file = root().join("lane-vision/cameras/shuttle.ron");
    Camera::from_ron(&std::fs::read_to_string(&file).unwrap(), "shuttle.ron").unwrap()
}

fn pipeline_config(online: bool) -> PipelineConfig {
    let file = root().join("lane-vision/cameras/shuttle-pipeline.ron");
    let mut c = PipelineConfig::from_ron(
        &std::fs::read_to_string(file).unwrap(),
        "shuttle-pipeline.ron",
    )
    .unwrap();
    c.online = online.then(OnlineConfig::default);
    c
}

/// The simulated speed, km/h, and control period, seconds (as the shuttle's loop).
const SPEED_KMH: f64 = 10.0;
const PERIOD_S: f64 = 0.05;
/// The lane's width between the edge lines' centres, metres (the park's road).
const LANE_M: f64 = 3.5;

struct Drive {
    /// Per frame, the pitch the pipeline warped with after it, degrees.
    applied_deg: Vec<f64>,
    /// Per frame, the lane's width at 4 m between the fitted edge lines, where both were seen.
    width_m: Vec<Option<f64>>,
    estimate: Option<OnlineEstimate>,
}

/// `frames` frames of the car driving straight down a straight road, its camera pitched
/// `error_deg` off the file, with the estimator on or off.
fn drive(error_deg: f64, online: bool, frames: usize) -> Drive {
    let track = Track::new(TrackConfig::open(
        "straight",
        vec![Element::Straight { length_m: 80.0 }],
    ))
    .unwrap();
    let text = format!(
        "(name: \"straight\", track: \"-\", speed_kmh: {SPEED_KMH}, \
         vehicle: (camera_pitch_error_deg: {error_deg}))"
    );
    let scenario = Scenario::from_ron(&text, "test.ron").unwrap();
    let camera = camera();
    let mut sim = Simulation::with_track(scenario, track, &camera).unwrap();
    let config = pipeline_config(online);
    let (left, right) = (
        config.lines.iter().position(|l| l.name == "left").unwrap(),
        config.lines.iter().position(|l| l.name == "right").unwrap(),
    );
    let mut pipeline = LanePipeline::new(camera, config).unwrap();
    let mut img = Rgb::default();
    let mut out = Drive {
        applied_deg: Vec::new(),
        width_m: Vec::new(),
        estimate: None,
    };
    for _ in 0..frames {
        sim.render(&mut img);
        pipeline.process(&img).unwrap();
        if std::env::var_os("ONLINE_DEBUG").is_some() {
            let seen: Vec<usize> = pipeline
                .fits()
                .iter()
                .map(|f| f.map_or(0, |f| f.windows_seen))
                .collect();
            eprintln!(
                "{seen:?} {:?}",
                pipeline.online().map(|o| (o.frames_used, o.pitch_deg))
            );
        }
        let fits = pipeline.fits();
        out.width_m.push(match (fits[left], fits[right]) {
            (Some(l), Some(r)) => Some(r.x_at(4.0) - l.x_at(4.0)),
            _ => None,
        });
        let Camera::Mounted { config, .. } = pipeline.camera() else {
            unreachable!()
        };
        out.applied_deg.push(config.pitch_deg);
        sim.step(0.0, PERIOD_S);
    }
    out.estimate = pipeline.online();
    out
}

/// The first frame from which the applied pitch stays within `tol` of `truth`.
fn settled(applied: &[f64], truth: f64, tol: f64) -> Option<usize> {
    let last_out = applied.iter().rposition(|p| (p - truth).abs() > tol);
    match last_out {
        None => Some(0),
        Some(k) if k + 1 < applied.len() => Some(k + 1),
        Some(_) => None,
    }
}

/// The lane width error 4 m ahead that warping with `applied_deg` leaves where the camera is
/// pitched at `truth_deg`: an edge line's point at 4 m through the warping camera, back onto
/// the ground through the true one, scales the width (the view is wrong by this much even
/// with a perfect pipeline).
fn width_error_of_pitch(truth_deg: f64, applied_deg: f64) -> f64 {
    let Camera::Mounted { config, .. } = camera() else {
        unreachable!()
    };
    let at = |pitch_deg: f64| {
        Camera::new(CameraConfig::Mounted(MountedCamera {
            pitch_deg,
            ..config.clone()
        }))
        .unwrap()
    };
    let (truth, applied) = (at(truth_deg), at(applied_deg));
    let half = LANE_M / 2.0;
    let (u, v) = applied.ground_to_pixel(half, 4.0).unwrap();
    let (x_true, _) = truth.pixel_to_ground(u, v).unwrap();
    (LANE_M * half / x_true - LANE_M).abs()
}

fn median_width_error(w: &[Option<f64>]) -> f64 {
    let mut e: Vec<f64> = w.iter().flatten().map(|w| (w - LANE_M).abs()).collect();
    assert!(
        e.len() > 20,
        "both edge lines seen in only {} frames",
        e.len()
    );
    e.sort_by(f64::total_cmp);
    e[e.len() / 2]
}

const FRAMES: usize = 300;

#[test]
fn a_camera_pitched_2_deg_off_its_file_is_recovered_within_0_3_deg() {
    let file = 30.0;
    let m_per_frame = SPEED_KMH / 3.6 * PERIOD_S;
    for error in [2.0, -2.0] {
        let truth = file + error;
        let on = drive(error, true, FRAMES);
        let est = on.estimate.unwrap();
        let pitch = est.pitch_deg.expect("an estimate");
        assert!(
            (pitch - truth).abs() <= 0.3,
            "error {error}: estimate {pitch:.3} deg, the camera is at {truth} deg: {est:?}"
        );
        let at = settled(&on.applied_deg, truth, 0.3).unwrap_or_else(|| {
            panic!(
                "error {error}: the applied pitch never settles within 0.3 deg of {truth}: {:?}",
                &on.applied_deg[on.applied_deg.len() - 10..]
            )
        });
        // Converged within the first 150 frames (21 m at 10 km/h) and stays.
        assert!(at <= 150, "error {error}: settled only at frame {at}");
        let off = drive(error, false, FRAMES);
        let (e_off, e_on) = (
            median_width_error(&off.width_m),
            median_width_error(&on.width_m[at..]),
        );
        eprintln!(
            "pitch error {error:+} deg: estimate {pitch:.3} deg (spread {:.3}), applied {:.3} deg, \
             within 0.3 deg from frame {at} ({:.1} m), {} rebuilds, {} of {} frames used; \
             lane width error at 4 m: {e_off:.3} m without the estimator, {e_on:.3} m with it \
             ({:.3} m from the pitch left)",
            est.pitch_spread_deg,
            est.applied_pitch_deg,
            at as f64 * m_per_frame,
            est.rebuilds,
            est.frames_used,
            est.frames_seen,
            width_error_of_pitch(truth, est.applied_pitch_deg),
        );
        // Without it the lane is measured wrong by the error the estimator corrects; with it,
        // as well as the applied pitch allows (the view's own error from the pitch left, about
        // 0.05 m for 0.17 deg, and a centimetre for the fits).
        assert!(e_off > 0.2, "error {error}: width off by {e_off:.3} m");
        let allowed = width_error_of_pitch(truth, est.applied_pitch_deg) + 0.01;
        assert!(
            e_on < allowed,
            "error {error}: width off by {e_on:.3} m, {allowed:.3} m allowed"
        );
    }
}

#[test]
fn with_no_pitch_error_the_estimate_stays_at_the_file() {
    let on = drive(0.0, true, FRAMES);
    let est = on.estimate.unwrap();
    let pitch = est.pitch_deg.expect("an estimate");
    eprintln!(
        "no error: estimate {pitch:.3} deg (spread {:.3}), applied pitch within [{:.3}, {:.3}] deg, {} rebuilds",
        est.pitch_spread_deg,
        on.applied_deg.iter().copied().fold(f64::INFINITY, f64::min),
        on.applied_deg.iter().copied().fold(f64::NEG_INFINITY, f64::max),
        est.rebuilds
    );
    assert!((pitch - 30.0).abs() <= 0.3, "{est:?}");
    assert!(
        on.applied_deg.iter().all(|p| (p - 30.0).abs() <= 0.3),
        "{:?}",
        on.applied_deg
    );
}
