//! The virtual park scene end to end: the renderer and lane-vision agree on where the line is,
//! and a shortened SET-V (the 5 m turn only) driven by the paper's controller through the
//! vehicle's own loop stays on the road.

mod common;

use common::root;
use lane_vision::image::Rgb;
use lane_vision::{Camera, LanePipeline, PipelineConfig};
use park_sim::track::{Element, TrackConfig};
use park_sim::{Renderer, Scenario, Track};

fn camera() -> Camera {
    let file = root().join("lane-vision/cameras/shuttle.ron");
    Camera::from_ron(&std::fs::read_to_string(&file).unwrap(), "park.ron").unwrap()
}

fn pipeline_config() -> PipelineConfig {
    let file = root().join("lane-vision/cameras/shuttle-pipeline.ron");
    ron::from_str(&std::fs::read_to_string(file).unwrap()).unwrap()
}

fn track(arc: Option<f64>) -> Track {
    let mut elements = vec![Element::Straight { length_m: 10.0 }];
    if let Some(angle_deg) = arc {
        elements.push(Element::Arc {
            radius_m: 20.0,
            angle_deg,
        });
    } else {
        elements.push(Element::Straight { length_m: 30.0 });
    }
    Track::new(TrackConfig::open("agreement", elements)).unwrap()
}

/// Where the centre line crosses the row `far_m` ahead of the camera, in the camera's ground
/// frame (x to the right), found on a fine sampling of the track.
fn true_line_x(track: &Track, pose: (f64, f64, f64), camera_ahead_m: f64, far_m: f64) -> f64 {
    let (s, c) = pose.2.sin_cos();
    let to_camera = |(x, y): (f64, f64)| {
        let (dx, dy) = (x - pose.0, y - pose.1);
        let ahead = c * dx + s * dy - camera_ahead_m;
        let left = -s * dx + c * dy;
        (-left, ahead)
    };
    let pts: Vec<(f64, f64)> = track.polyline(0.01).into_iter().map(to_camera).collect();
    for w in pts.windows(2) {
        let ((x0, y0), (x1, y1)) = (w[0], w[1]);
        if (y0 - far_m) * (y1 - far_m) <= 0.0 && y1 != y0 {
            return x0 + (x1 - x0) * (far_m - y0) / (y1 - y0);
        }
    }
    panic!("the centre line does not cross {far_m} m ahead");
}

#[test]
fn the_line_lane_vision_finds_is_where_the_scene_put_it() {
    let camera = camera();
    let config = pipeline_config();
    let far = config.far_point_m;
    let appearance = park_sim::Appearance::default();
    let camera_ahead = park_sim::VehicleParams::default().camera_ahead_m;
    for (name, arc, offset) in [
        ("straight", None, 0.3),
        ("straight", None, -0.45),
        ("left curve", Some(90.0), 0.2),
        ("right curve", Some(-90.0), -0.2),
    ] {
        let track = track(arc);
        let renderer = Renderer::new(&camera, camera_ahead, &track, &appearance).unwrap();
        // The rear axle 8 m along, `offset` to the left of the centre line, parallel to it:
        // the camera then sees the curve begin 2 m ahead of it.
        let (x, y, h) = track.pose_at(8.0);
        let pose = (x - offset * h.sin(), y + offset * h.cos(), h);
        let mut pipeline = LanePipeline::new(camera.clone(), config.clone()).unwrap();
        let mut frame = Rgb::default();
        let mut m = None;
        for k in 0..5 {
            renderer.render(pose, k, &mut frame);
            m = Some(pipeline.process(&frame).unwrap().measurement);
        }
        let m = m.unwrap();
        assert!(!m.lost, "{name}: lost");
        let expected = true_line_x(&track, pose, camera_ahead, far);
        assert!(
            (m.eod_m - expected).abs() < 0.04,
            "{name} offset {offset}: EOD {:.4} m, the scene put the line at {expected:.4} m",
            m.eod_m
        );
        // The tangent: from the scene's line 0.5 m either side of the far point.
        let (a, b) = (
            true_line_x(&track, pose, camera_ahead, far - 0.5),
            true_line_x(&track, pose, camera_ahead, far + 0.5),
        );
        let expected_deg = (b - a).atan().to_degrees();
        assert!(
            (m.eoa_deg - expected_deg).abs() < 2.0,
            "{name}: EOA {:.2} deg, the scene's {expected_deg:.2} deg",
            m.eoa_deg
        );
    }
}

#[test]
fn a_shortened_set_v_stays_on_the_road() {
    // The 5 m turn of SET-V with short straights, written as a track file beside the scenario.
    let (dir, track_file) = common::turn_track("vpt-set-v-short", 6.0);
    let mut scenario = Scenario::load(&root().join("park-sim/scenarios/set-v.ron")).unwrap();
    scenario.track = track_file;
    let controller_file = root().join("controller/configs/set-v.ron");
    let controller = controller::sim::load_controller(&controller_file).unwrap();
    let run = controller::sim::run(
        "SET-V short",
        &root().join("controller/configs/vehicle.ron"),
        scenario,
        &controller,
        controller_file.parent().unwrap(),
        controller::sim::RunOptions::default(),
    )
    .unwrap();
    let s = run.summary;
    assert!(
        run.completed(),
        "the loop stopped the car at {:?} s",
        run.stopped_at_s
    );
    assert!(!s.left_road, "left the road: {s:?}");
    // It did turn: the tightest radius driven is near the turn's.
    assert!(s.tightest_radius_m < 8.0, "{s:?}");
    assert!(s.frames > 100, "{s:?}");
    assert_eq!(
        run.decode_errors, 0,
        "every steering frame reached the actuator"
    );
    std::fs::remove_dir_all(&dir).ok();
}
