//! After the first frame the pipeline allocates nothing: counted by a global allocator.
//! (`unsafe` here because a counting allocator must implement `GlobalAlloc`; the crate's only
//! other `unsafe` is the call into its x86-64-v3 copies, `lane_vision::isa`.)

#![allow(unsafe_code)]

use std::alloc::{GlobalAlloc, Layout, System};
use std::cell::Cell;

use lane_vision::synthetic::draw_lines;
use lane_vision::{Camera, LanePipeline, PipelineConfig};

struct Counting;

thread_local! {
    static ALLOCATIONS: Cell<usize> = const { Cell::new(0) };
}

// SAFETY: forwards to the system allocator; only counts on the calling thread.
unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        ALLOCATIONS.with(|c| c.set(c.get() + 1));
        // SAFETY: same contract as the caller's.
        unsafe { System.alloc(layout) }
    }
    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        // SAFETY: same contract as the caller's.
        unsafe { System.dealloc(ptr, layout) }
    }
}

#[global_allocator]
static GLOBAL: Counting = Counting;

#[test]
fn frames_after_the_first_allocate_nothing() {
    frames_allocate_nothing(PipelineConfig::default());
}

#[test]
fn frames_allocate_nothing_with_every_option_on() {
    // Ridge votes with a second search, area samples, peak strips, outliers, anchors,
    // re-acquisition, fallback.
    let mut cfg = PipelineConfig::default();
    cfg.birdseye.samples = 2;
    cfg.thresholds.ridge = Some(lane_vision::track::Ridge {
        offset_m: 0.2,
        min_contrast: 30,
        only: true,
        retry_contrast: Some(20),
    });
    cfg.windows.peak_m = Some(0.3);
    cfg.windows.outlier_m = Some(0.1);
    cfg.windows.anchor_m = Some(1.0);
    cfg.windows.reacquire_frames = 2;
    cfg.fallback = true;
    frames_allocate_nothing(cfg);
}

#[test]
fn frames_allocate_nothing_with_the_robust_lane_model() {
    // The consensus fit, its start-up among candidate lines and the lines' choice, with the
    // second search.
    let mut cfg = PipelineConfig::default();
    cfg.thresholds.ridge = Some(lane_vision::track::Ridge {
        offset_m: 0.2,
        min_contrast: 30,
        only: true,
        retry_contrast: Some(20),
    });
    cfg.windows.reacquire_frames = 1;
    cfg.crossing = Some(lane_vision::crossing::CrossingConfig::default());
    // The red light's marks and fill (the frames below carry a red light).
    cfg.red_light = Some(lane_vision::pipeline::RedLight {
        min_excess: 30,
        max_ratio: 0.6,
        margin_m: 0.2,
    });
    cfg.windows.consensus = Some(lane_vision::track::Consensus {
        inlier_m: 0.2,
        curve_min_windows: 6,
        curve_min_span_m: 2.0,
        curve_frames: 2,
        decay: 0.5,
        lateral_m: (0.0, 3.0),
        max_heading_deg: 40.0,
        lane_width_m: Some((2.0, 5.0)),
        partner_prior_m: None,
        inner_line: None,
    });
    frames_allocate_nothing(cfg.clone());
    // With the prior beside the other ego line (its candidate searched for there), and the
    // innermost solid line taking a line's place.
    if let Some(c) = &mut cfg.windows.consensus {
        c.partner_prior_m = Some(0.3);
        c.inner_line = Some(lane_vision::track::InnerLine {
            solid: 0.5,
            share: 0.85,
            inside_m: (0.25, 1.0),
        });
    }
    frames_allocate_nothing(cfg);
}

/// Twenty frames after a first, a fifth of them black (lost lines, re-acquired after), the
/// lines forgotten before one of them.
fn frames_allocate_nothing(cfg: PipelineConfig) {
    let text = std::fs::read_to_string("cameras/park.ron").expect("camera");
    let cam = Camera::from_ron(&text, "park.ron").expect("camera");
    // A line that slants more and more across the view from frame to frame: wider windows.
    let frames: Vec<_> = (0..20)
        .map(|k| {
            let s = 0.02 + 0.01 * f64::from(k);
            let mut img = draw_lines(&cam, &|y| vec![0.2 + s * y, -1.5, 2.0]);
            // A tail light low in the image, where the view sees it.
            for v in 200..212 {
                for u in 100..108 {
                    let i = 3 * (v * img.width + u);
                    img.data[i..i + 3].copy_from_slice(&[255, 45, 30]);
                }
            }
            img
        })
        .collect();
    let line = &frames[0];
    let black = lane_vision::image::Rgb::new(320, 240);
    let mut p = LanePipeline::new(cam, cfg).expect("pipeline");
    p.process(line).expect("frame");
    let before = ALLOCATIONS.with(Cell::get);
    let (mut seen, mut red) = (0, 0);
    for (k, line) in frames.iter().enumerate() {
        let img = if k % 5 == 4 { &black } else { line };
        if k == 9 {
            // Lines starting up in a black frame: the second search runs.
            p.reset();
        }
        let r = p.process(img).expect("frame");
        seen += u32::from(!r.measurement.lost);
        red += u32::from(p.red_light_seen());
    }
    let after = ALLOCATIONS.with(Cell::get);
    assert_eq!(after - before, 0, "frames allocated");
    assert!(seen >= 15, "the line was measured: {seen}");
    if p.config().red_light.is_some() {
        assert_eq!(red, 16, "the red light was in every lit frame's view");
    }
}

#[test]
fn the_crossing_search_allocates_nothing_once_its_counts_are_sized() {
    use lane_vision::crossing::{find_crossing, CrossingConfig};
    use lane_vision::image::Gray;
    use lane_vision::ipm::{BirdsEye, BirdsEyeConfig};
    let text = std::fs::read_to_string("cameras/park.ron").expect("camera");
    let cam = Camera::from_ron(&text, "park.ron").expect("camera");
    let view = BirdsEye::new(&cam, BirdsEyeConfig::default()).expect("view");
    let (w, h) = view.size();
    let vc = *view.config();
    // Bars 0.3 m wide every metre across the view, from half its depth on.
    let mut votes = Gray::new(w, h);
    for r in 0..h / 2 {
        for c in 0..w {
            let x = vc.left_m + (c as f64 + 0.5) * vc.m_per_px;
            votes.data[r * w + c] = u8::from((x + 10.0).rem_euclid(1.0) < 0.3);
        }
    }
    let cfg = CrossingConfig::default();
    let (left, right) = (|_: f64| vc.left_m - 1.0, |_: f64| vc.right_m + 1.0);
    let lines: (&dyn Fn(f64) -> f64, &dyn Fn(f64) -> f64) = (&left, &right);
    let mut counts = Vec::with_capacity(w);
    let before = ALLOCATIONS.with(Cell::get);
    let found = find_crossing(&votes, &view, 1, &cfg, lines, &mut counts);
    let after = ALLOCATIONS.with(Cell::get);
    assert!(found.is_some(), "the bars are a crossing");
    assert_eq!(after - before, 0, "the search allocated");
}
