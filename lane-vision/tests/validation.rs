//! Camera and pipeline descriptions are checked when they load: every value out of range is
//! refused with its file, line, column and field; and a built pipeline does not panic on the
//! frames it is given.

mod located;

use located::line_column;

use lane_vision::camera::CameraError;
use lane_vision::image::Rgb;
use lane_vision::synthetic::draw_lines;
use lane_vision::{Camera, LanePipeline, PipelineConfig};

fn read(name: &str) -> String {
    std::fs::read_to_string(
        std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
            .join("cameras")
            .join(name),
    )
    .expect("camera file")
}

/// `file`'s text with `from` replaced by `to` (`key: value`), and where the value now is.
fn edited(file: &str, from: &str, to: &str) -> (String, (usize, usize)) {
    located::edited(&read(file), from, to)
}

/// Asserts that `e` is a located value error at `at` naming `field`, and returns its message.
fn assert_located(e: &CameraError, file: &str, field: &str, at: (usize, usize)) -> String {
    match e {
        CameraError::Value(l) => located::assert_located(l, file, field, at),
        other => panic!("not a located value error: {other}"),
    }
}

fn camera_error(file: &str, from: &str, to: &str, field: &str) -> String {
    let (text, at) = edited(file, from, to);
    let e = Camera::from_ron(&text, file).expect_err("refused");
    assert_located(&e, file, field, at)
}

fn pipeline_error(file: &str, from: &str, to: &str, field: &str) -> String {
    let (text, at) = edited(file, from, to);
    let e = PipelineConfig::from_ron(&text, file).expect_err("refused");
    assert_located(&e, file, field, at)
}

#[test]
fn the_shipped_descriptions_load_unchanged() {
    for f in [
        "park.ron",
        "shuttle.ron",
        "culane.ron",
        "tusimple.ron",
        "udacity.ron",
    ] {
        Camera::from_ron(&read(f), f).unwrap_or_else(|e| panic!("{e}"));
    }
    for f in [
        "shuttle-pipeline.ron",
        "culane-pipeline.ron",
        "tusimple-pipeline.ron",
    ] {
        let cfg = PipelineConfig::from_ron(&read(f), f).unwrap_or_else(|e| panic!("{e}"));
        // The same settings as plain ron reads them: from_ron changes nothing it accepts.
        let plain: PipelineConfig = ron::Options::default()
            .from_str(&read(f))
            .expect("plain ron");
        assert_eq!(cfg, plain);
    }
}

#[test]
fn a_nan_pitch_is_refused_where_it_is_written() {
    let m = camera_error(
        "shuttle.ron",
        "pitch_deg: 30.0",
        "pitch_deg: NaN",
        "pitch_deg",
    );
    assert!(m.contains("finite"), "{m}");
}

#[test]
fn a_zero_width_image_is_refused() {
    let m = camera_error("park.ron", "width_px: 320", "width_px: 0", "width_px");
    assert!(m.contains("at least 2x2"), "{m}");
    let m = camera_error("culane.ron", "width_px: 1640", "width_px: 0", "width_px");
    assert!(m.contains("at least 2x2"), "{m}");
}

#[test]
fn a_huge_image_is_refused_before_any_table_is_made() {
    let m = camera_error(
        "park.ron",
        "height_px: 240",
        "height_px: 4294967295",
        "height_px",
    );
    assert!(m.contains("at most 4096x4096"), "{m}");
}

#[test]
fn camera_mountings_out_of_range_are_refused() {
    for (from, to, field) in [
        ("h_m: 0.8", "h_m: 0.0", "h_m"),
        ("h_m: 0.8", "h_m: 1e9", "h_m"),
        ("d_m: 0.0", "d_m: inf", "d_m"),
        ("l_m: 0.0", "l_m: 1e6", "l_m"),
        ("yaw_deg: 0.0", "yaw_deg: 400.0", "yaw_deg"),
        ("pitch_deg: 30.0", "pitch_deg: 120.0", "pitch_deg"),
        ("pitch_deg: 30.0", "pitch_deg: -60.0", "pitch_deg"),
        (
            "half_fov_u_deg: 30.0",
            "half_fov_u_deg: 90.0",
            "half_fov_u_deg",
        ),
        (
            "half_fov_v_deg: 22.5",
            "half_fov_v_deg: 0.0",
            "half_fov_v_deg",
        ),
    ] {
        camera_error("shuttle.ron", from, to, field);
    }
}

