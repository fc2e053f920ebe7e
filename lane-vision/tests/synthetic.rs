//! The pipeline on frames drawn from the camera model: lines are found where they were drawn,
//! and frames without a line are `lost`, never a confident wrong line.

use lane_vision::image::Rgb;
use lane_vision::ipm::{BirdsEye, BirdsEyeConfig};
use lane_vision::pipeline::LineConfig;
use lane_vision::synthetic::draw_lines as draw;
use lane_vision::track::WindowConfig;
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

/// A view the camera shows nothing of is refused when the pipeline is built: the CULane
/// pipeline's 11-60 m through the shuttle's camera, which sees 6 m ahead at most, was every
/// frame `lost` without a word.
#[test]
fn a_view_the_camera_shows_nothing_of_is_refused() {
    let dir = concat!(env!("CARGO_MANIFEST_DIR"), "/cameras/");
    let read = |f: &str| std::fs::read_to_string(format!("{dir}{f}")).expect("file");
    let shuttle =
        lane_vision::Camera::from_ron(&read("shuttle.ron"), "shuttle.ron").expect("camera");
    let culane = PipelineConfig::from_ron(&read("culane-pipeline.ron"), "culane-pipeline.ron")
        .expect("pipeline");
    let e = LanePipeline::new(shuttle.clone(), culane).expect_err("nothing seen");
    assert!(e.to_string().contains("shows none of the camera's"), "{e}");
    let own = PipelineConfig::from_ron(&read("shuttle-pipeline.ron"), "shuttle-pipeline.ron")
        .expect("pipeline");
    assert!(LanePipeline::new(shuttle, own).is_ok());
}

/// The park defaults with one line, `centre`, looked for at `start_x_m`, and `windows` changed.
fn one_line(start_x_m: f64, windows: &dyn Fn(&mut WindowConfig)) -> PipelineConfig {
    let mut cfg = PipelineConfig {
        lines: vec![LineConfig {
            name: "centre".into(),
            start_x_m,
            offset_m: 0.0,
        }],
        ..PipelineConfig::default()
    };
    windows(&mut cfg.windows);
    cfg
}

#[test]
fn area_samples_average_what_one_sample_aliases() {
    let cam = camera();
    // Columns of the image alternately black and white: a pattern finer than the view's 20 cm
    // pixels on most of the ground.
    let mut stripes = Rgb::new(320, 240);
    for (k, px) in stripes.data.chunks_exact_mut(3).enumerate() {
        px.fill(if k % 2 == 0 { 0 } else { 255 });
    }
    let stats = |samples: u32, img: &Rgb| {
        let cfg = BirdsEyeConfig {
            m_per_px: 0.2,
            samples,
            ..BirdsEyeConfig::default()
        };
        let view = BirdsEye::new(&cam, cfg).expect("view");
        let mut bird = Rgb::default();
        view.warp(img, &mut bird).expect("warp");
        let vals: Vec<f64> = bird
            .data
            .chunks_exact(3)
            .zip(&view.valid().data)
            .filter(|(_, &ok)| ok != 0)
            .map(|(px, _)| f64::from(px[0]))
            .collect();
        let mean = vals.iter().sum::<f64>() / vals.len() as f64;
        let sd = (vals.iter().map(|v| (v - mean).powi(2)).sum::<f64>() / vals.len() as f64).sqrt();
        (mean, sd)
    };
    let (_, sd1) = stats(1, &stripes);
    let (mean4, sd4) = stats(4, &stripes);
    assert!(
        sd4 < 0.5 * sd1,
        "4x4 samples spread {sd4:.1}, one sample {sd1:.1}"
    );
    assert!((mean4 - 127.5).abs() < 15.0, "{mean4}");
    // A flat image stays flat whatever the number of samples (9 is not a power of two).
    let mut flat = Rgb::new(320, 240);
    flat.data.fill(77);
    for s in [2, 3] {
        assert_eq!(stats(s, &flat), (77.0, 0.0), "{s}x{s} samples");
    }
    for s in [0, 9] {
        let cfg = BirdsEyeConfig {
            samples: s,
            ..BirdsEyeConfig::default()
        };
        let e = BirdsEye::new(&cam, cfg).expect_err("refused");
        assert!(e.to_string().contains("samples"), "{e}");
    }
}

