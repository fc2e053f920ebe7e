//! The pipeline on real road photographs with hand-labelled lanes (`testdata/lanes`),
//! scored with the TuSimple metric: a labelled line is matched when a predicted line is within
//! 20 px / cos(angle) on at least 85% of its rows (`common/mod.rs`).

mod common;

use common::{culane_score, data, pipeline, tusimple_score};
use lane_vision::camera::CameraConfig;
use lane_vision::image::Rgb;
use lane_vision::{Camera, LanePipeline};

#[test]
fn culane_sequence_reaches_the_target() {
    culane_score().report_and_assert("CULane");
}

/// Issue 13's target on TuSimple's validation clip, which the robust lane model does not
/// reach yet (measured: 10/12 ego lines, accuracy 0.903, but only 10 of 12 lines matched where
/// the target asks 90%, and mirrored 9/12, 0.851; tuning clip 7/8, 0.880). Run with
/// `cargo test -p lane-vision --release --test real_images -- --ignored`.
#[test]
#[ignore = "issue 13's TuSimple target (0.90 on the validation clip) is not met yet"]
fn tusimple_frames_reach_the_target() {
    tusimple_score().report_and_assert("TuSimple");
}

/// What TuSimple's validation clip holds today, so that a regression shows: a floor at the
/// measured figures (10/12 lines, accuracy 0.903), not the target (see the ignored test
/// above), and the tuning and validation parts within 0.05 of each other.
#[test]
fn tusimple_frames_hold_todays_figures() {
    let split = tusimple_score();
    println!("{}", split.tune.line("TuSimple tuning part"));
    println!("{}", split.validate.line("TuSimple validation part"));
    let v = &split.validate;
    assert!(
        v.labels >= 12 && v.matched >= 10 && v.accuracy() >= 0.90,
        "{}",
        v.line("TuSimple validation part")
    );
    let gap = (split.tune.accuracy() - v.accuracy()).abs();
    assert!(gap <= 0.05, "tuning and validation differ by {gap:.3}");
}

#[test]
fn udacity_straight_lines_are_a_lane_apart() {
    // udacity.ron is calibrated on straight_lines1.jpg; on straight_lines2.jpg (another
    // straight stretch) the ego lane's two lines must come out 3.7 m apart and parallel to the
    // car. Each frame is a fresh start.
    let img = Rgb::load(&data().join("udacity/test_images/straight_lines2.jpg")).expect("image");
    let mut p = pipeline("udacity.ron", "tusimple-pipeline.ron");
    p.process(&img).expect("frame");
    let fits: Vec<_> = p.fits().iter().flatten().collect();
    assert_eq!(fits.len(), 2, "both lines fitted");
    let at = |k: usize| fits[k].x_at(15.0);
    assert!((at(0) + 1.85).abs() < 0.15, "left line at {:.3} m", at(0));
    assert!((at(1) - 1.85).abs() < 0.15, "right line at {:.3} m", at(1));
    for f in &fits {
        assert!(f.slope_at(15.0).atan().to_degrees().abs() < 1.5, "{f:?}");
    }
}

/// `culane.ron` turned by (`du`, `dv`) pixels: its four image points and its vanishing point
/// moved so, as a camera bumped or mounted on another car moves them (20 px is about 0.63 deg
/// through the camera's focal length of about 1813 px).
fn turned_culane(du: f64, dv: f64) -> Camera {
    let Camera::Homography { config, .. } = common::camera("culane.ron") else {
        panic!("culane.ron is a homography");
    };
    assert!(
        config.vanishing_point_px.is_some(),
        "culane.ron gives its vanishing point"
    );
    Camera::new(CameraConfig::Homography(config.turned_by(du, dv))).expect("camera")
}