#[test]
fn camera_masks_out_of_range_are_refused_where_they_are_written() {
    // A point far below the image, and a polygon of two points.
    camera_error(
        "culane.ron",
        "(-1.0, 591.0), (240.0, 591.0)",
        "(-1.0, 5910.0), (240.0, 591.0)",
        "mask[0][0]",
    );
    let text = read("culane.ron");
    let start = text.find("mask: [[").expect("mask") + "mask: [".len();
    let end = start + text[start..].find("]]").expect("end") + 1;
    let short = format!(
        "{}[(0.0, 590.0), (100.0, 590.0)]{}",
        &text[..start],
        &text[end..]
    );
    let e = Camera::from_ron(&short, "culane.ron").expect_err("refused");
    assert_located(&e, "culane.ron", "mask[0]", line_column(&short, start));
}

#[test]
fn a_homography_of_five_points_is_refused_not_a_panic() {
    // Before the check, the fifth pair indexed a ninth row of the 8x8 system: a panic.
    let m = camera_error(
        "tusimple.ron",
        "image_points: [(81.0, 280.0),",
        "image_points: [(1.0, 2.0), (81.0, 280.0),",
        "image_points",
    );
    assert!(m.contains("exactly 4 points"), "{m}");
    let (text, _) = edited(
        "tusimple.ron",
        "image_points: [(81.0, 280.0),",
        "image_points: [(1.0, 2.0), (81.0, 280.0),",
    );
    let text = text.replace(
        "ground_points: [(-1.85, 6.0),",
        "ground_points: [(0.0, 9.0), (-1.85, 6.0),",
    );
    assert!(Camera::from_ron(&text, "t.ron").is_err());
    let (text, at) = edited("tusimple.ron", "(490.0, 280.0)", "(490.0, NaN)");
    let e = Camera::from_ron(&text, "tusimple.ron").expect_err("NaN point");
    assert_located(&e, "tusimple.ron", "image_points[1]", at);
}

#[test]
fn a_view_of_too_many_pixels_is_refused_without_overflow() {
    // 1e-9 m pixels: a view of 7e9 x 4.85e9 pixels, whose product overflowed usize (a panic
    // in debug builds) before it was compared with the limit.
    let m = pipeline_error(
        "shuttle-pipeline.ron",
        "m_per_px: 0.05",
        "m_per_px: 1e-9",
        "birdseye.m_per_px",
    );
    assert!(m.contains("pixels"), "{m}");
    // A view within the pixel limit (800 x 4900 pixels) whose remap table, 4x4 samples each,
    // is not.
    let text = read("culane-pipeline.ron").replace("m_per_px: 0.1", "m_per_px: 0.01");
    let at = line_column(&text, text.find("samples: 4").expect("samples") + 9);
    let e = PipelineConfig::from_ron(&text, "culane-pipeline.ron").expect_err("samples");
    let m = assert_located(&e, "culane-pipeline.ron", "birdseye.samples", at);
    assert!(m.contains("more than 16777216"), "{m}");
}