#[test]
fn the_peak_strip_measures_the_line_not_the_mark_beside_it() {
    // A line 0.18 m wide at 0.315 m and a narrower mark at 0.75 m, both inside a 1 m window.
    let cam = camera();
    let img = draw(&cam, &|_| vec![0.3, 0.33, 0.75]);
    let measure = |peak_m: Option<f64>| {
        let cfg = one_line(0.3, &|w| {
            w.width_m = 1.0;
            w.max_spread_m = 0.5;
            w.peak_m = peak_m;
        });
        let mut p = LanePipeline::new(cam.clone(), cfg).expect("pipeline");
        let mut m = p.process(&img).expect("frame").measurement;
        for _ in 0..3 {
            m = p.process(&img).expect("frame").measurement;
        }
        m
    };
    let whole = measure(None);
    let strip = measure(Some(0.3));
    assert!(
        !strip.lost && (strip.eod_m - 0.315).abs() < 0.04,
        "{strip:?}"
    );
    assert!(
        (whole.eod_m - 0.315).abs() > 0.1,
        "the whole window: {whole:?}"
    );
}

#[test]
fn a_window_off_the_fit_is_dropped_from_it() {
    // The line jogs 0.4 m aside between 7.5 and 9.5 m (where a car's edge would be).
    let cam = camera();
    let img = draw(&cam, &|y| {
        vec![if (7.5..9.5).contains(&y) { 0.6 } else { 0.2 }]
    });
    let fit = |outlier_m: Option<f64>| {
        let cfg = one_line(0.2, &|w| {
            w.width_m = 1.2;
            w.outlier_m = outlier_m;
        });
        let mut p = LanePipeline::new(cam.clone(), cfg).expect("pipeline");
        p.process(&img).expect("frame");
        p.fits()[0].expect("fitted")
    };
    let all = fit(None);
    let robust = fit(Some(0.2));
    assert!(all.residual_m > 0.05, "{all:?}");
    assert!(robust.residual_m < 0.02, "{robust:?}");
    assert!(robust.windows_seen < all.windows_seen, "{robust:?}");
    assert!((robust.x_at(4.0) - 0.2).abs() < 0.02, "{robust:?}");
}

#[test]
fn an_anchored_line_that_strays_is_lost_not_followed() {
    // The line slides 0.1 m a frame from 0 to 1.2 m.
    let cam = camera();
    let frames: Vec<Rgb> = (0..=12)
        .map(|k| {
            let x = 0.1 * f64::from(k);
            draw(&cam, &|_| vec![x])
        })
        .collect();
    let last = |anchor_m: Option<f64>| {
        let mut p = LanePipeline::new(cam.clone(), one_line(0.0, &|w| w.anchor_m = anchor_m))
            .expect("pipeline");
        let mut seen_far = false;
        let mut m = None;
        for img in &frames {
            let r = p.process(img).expect("frame").measurement;
            seen_far |= !r.lost && r.eod_m.abs() > 0.6;
            m = Some(r);
        }
        (m.expect("frames"), seen_far)
    };
    let (free, _) = last(None);
    assert!(!free.lost && (free.eod_m - 1.2).abs() < 0.05, "{free:?}");
    let (anchored, seen_far) = last(Some(0.5));
    assert!(anchored.lost, "{anchored:?}");
    assert!(
        !seen_far,
        "an anchored line never reports a line 0.6 m from its place"
    );
}