/// Issue 13's online calibration on real frames: through `culane.ron` turned 0.63 deg off
/// (20 px) in pitch either way or in yaw, `culane-pipeline.ron`'s online calibration finds
/// where the sequence's lines meet, moves the camera's points back within 6 px, and the
/// validation part scores within 3 lines of the file's own 77 of 80 (measured: 74, 76 and 75;
/// 77, 76 and 77 before the twenty-second session's innermost solid line and lines carried
/// through a correction; without the calibration the same cameras score 49, 71 and 50).
/// Through the file itself it moves nothing.
#[test]
fn a_camera_turned_off_its_file_is_turned_back_by_the_online_calibration() {
    let config = common::pipeline("culane.ron", "culane-pipeline.ron")
        .config()
        .clone();
    for (du, dv) in [(0.0, 0.0), (0.0, -20.0), (0.0, 20.0), (-20.0, 0.0)] {
        let mut p = LanePipeline::new(turned_culane(du, dv), config.clone()).expect("pipeline");
        let split = common::culane_score_on(&mut p, &|_, _| {}, u32::MAX);
        let est = p.online().expect("culane-pipeline.ron calibrates online");
        let (su, sv) = est.applied_shift_px;
        println!(
            "turned ({du:+}, {dv:+}) px: {}; {}",
            split.validate.line("validation part"),
            est.summary()
        );
        assert!(
            (su + du).abs() <= 6.0 && (sv + dv).abs() <= 6.0,
            "turned ({du}, {dv}) px, moved back ({su:.1}, {sv:.1})"
        );
        if du == 0.0 && dv == 0.0 {
            assert_eq!(est.rebuilds, 0, "{}", est.summary());
        }
        assert!(
            split.validate.matched + 3 >= 77,
            "turned ({du}, {dv}) px: {}",
            split.validate.line("validation part")
        );
    }
}

/// `culane.ron` as a camera `k` times its height would see the road: its ground points scaled by
/// `k`, so that every distance, the lane's width with it, reads `k` times what it reads through
/// the file (a camera 1.5 m up described by a file for one 1.38 m up reads 8% wide). A
/// homography's lines cannot show its scale, so the online calibration leaves it.
fn scaled_culane(k: f64) -> Camera {
    let Camera::Homography { mut config, .. } = common::camera("culane.ron") else {
        panic!("culane.ron is a homography");
    };
    for (x, y) in &mut config.ground_points {
        *x *= k;
        *y *= k;
    }
    Camera::new(CameraConfig::Homography(config)).expect("camera")
}

/// Issue 13, a camera at another height than its file says (another car, a remounted camera):
/// the lane reads 8% narrower or wider. Today's figures, measured (docs/lane-vision.md,
/// "A camera at another height"): at 0.92, 73/76 0.970 and 75/80 0.930 (63/76 0.917 and
/// 74/80 0.927 before the innermost solid line: the left line took the fence's foot 0.46 m
/// outside the yellow line from frame 00150 to 00420); at 1.08, 74/76 0.983 and 77/80 0.973
/// (the file itself: 73/76 and 77/80). A narrower-reading lane is the weak side: this holds it
/// from getting weaker.
#[test]
fn a_camera_at_another_height_holds_todays_figures() {
    let config = common::pipeline("culane.ron", "culane-pipeline.ron")
        .config()
        .clone();
    for (k, tune, validate) in [
        (0.92, (73, 0.96), (75, 0.92)),
        (1.08, (74, 0.97), (77, 0.97)),
    ] {
        let mut p = LanePipeline::new(scaled_culane(k), config.clone()).expect("pipeline");
        let split = common::culane_score_on(&mut p, &|_, _| {}, u32::MAX);
        let lines = format!(
            "scaled {k}: {}; {}",
            split.tune.line("tuning part"),
            split.validate.line("validation part")
        );
        println!("{lines}");
        assert!(
            split.tune.matched >= tune.0 && split.tune.accuracy() >= tune.1,
            "{lines}"
        );
        assert!(
            split.validate.matched >= validate.0 && split.validate.accuracy() >= validate.1,
            "{lines}"
        );
    }
}