#[test]
fn pipeline_values_out_of_range_are_refused_where_they_are_written() {
    let rows: &[(&str, &str, &str, &str)] = &[
        (
            "shuttle-pipeline.ron",
            "left_m: -3.5",
            "left_m: NaN",
            "birdseye.left_m",
        ),
        (
            "shuttle-pipeline.ron",
            "right_m: 3.5",
            "right_m: -4.0",
            "birdseye.right_m",
        ),
        (
            "shuttle-pipeline.ron",
            "near_m: 0.65",
            "near_m: -1.0",
            "birdseye.near_m",
        ),
        (
            "shuttle-pipeline.ron",
            "far_m: 5.5",
            "far_m: 1e308",
            "birdseye.far_m",
        ),
        (
            "shuttle-pipeline.ron",
            "m_per_px: 0.05",
            "m_per_px: 0.0",
            "birdseye.m_per_px",
        ),
        (
            "shuttle-pipeline.ron",
            "far_point_m: 0.5",
            "far_point_m: inf",
            "far_point_m",
        ),
        (
            "shuttle-pipeline.ron",
            "min_vote: 2",
            "min_vote: 0",
            "thresholds.min_vote",
        ),
        (
            "shuttle-pipeline.ron",
            "offset_m: 0.2",
            "offset_m: inf",
            "thresholds.ridge.offset_m",
        ),
        (
            "culane-pipeline.ron",
            "high_percentile: 0.99",
            "high_percentile: 0.005",
            "exposure.high_percentile",
        ),
        (
            "culane-pipeline.ron",
            "min_range: 90.0",
            "min_range: 300.0",
            "exposure.min_range",
        ),
        (
            "tusimple-pipeline.ron",
            "max_gain: 4.0",
            "max_gain: NaN",
            "exposure.max_gain",
        ),
        (
            "culane-pipeline.ron",
            "min_contrast: 0.2",
            "min_contrast: 2.0",
            "exposure.min_contrast",
        ),
        (
            "culane-pipeline.ron",
            "min_stripes: 3",
            "min_stripes: 1",
            "crossing.min_stripes",
        ),
        (
            "tusimple-pipeline.ron",
            "depth_m: 2.0",
            "depth_m: -2.0",
            "crossing.depth_m",
        ),
        (
            "culane-pipeline.ron",
            "max_ratio: 0.6",
            "max_ratio: 6.0",
            "red_light.max_ratio",
        ),
        (
            "tusimple-pipeline.ron",
            "margin_m: 0.2)",
            "margin_m: NaN)",
            "red_light.margin_m",
        ),
        (
            "culane-pipeline.ron",
            "min_excess: 30",
            "min_excess: 0",
            "red_light.min_excess",
        ),
        (
            "culane-pipeline.ron",
            "bands: 12",
            "bands: 1000000000000",
            "windows.bands",
        ),
        (
            "culane-pipeline.ron",
            "bands: 12",
            "bands: 0",
            "windows.bands",
        ),
        (
            "culane-pipeline.ron",
            "width_m: 0.6",
            "width_m: inf",
            "windows.width_m",
        ),
        (
            "culane-pipeline.ron",
            "min_windows: 4",
            "min_windows: 13",
            "windows.min_windows",
        ),
        (
            "culane-pipeline.ron",
            "max_spread_m: 0.12",
            "max_spread_m: NaN",
            "windows.max_spread_m",
        ),
        (
            "culane-pipeline.ron",
            "measurement_noise_m: 0.05",
            "measurement_noise_m: 0.0",
            "windows.measurement_noise_m",
        ),
        (
            "culane-pipeline.ron",
            "process_noise_m: 0.05",
            "process_noise_m: -1.0",
            "windows.process_noise_m",
        ),
        (
            "culane-pipeline.ron",
            "search_m: 0.8",
            "search_m: -1.0",
            "windows.search_m",
        ),
        (
            "culane-pipeline.ron",
            "peak_m: Some(0.3)",
            "anchor_m: Some(0.0), peak_m: Some(0.3)",
            "windows.anchor_m",
        ),
        (
            "culane-pipeline.ron",
            "peak_m: Some(0.3)",
            "peak_m: Some(inf)",
            "windows.peak_m",
        ),
        (
            "culane-pipeline.ron",
            "peak_m: Some(0.3)",
            "outlier_m: Some(NaN), peak_m: Some(0.3)",
            "windows.outlier_m",
        ),
        (
            "culane-pipeline.ron",
            "inlier_m: 0.2",
            "inlier_m: NaN",
            "windows.consensus.inlier_m",
        ),
        (
            "culane-pipeline.ron",
            "curve_min_windows: 6",
            "curve_min_windows: 13",
            "windows.consensus.curve_min_windows",
        ),
        (
            "culane-pipeline.ron",
            "curve_min_windows: 6",
            "curve_min_windows: 2",
            "windows.consensus.curve_min_windows",
        ),
        (
            "culane-pipeline.ron",
            "curve_min_span_m: 25.0",
            "curve_min_span_m: -1.0",
            "windows.consensus.curve_min_span_m",
        ),
        (
            "culane-pipeline.ron",
            "curve_frames: 2",
            "curve_frames: 0",
            "windows.consensus.curve_frames",
        ),
        (
            "culane-pipeline.ron",
            "decay: 0.5",
            "decay: 1.5",
            "windows.consensus.decay",
        ),
        (
            "culane-pipeline.ron",
            "lateral_m: (0.0, 4.5)",
            "lateral_m: (3.0, 1.0)",
            "windows.consensus.lateral_m",
        ),
        (
            "culane-pipeline.ron",
            "max_heading_deg: 15.0",
            "max_heading_deg: 90.0",
            "windows.consensus.max_heading_deg",
        ),
        (
            "culane-pipeline.ron",
            "partner_prior_m: Some(0.3)",
            "partner_prior_m: Some(0.0)",
            "windows.consensus.partner_prior_m",
        ),
        (
            "culane-pipeline.ron",
            "partner_prior_m: Some(0.3)",
            "partner_prior_m: Some(NaN)",
            "windows.consensus.partner_prior_m",
        ),
        (
            "culane-pipeline.ron",
            "partner_prior_m: Some(0.3)",
            "partner_prior_m: Some(inf)",
            "windows.consensus.partner_prior_m",
        ),
        (
            "culane-pipeline.ron",
            "solid: 0.5",
            "solid: 0.0",
            "windows.consensus.inner_line.solid",
        ),
        (
            "culane-pipeline.ron",
            "share: 0.85",
            "share: 1.5",
            "windows.consensus.inner_line.share",
        ),
        (
            "culane-pipeline.ron",
            "inside_m: (0.25, 1.0)",
            "inside_m: (1.0, 0.25)",
            "windows.consensus.inner_line.inside_m",
        ),
        (
            "tusimple-pipeline.ron",
            "inside_m: (0.25, 1.0)",
            "inside_m: (0.0, 1.0)",
            "windows.consensus.inner_line.inside_m",
        ),
        (
            "culane-pipeline.ron",
            "start_x_m: 1.875",
            "start_x_m: NaN",
            "lines[1].start_x_m",
        ),
        (
            "tusimple-pipeline.ron",
            "track: \"left\"",
            "track: \"centre\"",
            "track",
        ),
    ];
    for (file, from, to, field) in rows {
        pipeline_error(file, from, to, field);
    }
}