#[test]
fn a_lost_line_is_searched_for_afresh_after_reacquire_frames() {
    let cam = camera();
    let here = draw(&cam, &|_| vec![0.0]);
    let gone = draw(&cam, &|_| vec![]);
    // Back 0.5 m aside: outside the old windows (0.3 m either side), inside the start-up search.
    let back = draw(&cam, &|_| vec![0.5]);
    let after = |reacquire_frames: usize| {
        let cfg = one_line(0.0, &|w| w.reacquire_frames = reacquire_frames);
        let mut p = LanePipeline::new(cam.clone(), cfg).expect("pipeline");
        for img in [&here, &here, &gone, &gone] {
            p.process(img).expect("frame");
        }
        p.process(&back).expect("frame").measurement
    };
    let kept = after(0);
    assert!(kept.lost, "the windows wait where the line was: {kept:?}");
    let found = after(2);
    assert!(!found.lost && (found.eod_m - 0.5).abs() < 0.05, "{found:?}");
}

#[test]
fn a_line_is_drawn_in_the_image_as_far_as_it_was_seen() {
    // Paint only up to 7 m ahead.
    let cam = camera();
    let img = draw(&cam, &|y| if y < 7.0 { vec![0.3] } else { vec![] });
    let mut p = LanePipeline::new(cam.clone(), one_line(0.3, &|_| {})).expect("pipeline");
    p.process(&img).expect("frame");
    let f = p.fits()[0].expect("fitted");
    assert!(f.seen_far_m > 6.5 && f.seen_far_m < 8.0, "{f:?}");
    let rows: Vec<f64> = (0..240).map(f64::from).collect();
    let row_of = |y: f64| cam.ground_to_pixel(0.3, y).expect("in view").1;
    let short = p.line_in_image(&f, &rows, 0.0);
    let long = p.line_in_image(&f, &rows, 100.0);
    for (v, (s, l)) in rows.iter().zip(short.iter().zip(&long)) {
        if *v > row_of(f.seen_far_m) + 1.0 && *v < row_of(2.0) - 1.0 {
            let (u, _) = cam.ground_to_pixel(0.3, 5.0).expect("in view");
            assert!(s.is_some() && l.is_some(), "row {v}");
            if (*v - row_of(5.0)).abs() < 0.5 {
                assert!((s.expect("drawn") - u).abs() < 2.0, "row {v}: {s:?} vs {u}");
            }
        }
        if *v < row_of(f.seen_far_m) - 1.0 {
            assert!(s.is_none(), "row {v} is past what was seen");
            if *v > row_of(11.9) + 1.0 {
                assert!(l.is_some(), "row {v} is drawn with 100 m beyond");
            }
        }
    }
}

/// A frame with a bright line at x = -1 m and a faint one at x = +1 m: the faint one's pixels
/// lie `alpha` of the way from the asphalt to the paint.
fn bright_and_faint(cam: &Camera, alpha: f64) -> Rgb {
    let bright = draw(cam, &|_| vec![-1.0]);
    let both = draw(cam, &|_| vec![-1.0, 1.0]);
    let mut img = bright.clone();
    for ((o, &b), &p) in img.data.iter_mut().zip(&bright.data).zip(&both.data) {
        *o = (f64::from(b) + alpha * (f64::from(p) - f64::from(b))).round() as u8;
    }
    img
}

/// Two lines at -+1 m found by the ridge test alone (40 levels), `retry` as its second search.
fn ridge_pair(retry: Option<u8>) -> PipelineConfig {
    let mut cfg = PipelineConfig {
        lines: vec![
            LineConfig {
                name: "left".into(),
                start_x_m: -1.0,
                offset_m: 0.0,
            },
            LineConfig {
                name: "right".into(),
                start_x_m: 1.0,
                offset_m: 0.0,
            },
        ],
        track: "left".into(),
        ..PipelineConfig::default()
    };
    cfg.thresholds.min_vote = 1;
    cfg.thresholds.ridge = Some(lane_vision::track::Ridge {
        offset_m: 0.2,
        min_contrast: 40,
        only: true,
        retry_contrast: retry,
    });
    cfg
}