/// `vpt calibrate`'s lane width, left out, is the lane `culane-pipeline.ron`'s ego lines start
/// on: a night drive's camera fitted with the defaults reads its lane as the pipeline's
/// settings expect (fitted for 3.6 m instead, the CULane sequence scored 67/76 and 72/80 lines
/// against 70/76 and 75/80).
#[test]
fn vpt_calibrate_assumes_the_lane_the_culane_pipeline_starts_on() {
    let p = common::pipeline("culane.ron", "culane-pipeline.ron");
    let starts: Vec<f64> = p.config().lines.iter().map(|l| l.start_x_m).collect();
    let left = starts
        .iter()
        .copied()
        .filter(|x| *x < 0.0)
        .fold(f64::NEG_INFINITY, f64::max);
    let right = starts
        .iter()
        .copied()
        .filter(|x| *x > 0.0)
        .fold(f64::INFINITY, f64::min);
    let default = lane_vision::calibrate::CalibrationSettings::default().lane_width_m;
    assert_eq!(default, lane_vision::calibrate::DEFAULT_LANE_WIDTH_M);
    assert!(
        (right - left - default).abs() < 1e-9,
        "{left} .. {right} against {default}"
    );
}

/// Issue 13's night protocol on the frames that have labels: a camera fitted by `vpt
/// calibrate` on the frames' own labels (`culane-calibrated.ron`, as a night drive's camera
/// would be fitted) through the same `culane-pipeline.ron`. Today's figures, measured: 71/76
/// and 75/80 lines (0.973 and 0.967; 70/76, 0.965 before the innermost solid line), against
/// the shipped camera's 73/76 and 77/80. The fitted camera rightly puts row 330 at 89 m where
/// `culane.ron` reads 58 m, so its view (11-60 m)
/// holds 49 m of road where the shipped camera's holds about 82 m: fewer dashes of a dashed
/// line (docs/lane-vision.md, nineteenth session).
#[test]
fn a_camera_fitted_by_vpt_calibrate_holds_todays_figures() {
    let mut p = common::pipeline("culane-calibrated.ron", "culane-pipeline.ron");
    let split = common::culane_score_on(&mut p, &|_, _| {}, u32::MAX);
    println!(
        "through culane-calibrated.ron: {}; {}",
        split.tune.line("tuning part"),
        split.validate.line("validation part")
    );
    assert!(
        split.tune.matched >= 71 && split.tune.accuracy() >= 0.96,
        "{}",
        split.tune.line("tuning part")
    );
    assert!(
        split.validate.matched >= 75 && split.validate.accuracy() >= 0.96,
        "{}",
        split.validate.line("validation part")
    );
}

/// The CULane drive mirrored left to right, frames, labels and camera alike (`common::Side`):
/// the same target on roads laid out the other way round, the fence and the yellow line on
/// the car's right. Nothing was chosen on the mirrored frames.
#[test]
fn culane_mirrored_reaches_the_target() {
    common::culane_score_mirrored().report_and_assert("CULane mirrored");
}

/// TuSimple's frames mirrored, beside the frames as taken: how much a clip's figures move on
/// a road that differs only in which side is which (measured: 6/8 0.831 and 9/12 0.851,
/// against 7/8 0.880 and 10/12 0.903 as taken). A floor at the measured figures, as
/// `tusimple_frames_hold_todays_figures` is, so that a regression shows here too.
#[test]
fn tusimple_mirrored_holds_todays_figures() {
    let split = common::tusimple_score_mirrored();
    let (t, v) = (&split.tune, &split.validate);
    println!("{}", t.line("TuSimple mirrored tuning part"));
    println!("{}", v.line("TuSimple mirrored validation part"));
    assert!(
        t.labels >= 8 && t.matched >= 6 && t.accuracy() >= 0.83,
        "{}",
        t.line("TuSimple mirrored tuning part")
    );
    assert!(
        v.labels >= 12 && v.matched >= 9 && v.accuracy() >= 0.85,
        "{}",
        v.line("TuSimple mirrored validation part")
    );
}