#[test]
fn clahe_degree_and_line_counts_are_bounded() {
    let text = "(clahe: (clip_limit: 2.0, tiles_x: 1000000000, tiles_y: 8))";
    let e = PipelineConfig::from_ron(text, "p.ron").expect_err("tiles");
    assert_located(&e, "p.ron", "clahe.tiles_x", (1, 36));
    let e = PipelineConfig::from_ron(
        "(clahe: (clip_limit: NaN, tiles_x: 8, tiles_y: 8))",
        "p.ron",
    )
    .expect_err("clip");
    assert_located(&e, "p.ron", "clahe.clip_limit", (1, 22));
    let e = PipelineConfig::from_ron("(degree: 0)", "p.ron").expect_err("degree");
    assert_located(&e, "p.ron", "degree", (1, 10));
    let e = PipelineConfig::from_ron("(lines: [])", "p.ron").expect_err("no lines");
    assert_located(&e, "p.ron", "lines", (1, 9));
}

#[test]
fn two_lines_of_one_name_are_refused() {
    // The second would never be the tracked one: `track` picks the first of the name.
    let text =
        "(lines: [(name: \"a\", start_x_m: 0.0), (name: \"a\", start_x_m: 1.0)], track: \"a\")";
    let e = PipelineConfig::from_ron(text, "p.ron").expect_err("duplicate");
    let m = assert_located(&e, "p.ron", "lines[1].name", (1, 46));
    assert!(m.contains("second line named 'a'"), "{m}");
}