#[test]
fn a_faint_line_is_found_by_the_second_search_and_a_clear_one_is_left_alone() {
    let cam = camera();
    // 8% of the way from asphalt to paint: 12 grey levels before CLAHE, under 40 after it.
    let img = bright_and_faint(&cam, 0.08);
    let fits = |retry: Option<u8>| {
        let mut p = LanePipeline::new(cam.clone(), ridge_pair(retry)).expect("pipeline");
        p.process(&img).expect("frame");
        (p.fits()[0], p.fits()[1])
    };
    let min_windows = WindowConfig::default().min_windows;
    let (bright, faint) = fits(None);
    let bright = bright.expect("the bright line at 40 levels");
    assert!((bright.x_at(4.0) + 1.0).abs() < 0.05, "{bright:?}");
    assert!(
        faint.is_none_or(|f| f.windows_seen < min_windows),
        "the faint line is under 40 levels: {faint:?}"
    );
    let (bright_again, faint) = fits(Some(20));
    assert_eq!(
        Some(bright),
        bright_again,
        "a line found at the first contrast is not searched again"
    );
    let faint = faint.expect("found at 20 levels");
    assert!(faint.windows_seen >= min_windows, "{faint:?}");
    assert!((faint.x_at(4.0) - 1.0).abs() < 0.05, "{faint:?}");
}

#[test]
fn the_second_search_finds_no_line_in_bare_asphalt() {
    let cam = camera();
    let bare = draw(&cam, &|_| vec![]);
    // Down to 5 levels, where the asphalt's texture votes everywhere.
    for retry in [20, 10, 5] {
        let mut p = LanePipeline::new(cam.clone(), ridge_pair(Some(retry))).expect("pipeline");
        for _ in 0..3 {
            let m = p.process(&bare).expect("frame").measurement;
            assert!(m.lost, "retry at {retry}: {m:?}");
        }
        let min_windows = WindowConfig::default().min_windows;
        assert!(p
            .fits()
            .iter()
            .flatten()
            .all(|f| f.windows_seen < min_windows));
    }
}

#[test]
fn confidence_says_how_much_evidence_there_was() {
    let cam = camera();
    let mut p = LanePipeline::new(cam.clone(), PipelineConfig::default()).expect("pipeline");
    let full = draw(&cam, &|_| vec![0.0, -1.75, 1.75]);
    let m = p.process(&full).expect("frame").measurement;
    assert!(!m.lost, "{m:?}");
    assert!(
        (m.confidence - f64::from(m.windows_seen) / f64::from(m.windows_total)).abs() < 1e-12,
        "{m:?}"
    );
    assert!(m.confidence > 0.8, "{m:?}");
    // The centre line painted over the near half of the view only.
    p.reset();
    let near = draw(&cam, &|y| {
        if y < 2.5 {
            vec![0.0, -1.75, 1.75]
        } else {
            vec![-1.75, 1.75]
        }
    });
    let half = p.process(&near).expect("frame").measurement;
    assert!(
        half.confidence < m.confidence && (half.lost || half.confidence > 0.0),
        "{half:?} against {m:?}"
    );
    p.reset();
    let lost = p.process(&Rgb::new(320, 240)).expect("frame").measurement;
    assert!(lost.lost && lost.confidence == 0.0, "{lost:?}");
}

#[test]
fn the_culane_hood_is_masked_in_the_view() {
    use lane_vision::ipm::{MASKED, VALID};
    let dir = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("cameras");
    let cam = Camera::from_ron(
        &std::fs::read_to_string(dir.join("culane.ron")).expect("camera"),
        "culane.ron",
    )
    .expect("camera");
    let cfg = PipelineConfig::from_ron(
        &std::fs::read_to_string(dir.join("culane-pipeline.ron")).expect("pipeline"),
        "culane-pipeline.ron",
    )
    .expect("pipeline");
    let p = LanePipeline::new(cam, cfg).expect("pipeline");
    let view = p.view();
    let at = |x: f64, y: f64| {
        let c = view.config();
        let col = ((x - c.left_m) / c.m_per_px) as usize;
        let row = ((c.far_m - y) / c.m_per_px) as usize;
        view.valid().data[row * view.size().0 + col]
    };
    // The hood hides the ground 12 m ahead in front of the car, not 30 m ahead.
    assert_eq!(at(1.0, 12.0), MASKED);
    assert_eq!(at(1.0, 30.0), VALID);
    assert_eq!(at(-1.875, 30.0), VALID);
}