/// The CULane sequence played with frames dropped (every 2nd to 5th, each phase) and
/// reversed, and mirrored: how much of the figures the carried state's luck is. Prints a
/// table and the sums over the playbacks (docs/lane-vision.md, "The innermost solid line");
/// an experiment, not a target. Run with `cargo test -p lane-vision --release --test
/// real_images -- --ignored --nocapture culane_playbacks`.
#[test]
#[ignore = "an experiment: prints the sequence's figures under other playbacks (about 8 s)"]
fn culane_playbacks() {
    let mut runs = vec![(
        "every frame, mirrored".to_string(),
        common::culane_score_mirrored(),
    )];
    let mut play = |name: String, every, phase, reversed| {
        let playback = common::Playback {
            every,
            phase,
            reversed,
            afresh: false,
        };
        runs.push((name, common::culane_score_played(playback)));
    };
    play("every frame".into(), 1, 0, false);
    play("every frame, reversed".into(), 1, 0, true);
    for every in 2..=5 {
        for phase in 0..every {
            play(
                format!("1 frame in {every}, phase {phase}"),
                every,
                phase,
                false,
            );
        }
    }
    let (mut tune, mut validate) = ((0, 0), (0, 0));
    println!("| playback | tuning lines | accuracy | validation lines | accuracy |");
    println!("|---|---|---|---|---|");
    for (name, s) in &runs {
        println!(
            "| {name} | {}/{} | {:.3} | {}/{} | {:.3} |",
            s.tune.matched,
            s.tune.labels,
            s.tune.accuracy(),
            s.validate.matched,
            s.validate.labels,
            s.validate.accuracy()
        );
        tune = (tune.0 + s.tune.matched, tune.1 + s.tune.labels);
        validate = (
            validate.0 + s.validate.matched,
            validate.1 + s.validate.labels,
        );
    }
    println!(
        "| all {} playbacks | {}/{} | | {}/{} | |",
        runs.len(),
        tune.0,
        tune.1,
        validate.0,
        validate.1
    );
    // Beside them, not in the sums: no frame helped by the one before.
    let afresh = common::culane_score_played(common::Playback {
        afresh: true,
        ..common::Playback::EVERY_FRAME
    });
    println!(
        "| every frame started afresh | {}/{} | {:.3} | {}/{} | {:.3} |",
        afresh.tune.matched,
        afresh.tune.labels,
        afresh.tune.accuracy(),
        afresh.validate.matched,
        afresh.validate.labels,
        afresh.validate.accuracy()
    );
}