#[test]
fn a_pipeline_built_in_code_is_checked_too() {
    // Callers that parse with plain ron still get the checks, without a position.
    let mut cfg = PipelineConfig::default();
    cfg.windows.bands = usize::MAX;
    let cam = Camera::from_ron(&read("shuttle.ron"), "shuttle.ron").expect("camera");
    let e = LanePipeline::new(cam, cfg).expect_err("bands");
    assert!(
        matches!(&e, CameraError::Invalid(m) if m.starts_with("windows.bands: ")),
        "{e}"
    );
}

fn shuttle() -> LanePipeline {
    let cam = Camera::from_ron(&read("shuttle.ron"), "shuttle.ron").expect("camera");
    let cfg = PipelineConfig::from_ron(&read("shuttle-pipeline.ron"), "shuttle-pipeline.ron")
        .expect("pipeline");
    LanePipeline::new(cam, cfg).expect("pipeline")
}

#[test]
fn a_frame_whose_buffer_disagrees_with_its_size_is_an_error() {
    let mut p = shuttle();
    // The fields are public: a 320x240 frame with too few bytes was read past its end.
    let short = Rgb {
        width: 320,
        height: 240,
        data: vec![0; 100],
    };
    let e = p.process(&short).expect_err("short buffer");
    assert_eq!(
        e.to_string(),
        "frame of 320x240 pixels holds 100 bytes, not 230400"
    );
    let mut long = Rgb::new(320, 240);
    long.data.push(0);
    assert!(p.process(&long).is_err());
    let e = p.process(&Rgb::default()).expect_err("empty");
    assert!(e.to_string().contains("0x0"), "{e}");
    // The pipeline still works after the errors (all-black and all-white frames are in
    // tests/synthetic.rs, frames_without_a_line_are_lost).
    let good = draw_lines(p.camera(), &|_| vec![-1.75, 0.0, 1.75]);
    assert!(!p.process(&good).expect("frame").measurement.lost);
}

/// A value of the wrong type is refused where it is written, and the message names its field
/// (ron's own message does not): `exposure.min_contrast: Expected float`.
#[test]
fn a_value_of_the_wrong_type_is_refused_naming_its_field() {
    for (file, from, to, field) in [
        (
            "culane-pipeline.ron",
            "min_contrast: 0.2",
            "min_contrast: \"0.2\"",
            "exposure.min_contrast",
        ),
        (
            "culane-pipeline.ron",
            "min_stripes: 3",
            "min_stripes: 3.5",
            "crossing.min_stripes",
        ),
        (
            "culane-pipeline.ron",
            "min_excess: 30",
            "min_excess: 300",
            "red_light.min_excess",
        ),
        (
            "shuttle-pipeline.ron",
            "m_per_px: 0.05",
            "m_per_px: true",
            "birdseye.m_per_px",
        ),
        (
            "culane.ron",
            "width_px: 1640",
            "width_px: \"wide\"",
            "width_px",
        ),
    ] {
        let (text, (line, _)) = edited(file, from, to);
        let e = if file.ends_with("pipeline.ron") {
            PipelineConfig::from_ron(&text, file)
                .map(|_| ())
                .expect_err("refused")
        } else {
            Camera::from_ron(&text, file)
                .map(|_| ())
                .expect_err("refused")
        };
        match &e {
            CameraError::Syntax {
                file: f,
                line: l,
                message,
                ..
            } => {
                assert_eq!((f.as_str(), *l), (file, line), "{e}");
                assert!(message.starts_with(&format!("{field}: ")), "{e}");
            }
            other => panic!("not a syntax error: {other}"),
        }
    }
}
