//! The pipeline on frames drawn from the camera model: lines are found where they were drawn,
//! and frames without a line are `lost`, never a confident wrong line.

use lane_vision::image::Rgb;
use lane_vision::synthetic::draw_lines as draw;
use lane_vision::{Camera, LanePipeline, PipelineConfig};

fn camera() -> Camera {
    Camera::from_ron(
        &std::fs::read_to_string("cameras/park.ron").expect("camera"),
        "park.ron",
    )
    .expect("valid")
}

fn run(lines: &dyn Fn(f64) -> Vec<f64>, frames: usize) -> lane_vision::FrameResult {
    let cam = camera();
    let img = draw(&cam, lines);
    let mut p = LanePipeline::new(cam, PipelineConfig::default()).expect("pipeline");
    let mut last = None;
    for _ in 0..frames {
        last = Some(p.process(&img).expect("frame"));
    }
    last.expect("a frame")
}

#[test]
fn a_straight_centre_line_to_the_right() {
    let r = run(&|_| vec![0.3, 0.3 - 1.75, 0.3 + 1.75], 3);
    let m = r.measurement;
    assert!(!m.lost, "{m:?}");
    assert!((m.eod_m - 0.3).abs() < 0.03, "{m:?}");
    assert!(m.eoa_deg.abs() < 1.0, "{m:?}");
    assert!(m.windows_seen >= 10, "{m:?}");
}

#[test]
fn a_slanted_line_gives_its_angle() {
    // x = -0.4 + 0.15 y: at the 4 m far point x = 0.2 m and the tangent turns right at 8.53 deg.
    let r = run(&|y| vec![-0.4 + 0.15 * y], 5);
    let m = r.measurement;
    assert!(!m.lost, "{m:?}");
    assert!((m.eod_m - 0.2).abs() < 0.04, "{m:?}");
    assert!(
        (m.eoa_deg - 0.15f64.atan().to_degrees()).abs() < 1.5,
        "{m:?}"
    );
}

#[test]
fn a_curve_bending_left() {
    // A left arc of 20 m radius tangent to the heading at x = 0: x = -(R - sqrt(R^2 - y^2)).
    let r = run(&|y| vec![-(20.0 - (400.0 - y * y).sqrt())], 5);
    let m = r.measurement;
    assert!(!m.lost, "{m:?}");
    let want_x = -(20.0 - (400.0f64 - 16.0).sqrt());
    assert!((m.eod_m - want_x).abs() < 0.05, "{m:?} vs {want_x}");
    assert!(m.eoa_deg < -5.0, "turning left: {m:?}");
    assert!(m.curvature_per_m < 0.0, "bending left: {m:?}");
}

#[test]
fn frames_without_a_line_are_lost() {
    let cam = camera();
    let mut p = LanePipeline::new(cam, PipelineConfig::default()).expect("pipeline");
    let black = Rgb::new(320, 240);
    let mut white = Rgb::new(320, 240);
    white.data.fill(255);
    let mut noise = Rgb::new(320, 240);
    let mut s: u32 = 12345;
    for b in &mut noise.data {
        s = s.wrapping_mul(1_664_525).wrapping_add(1_013_904_223);
        *b = (s >> 24) as u8;
    }
    for (name, img) in [("black", &black), ("white", &white), ("noise", &noise)] {
        p.reset();
        for _ in 0..3 {
            let r = p.process(img).expect("frame");
            assert!(r.measurement.lost, "{name}: {:?}", r.measurement);
            assert!(r.measurement.eod_m.is_finite() && r.measurement.eoa_deg.is_finite());
        }
    }
    let small = Rgb::new(100, 100);
    let e = p.process(&small).expect_err("wrong size");
    assert_eq!(
        e.to_string(),
        "frame of 100x100 pixels, the camera gives 320x240"
    );
}

#[test]
fn the_kalman_filters_bridge_a_faded_line() {
    let cam = camera();
    let line = draw(&cam, &|_| vec![0.25]);
    let mut faded = line.clone();
    // Paint fades over the far half of the view for two frames.
    let (w, _) = (320, 240);
    for v in 120..175 {
        for u in 0..w {
            let k = 3 * (v * w + u);
            faded.data[k..k + 3].copy_from_slice(&[75, 75, 77]);
        }
    }
    let mut p = LanePipeline::new(cam, PipelineConfig::default()).expect("pipeline");
    for _ in 0..3 {
        p.process(&line).expect("frame");
    }
    for _ in 0..2 {
        let m = p.process(&faded).expect("frame").measurement;
        assert!(
            (m.eod_m - 0.25).abs() < 0.05,
            "predicted windows keep the line: {m:?}"
        );
    }
}

#[test]
fn horizon_inside_the_view_is_refused() {
    let cfg = PipelineConfig {
        birdseye: lane_vision::ipm::BirdsEyeConfig {
            far_m: 1000.0,
            m_per_px: 1.0,
            ..Default::default()
        },
        ..PipelineConfig::default()
    };
    let e = LanePipeline::new(camera(), cfg).expect_err("horizon");
    assert!(e.to_string().contains("reaches the horizon"), "{e}");
}