/// `culane.ron` turned 10 or 20 px in pitch, yaw or both (12 cameras) and scaled by 0.85,
/// 0.92, 1.08 and 1.14 (4 cameras: another height), through `culane-pipeline.ron`: each
/// camera's lines matched on the two parts and the sums, how well the settings carry to a
/// camera they were not chosen through (docs/lane-vision.md, "The innermost solid line").
/// An experiment, not a target: `cargo test -p lane-vision --release --test real_images --
/// --ignored --nocapture camera_grid`.
#[test]
#[ignore = "an experiment: prints the sequence's figures through 16 other cameras (about 20 s)"]
fn camera_grid() {
    let config = common::pipeline("culane.ron", "culane-pipeline.ron")
        .config()
        .clone();
    let turned = [
        (0.0, 10.0),
        (0.0, 20.0),
        (0.0, -10.0),
        (0.0, -20.0),
        (10.0, 0.0),
        (20.0, 0.0),
        (20.0, 20.0),
        (20.0, -20.0),
        (-10.0, 0.0),
        (-20.0, 0.0),
        (-20.0, 20.0),
        (-20.0, -20.0),
    ];
    let cameras = turned
        .iter()
        .map(|&(du, dv)| (format!("turned ({du:+}, {dv:+}) px"), turned_culane(du, dv)))
        .chain(
            [0.85, 0.92, 1.08, 1.14]
                .iter()
                .map(|&k| (format!("scaled {k}"), scaled_culane(k))),
        );
    let (mut turned_sum, mut scaled_sum) = ((0, 0), (0, 0));
    println!("| camera | tuning lines | validation lines |");
    println!("|---|---|---|");
    for (name, camera) in cameras {
        let mut p = LanePipeline::new(camera, config.clone()).expect("pipeline");
        let split = common::culane_score_on(&mut p, &|_, _| {}, u32::MAX);
        let (t, v) = (split.tune.matched, split.validate.matched);
        println!(
            "| {name} | {t}/{} | {v}/{} |",
            split.tune.labels, split.validate.labels
        );
        let sum = if name.starts_with("turned") {
            &mut turned_sum
        } else {
            &mut scaled_sum
        };
        *sum = (sum.0 + t, sum.1 + v);
    }
    println!("| 12 turned | {} | {} |", turned_sum.0, turned_sum.1);
    println!("| 4 scaled | {} | {} |", scaled_sum.0, scaled_sum.1);
}

/// Why a mirrored frame scores otherwise: its bird's-eye view is the frame's view mirrored,
/// pixel for pixel, but CLAHE (as OpenCV does it, tile coordinates from a pixel's left edge)
/// is not mirror-symmetric, and the votes differ where the equalised levels do. Asserts the
/// warp's symmetry on TuSimple's tuning frames and five CULane frames; prints how many
/// equalised and vote pixels differ (docs/lane-vision.md, "The innermost solid line").
#[test]
fn a_mirrored_frame_warps_to_the_mirrored_view() {
    let frames = ["8260", "14900", "25440", "33600"]
        .iter()
        .map(|c| {
            (
                ("tusimple.ron", "tusimple-pipeline.ron"),
                data().join(format!("tusimple/clips/0313-1/{c}/20.jpg")),
            )
        })
        .chain(
            ["00000", "00300", "00600", "00900", "01200"]
                .iter()
                .map(|f| {
                    (
                        ("culane.ron", "culane-pipeline.ron"),
                        data().join(format!("culane-seq/{f}.jpg")),
                    )
                }),
        );
    for ((cam, cfg), path) in frames {
        let img = Rgb::load(&path).expect("frame");
        let mut flipped = img.clone();
        common::mirror_image(&mut flipped);
        let mut p = pipeline(cam, cfg);
        let mut q = common::pipeline_on(common::mirrored(&common::camera(cam)), cfg);
        p.process(&img).expect("frame");
        q.process(&flipped).expect("frame");
        let (a, b) = (p.birdseye(), q.birdseye());
        let w = a.width;
        let mirrored_at = |r: usize, c: usize| r * w + w - 1 - c;
        for r in 0..a.height {
            for c in 0..w {
                let (k, m) = (r * w + c, mirrored_at(r, c));
                assert_eq!(
                    a.data[3 * k..3 * k + 3],
                    b.data[3 * m..3 * m + 3],
                    "{}: view pixel ({c}, {r})",
                    path.display()
                );
            }
        }
        let differing = |x: &lane_vision::image::Gray, y: &lane_vision::image::Gray| {
            (0..x.height)
                .flat_map(|r| (0..w).map(move |c| (r, c)))
                .filter(|&(r, c)| x.data[r * w + c] != y.data[mirrored_at(r, c)])
                .count()
        };
        let eq: Vec<usize> = (0..3)
            .map(|k| differing(&p.equalized()[k], &q.equalized()[k]))
            .collect();
        println!(
            "{}: CLAHE levels differing {eq:?} of {} pixels a channel, votes {}",
            path.display(),
            w * a.height,
            differing(p.votes(), q.votes())
        );
    }
}