/// The shuttle's camera and settings (`shuttle.ron`, `shuttle-pipeline.ron`: three lines,
/// the centre one tracked, an edge line standing in when it leaves the view).
fn shuttle() -> LanePipeline {
    let cam = Camera::from_ron(
        &std::fs::read_to_string("cameras/shuttle.ron").expect("camera"),
        "shuttle.ron",
    )
    .expect("valid");
    let text = std::fs::read_to_string("cameras/shuttle-pipeline.ron").expect("settings");
    let cfg: PipelineConfig = ron::Options::default().from_str(&text).expect("settings");
    LanePipeline::new(cam, cfg).expect("pipeline")
}

#[test]
fn an_edge_line_standing_in_for_the_centre_line_in_the_5_m_turn_gives_its_path() {
    // The 5 m left turn of SET-V, the car yawed 22 deg out of it (the shuttle runs wide in
    // the turn): the centre line (radius 5 m) leaves the 60 deg field of view within a metre,
    // the right edge line (6.75 m) is seen from 2 m on, bending 40 deg across the view. Its
    // arc carried 1.75 m inwards gives the centre line at the far point (0.5 m ahead); its
    // polynomial extrapolated back from 2 m turned some 50 deg the wrong way (frames 144-160
    // of SET-V, docs/lane-vision.md "An edge line standing in").
    // The car turns out of the turn's heading 2 deg a frame, the lines followed from the
    // start, as on a drive (a cold start on the last frame takes the edge line for the centre).
    let on_arc = |centre: (f64, f64), radius: f64, y: f64| {
        let dy = y - centre.1;
        let dx2 = radius * radius - dy * dy;
        (dx2 > 0.0).then(|| centre.0 + dx2.sqrt())
    };
    let centre_at = |deg: f64| {
        let yaw = deg.to_radians();
        (-5.0 * yaw.cos(), -5.0 * yaw.sin())
    };
    let mut p = shuttle();
    let mut m = None;
    for k in 0..25 {
        let centre = centre_at((2.0 * f64::from(k)).min(22.0));
        let img = draw(p.camera(), &|y| {
            [5.0, 3.25, 6.75]
                .iter()
                .filter_map(|&r| on_arc(centre, r, y))
                .collect()
        });
        m = Some(p.process(&img).expect("frame").measurement);
    }
    let m = m.expect("a frame");
    let centre = centre_at(22.0);
    let y = p.config().far_point_m;
    let dy: f64 = y - centre.1;
    let want_x = on_arc(centre, 5.0, y).expect("the centre line at the far point");
    let want_deg = (-dy / (want_x - centre.0)).atan().to_degrees();
    assert!(!m.lost, "{m:?}");
    assert_eq!(m.line, 2, "the right edge line stands in: {m:?}");
    assert!((m.eod_m - want_x).abs() < 0.05, "{m:?}: EOD {want_x:.3} m");
    // Measured: 0.047 m and 3.2 deg off (the windows of a line 50 deg across the view sit
    // a little off it); the polynomial gave 0.54 m and 45 deg.
    assert!(
        (m.eoa_deg - want_deg).abs() < 5.0,
        "{m:?}: EOA {want_deg:.1} deg"
    );
    assert!(
        (m.curvature_per_m + 0.2).abs() < 0.05,
        "{m:?}: bending left at 1/5 m"
    );
}
