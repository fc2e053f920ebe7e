//! What `real_images.rs` and `appearance.rs` share: the labelled sets, the pipeline on them
//! and the TuSimple metric on the ego lane's two lines.

// Each test file uses its own share of these.
#![allow(dead_code)]

use std::path::{Path, PathBuf};

use lane_vision::camera::CameraConfig;
use lane_vision::image::Rgb;
use lane_vision::pipeline::Exposure;
use lane_vision::{Camera, LanePipeline, PipelineConfig};

pub fn data() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../testdata/lanes")
}

/// x of a polyline label at row `v` (linear between labelled points), `None` outside it.
pub fn label_x(points: &[(f64, f64)], v: f64) -> Option<f64> {
    points.windows(2).find_map(|w| {
        let ((x0, y0), (x1, y1)) = (w[0], w[1]);
        let (lo, hi) = (y0.min(y1), y0.max(y1));
        (v >= lo && v <= hi && hi > lo).then(|| x0 + (x1 - x0) * (v - y0) / (y1 - y0))
    })
}

/// TuSimple accuracy of a prediction against one labelled line over `rows` (scaled by `scale`
/// to the label's pixel size).
pub fn accuracy(pred: &[Option<f64>], label: &[Option<f64>], tolerance_px: f64) -> f64 {
    let good = pred.iter().zip(label).filter(|(p, l)| match (p, l) {
        (None, None) => true,
        (Some(p), Some(l)) => (p - l).abs() < tolerance_px,
        _ => false,
    });
    good.count() as f64 / label.len().max(1) as f64
}

pub fn tolerance(label: &[Option<f64>], rows: &[f64]) -> f64 {
    let pts: Vec<(f64, f64)> = label
        .iter()
        .zip(rows)
        .filter_map(|(x, &y)| x.map(|x| (x, y)))
        .collect();
    if pts.len() < 2 {
        return 20.0;
    }
    // The lane's angle from its end points, as the official script's polyfit of degree 1 does.
    let (a, b) = (pts[0], pts[pts.len() - 1]);
    let angle = ((b.0 - a.0) / (b.1 - a.1)).atan();
    20.0 / angle.cos()
}

/// For a person tuning: where a labelled line's best prediction misses, by kind of row: the
/// label there and no prediction above the prediction's top row (the drawn line ends too near)
/// or below its bottom row, or inside it (a gap); both there but farther apart than the
/// tolerance (`off`, with the largest offset in pixels); a prediction where the label has none
/// (`extra`).
pub fn miss_breakdown(
    preds: &[Vec<Option<f64>>],
    label: &[Option<f64>],
    tol: f64,
    rows: &[f64],
) -> String {
    let Some(best) = preds
        .iter()
        .max_by(|a, b| accuracy(a, label, tol).total_cmp(&accuracy(b, label, tol)))
    else {
        return "no prediction".into();
    };
    let drawn: Vec<f64> = best
        .iter()
        .zip(rows)
        .filter_map(|(p, &r)| p.map(|_| r))
        .collect();
    let (top, bottom) = (
        drawn.iter().copied().fold(f64::INFINITY, f64::min),
        drawn.iter().copied().fold(f64::NEG_INFINITY, f64::max),
    );
    let (mut above, mut below, mut gap, mut off, mut extra) = (0, 0, 0, 0, 0);
    let mut worst: f64 = 0.0;
    let mut signed = 0.0;
    let label_rows = label.iter().filter(|l| l.is_some()).count();
    for ((p, l), &r) in best.iter().zip(label).zip(rows) {
        match (p, l) {
            (None, Some(_)) if r < top => above += 1,
            (None, Some(_)) if r > bottom => below += 1,
            (None, Some(_)) => gap += 1,
            (Some(p), Some(l)) => {
                let d = p - l;
                if d.abs() >= tol {
                    off += 1;
                }
                if d.abs() > worst.abs() {
                    worst = d;
                }
                signed += d;
            }
            (Some(_), None) => extra += 1,
            (None, None) => {}
        }
    }
    let both = label
        .iter()
        .zip(best)
        .filter(|(l, p)| l.is_some() && p.is_some())
        .count();
    format!(
        "acc {:.3} tol {tol:.1}: {label_rows} label rows, drawn rows {top}..{bottom}; missing above {above}, below {below}, gap {gap}; off {off} (worst {worst:+.1} px, mean {:+.1}); extra {extra}",
        accuracy(best, label, tol),
        signed / both.max(1) as f64
    )
}

#[derive(Debug, Default)]
pub struct Score {
    pub labels: usize,
    pub matched: usize,
    pub predictions: usize,
    pub accuracy_sum: f64,
    pub frames: usize,
}

impl Score {
    pub fn add(
        &mut self,
        preds: &[Vec<Option<f64>>],
        labels: &[Vec<Option<f64>>],
        rows: &[f64],
        scale: f64,
    ) {
        self.frames += 1;
        let preds: Vec<Vec<Option<f64>>> = preds
            .iter()
            .filter(|p| p.iter().any(Option::is_some))
            .map(|p| p.iter().map(|x| x.map(|x| x * scale)).collect())
            .collect();
        self.predictions += preds.len();
        for l in labels {
            self.labels += 1;
            let tol = tolerance(l, rows);
            let best = preds
                .iter()
                .map(|p| accuracy(p, l, tol))
                .fold(0.0, f64::max);
            self.accuracy_sum += best;
            if std::env::var_os("VPT_REAL_LINES").is_some() {
                println!("  {}", miss_breakdown(&preds, l, tol, rows));
            }
            if best >= 0.85 {
                self.matched += 1;
            }
        }
    }

    /// Mean TuSimple accuracy of the labelled ego lines (rows right of all rows scored).
    pub fn accuracy(&self) -> f64 {
        self.accuracy_sum / self.labels.max(1) as f64
    }

    /// The target: at least 90% of the labelled ego lines matched and a mean accuracy
    /// of at least 0.90.
    pub fn assert_target(&self, name: &str) {
        assert!(
            self.matched as f64 >= 0.9 * self.labels as f64 && self.accuracy() >= 0.9,
            "{}",
            self.line(name)
        );
    }

    pub fn line(&self, name: &str) -> String {
        format!(
            "{name}: {} frames, {}/{} ego lines matched ({:.1}%), accuracy {:.3}, FP {}, FN {}",
            self.frames,
            self.matched,
            self.labels,
            100.0 * self.matched as f64 / self.labels.max(1) as f64,
            self.accuracy(),
            self.predictions - self.matched.min(self.predictions),
            self.labels - self.matched
        )
    }
}

/// A file under `lane-vision/cameras/`, by name; a missing one is named.
fn cameras_file(name: &str) -> String {
    let path = Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("cameras")
        .join(name);
    std::fs::read_to_string(&path).unwrap_or_else(|e| panic!("{}: {e}", path.display()))
}

/// A camera file under `lane-vision/cameras/`, by name.
pub fn camera(name: &str) -> Camera {
    Camera::from_ron(&cameras_file(name), name).unwrap_or_else(|e| panic!("{e}"))
}

/// Which way round a labelled set is scored: as the camera took it, or mirrored left to
/// right, frames, labels and camera alike: the same roads laid out the other way round (as
/// where traffic keeps left: CULane's fence and yellow line on the car's right, its dashed
/// line on the left). The lane model treats the two sides alike, so the figures should hold;
/// settings or steps fitted to one side's layout would show here.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Side {
    /// The frames as taken.
    AsTaken,
    /// Every frame, its labels and the camera mirrored.
    Mirrored,
}

/// `cam` seen in a mirror: image column `u` to `width - 1 - u` (a pixel's centre is at its
/// whole column, where the warp samples it), ground `x` to `-x`; only a homography camera.
pub fn mirrored(cam: &Camera) -> Camera {
    let Camera::Homography { config, .. } = cam else {
        panic!("only a homography camera is mirrored here");
    };
    let last = f64::from(config.width_px) - 1.0;
    let mut c = config.clone();
    c.image_points.iter_mut().for_each(|p| p.0 = last - p.0);
    c.ground_points.iter_mut().for_each(|p| p.0 = -p.0);
    c.mask.iter_mut().flatten().for_each(|p| p.0 = last - p.0);
    c.vanishing_point_px = c.vanishing_point_px.map(|(u, v)| (last - u, v));
    Camera::new(CameraConfig::Homography(c)).expect("a mirrored camera is a camera")
}

/// `img` mirrored left to right.
pub fn mirror_image(img: &mut Rgb) {
    let w = img.width;
    for row in img.data.chunks_exact_mut(3 * w) {
        for i in 0..w / 2 {
            for c in 0..3 {
                row.swap(3 * i + c, 3 * (w - 1 - i) + c);
            }
        }
    }
}

pub fn pipeline(camera_file: &str, config: &str) -> LanePipeline {
    pipeline_on(camera(camera_file), config)
}

/// [`pipeline`] through the camera `cam`.
pub fn pipeline_on(cam: Camera, config: &str) -> LanePipeline {
    let text = cameras_file(config);
    let mut cfg: PipelineConfig = ron::Options::default()
        .from_str(&text)
        .unwrap_or_else(|e| panic!("{config}: {e}"));
    // For a person tuning: `VPT_REAL_EXPOSURE=off` or
    // `low,high,range,gain[,neutral_clipped 0/1[,min_contrast]]` replaces the file's exposure
    // stretch.
    if let Ok(v) = std::env::var("VPT_REAL_EXPOSURE") {
        let n: Vec<f64> = v.split(',').filter_map(|t| t.parse().ok()).collect();
        cfg.exposure = (n.len() >= 4).then(|| Exposure {
            low_percentile: n[0],
            high_percentile: n[1],
            min_range: n[2],
            max_gain: n[3],
            neutral_clipped: n.get(4).is_some_and(|&c| c != 0.0),
            min_contrast: n.get(5).copied().unwrap_or(0.0),
        });
    }
    LanePipeline::new(cam, cfg).expect("pipeline")
}

/// How far past its farthest seen window a line is drawn, metres (along its tangent beyond the
/// view): the labels draw a lane line through the gaps of a broken line and on towards the
/// horizon, well past the view's far edge. Chosen on TuSimple's tuning clip (accuracy 0.831,
/// 0.857, 0.870, 0.875, 0.872 for 10, 30, 60, 100, 200 m); CULane's scored rows end inside its
/// view, so it does not change CULane's score. `VPT_REAL_BEYOND_M` overrides it, for a person
/// tuning.
pub const BEYOND_M: f64 = 100.0;

/// The frame's lines in image pixels at `rows`: every fitted line, however few windows saw it,
/// the lines `vpt frames --lanes-out` writes (it rounds them to whole pixels; this does not).
/// The scoring once left out lines seen in fewer than 3 windows, which the command writes
/// (docs/lane-vision.md, nineteenth session).
pub fn predictions(p: &mut LanePipeline, img: &Rgb, rows: &[f64]) -> Vec<Vec<Option<f64>>> {
    p.process(img).expect("frame");
    p.fits()
        .iter()
        .flatten()
        .map(|f| {
            let beyond = std::env::var("VPT_REAL_BEYOND_M")
                .ok()
                .and_then(|v| v.parse().ok())
                .unwrap_or(BEYOND_M);
            p.line_in_image(f, rows, beyond)
        })
        .collect()
}

/// A labelled set scored in its two parts: `tune`, the frames the settings were chosen on, and
/// `validate`, frames no setting was chosen on.
#[derive(Debug, Default)]
pub struct Split {
    pub tune: Score,
    pub validate: Score,
    /// The validation part without the frames of one near-stationary scene that fill a third
    /// of it (CULane 01530-02310, issue 13); printed only, so that the scene does not hide
    /// the rest.
    pub validate_moving: Option<Score>,
    /// Each part by stretches of [`BLOCK_FRAMES`] video frames (CULane; first frame number,
    /// score), in order: the sequence's places, which a per-frame figure weighs by how long
    /// the car stood at each.
    pub blocks: Vec<(u32, Score)>,
}

/// A stretch of the CULane drive scored on its own ([`Split::blocks`]): 300 video frames, 10 s,
/// up to 10 labelled frames (some frames have no labels).
pub const BLOCK_FRAMES: u32 = 300;

impl Split {
    /// Prints both parts; asserts the target on the validation part and that the two parts'
    /// accuracies lie within 0.05 of each other (settings that only fit the tuning frames
    /// show as a gap).
    pub fn report_and_assert(&self, name: &str) {
        println!("{}", self.tune.line(&format!("{name} tuning part")));
        println!("{}", self.validate.line(&format!("{name} validation part")));
        if let Some(m) = &self.validate_moving {
            println!(
                "{}",
                m.line(&format!("{name} validation part without 01530-02310"))
            );
        }
        if !self.blocks.is_empty() {
            // Printed only: which stretches of the drive a change moves.
            let mut line = format!("{name} by {BLOCK_FRAMES}-frame stretches:");
            let (mut tune, mut validate) = ((0.0, 0usize), (0.0, 0usize));
            for (first, b) in &self.blocks {
                line += &format!(" {first:05} {}/{}", b.matched, b.labels);
                let part = if *first <= CULANE_LAST_TUNING_FRAME {
                    &mut tune
                } else {
                    &mut validate
                };
                *part = (part.0 + b.accuracy(), part.1 + 1);
            }
            println!("{line}");
            println!(
                "{name} mean over stretches: tuning {:.3} ({} stretches), validation {:.3} ({})",
                tune.0 / tune.1.max(1) as f64,
                tune.1,
                validate.0 / validate.1.max(1) as f64,
                validate.1
            );
        }
        self.validate
            .assert_target(&format!("{name} validation part"));
        let gap = (self.tune.accuracy() - self.validate.accuracy()).abs();
        assert!(
            gap <= 0.05,
            "{name}: tuning {:.3} and validation {:.3} differ by {gap:.3}",
            self.tune.accuracy(),
            self.validate.accuracy()
        );
    }
}

/// The last CULane frame of the tuning part: frames 00000-01320 tune, 01350-02670 validate.
pub const CULANE_LAST_TUNING_FRAME: u32 = 1320;

/// The camera and pipeline files (under lane-vision/cameras) a set is scored through: the
/// `shipped` ones, or for a person tuning those `VPT_REAL_{SET}_CAMERA` and
/// `VPT_REAL_{SET}_PIPELINE` name (`set` upper-cased), which the run then says, so that an
/// asserting test run with them left set shows it.
fn scored_files(set: &str, shipped: (&str, &str)) -> (String, String) {
    let var = |what: &str, default: &str| {
        // Set but empty (`VPT_REAL_CULANE_CAMERA= cargo test ...`) is the default too.
        std::env::var(format!("VPT_REAL_{}_{what}", set.to_uppercase()))
            .ok()
            .filter(|v| !v.trim().is_empty())
            .unwrap_or_else(|| default.to_string())
    };
    let (camera, config) = (var("CAMERA", shipped.0), var("PIPELINE", shipped.1));
    if (camera.as_str(), config.as_str()) != shipped {
        println!("{set} scored through {camera} and {config} (not the shipped files)");
    }
    (camera, config)
}

/// The CULane sequence through `culane.ron` and `culane-pipeline.ron`, in order (the filters
/// carry over), scored at rows 330..480, split at [`CULANE_LAST_TUNING_FRAME`].
pub fn culane_score() -> Split {
    culane_score_with(&|_, _| {}, u32::MAX)
}

/// [`culane_score`] of the frames changed by `edit` (given each frame and its number, a seed),
/// up to frame `last` (the parts' lines are counted only on the frames scored).
pub fn culane_score_with(edit: &dyn Fn(&mut Rgb, u64), last: u32) -> Split {
    culane_score_through(("culane.ron", "culane-pipeline.ron"), edit, last)
}

/// The CULane sequence's frames in order, each with its number.
pub fn culane_frames() -> Vec<(PathBuf, u32)> {
    let dir = data().join("culane-seq");
    let mut files: Vec<PathBuf> = std::fs::read_dir(&dir)
        .expect("culane")
        .map(|e| e.expect("entry").path())
        .filter(|p| p.extension().is_some_and(|e| e == "jpg"))
        .collect();
    files.sort();
    files
        .into_iter()
        .map(|f| {
            let frame: u32 = f
                .file_stem()
                .and_then(|s| s.to_str())
                .and_then(|s| s.parse().ok())
                .expect("frames are named by number");
            (f, frame)
        })
        .collect()
}

/// The labelled lines of CULane frame `frame` (its `.lines.txt`), each as image points `(x,
/// y)`; `None` where the frame has no label file.
pub fn culane_lines(frame: &Path) -> Option<Vec<Vec<(f64, f64)>>> {
    let text = std::fs::read_to_string(frame.with_extension("lines.txt")).ok()?;
    Some(
        text.lines()
            .filter(|l| !l.trim().is_empty())
            .map(|l| {
                let v: Vec<f64> = l
                    .split_whitespace()
                    .filter_map(|t| t.parse().ok())
                    .collect();
                v.chunks(2).map(|c| (c[0], c[1])).collect()
            })
            .collect(),
    )
}

/// [`culane_score_with`] through the shipped camera and pipeline files `shipped` of
/// `cameras/` (`VPT_REAL_CULANE_CAMERA` and `VPT_REAL_CULANE_PIPELINE` override them).
pub fn culane_score_through(
    shipped: (&str, &str),
    edit: &dyn Fn(&mut Rgb, u64),
    last: u32,
) -> Split {
    // `VPT_REAL_CULANE_CAMERA=culane-calibrated.ron` scores through the fitted camera.
    let (camera, config) = scored_files("CULane", shipped);
    let mut p = pipeline(&camera, &config);
    culane_score_on(&mut p, edit, last)
}

/// [`culane_score`] with the frames, labels and camera mirrored ([`Side::Mirrored`]).
pub fn culane_score_mirrored() -> Split {
    let (camera_file, config) = scored_files("CULane", ("culane.ron", "culane-pipeline.ron"));
    let mut p = pipeline_on(mirrored(&camera(&camera_file)), &config);
    culane_score_side(
        &mut p,
        &|_, _| {},
        u32::MAX,
        Side::Mirrored,
        Playback::EVERY_FRAME,
    )
}

/// [`culane_score_with`] through the pipeline `p` (its state at the end is the sequence's).
pub fn culane_score_on(p: &mut LanePipeline, edit: &dyn Fn(&mut Rgb, u64), last: u32) -> Split {
    culane_score_side(p, edit, last, Side::AsTaken, Playback::EVERY_FRAME)
}

/// Which of the CULane sequence's frames a run sees, in which order, and whether each starts
/// afresh: every `every`th of them (frame numbers 30 apart: one a second) from the `phase`th,
/// forwards or `reversed`. Dropping frames makes the car move further between frames (two seconds apart,
/// the lines move twice as far in a curve), as a slower camera or a faster car would; the
/// sequence reversed drives the same road with other motion between frames.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Playback {
    /// One frame in this many (1: all).
    pub every: u32,
    /// The first frame's place among them (0..every).
    pub phase: u32,
    /// Last frame first.
    pub reversed: bool,
    /// Every frame started afresh (the pipeline's lines forgotten before it, as frames of
    /// unrelated drives in one folder would be).
    pub afresh: bool,
}

impl Playback {
    /// Every frame, in order: the sequence as the tests score it.
    pub const EVERY_FRAME: Self = Self {
        every: 1,
        phase: 0,
        reversed: false,
        afresh: false,
    };

    /// Whether frame number `frame` is played.
    fn plays(&self, frame: u32) -> bool {
        (frame / 30) % self.every.max(1) == self.phase
    }
}

/// [`culane_score`] played as `playback` says, through the shipped files (or those the
/// `VPT_REAL_CULANE_*` variables name). The parts hold fewer lines than the whole sequence's
/// when frames are dropped.
pub fn culane_score_played(playback: Playback) -> Split {
    let (camera, config) = scored_files("CULane", ("culane.ron", "culane-pipeline.ron"));
    let mut p = pipeline(&camera, &config);
    culane_score_side(&mut p, &|_, _| {}, u32::MAX, Side::AsTaken, playback)
}

/// [`culane_score_on`], the frames taken or mirrored (`side`; the pipeline's camera must be
/// too), played as `playback` says.
fn culane_score_side(
    p: &mut LanePipeline,
    edit: &dyn Fn(&mut Rgb, u64),
    last: u32,
    side: Side,
    playback: Playback,
) -> Split {
    let rows: Vec<f64> = (33..=48).map(|r| f64::from(r) * 10.0).collect();
    let mut split = Split::default();
    let mut frames = culane_frames();
    if playback.reversed {
        frames.reverse();
    }
    for (f, frame) in &frames {
        let (f, frame) = (f, *frame);
        if frame > last || !playback.plays(frame) {
            continue;
        }
        if playback.afresh {
            p.reset();
        }
        let mut img = Rgb::load(f).expect("image");
        edit(&mut img, u64::from(frame));
        if side == Side::Mirrored {
            mirror_image(&mut img);
        }
        let preds = predictions(p, &img, &rows);
        let Some(mut lines) = culane_lines(f) else {
            continue;
        };
        if side == Side::Mirrored {
            let last_column = img.width as f64 - 1.0;
            lines.reverse();
            lines
                .iter_mut()
                .flatten()
                .for_each(|pt| pt.0 = last_column - pt.0);
        }
        let labels: Vec<Vec<Option<f64>>> = lines
            .iter()
            .map(|pts| rows.iter().map(|&r| label_x(pts, r)).collect())
            .collect();
        if labels.is_empty() {
            continue;
        }
        if let Some(dir) = std::env::var_os("VPT_REAL_DEBUG") {
            debug_dump(p, Path::new(&dir), f, &preds, &labels, &rows);
        }
        // Stretches start at a part's first frame, so that none straddles the split.
        let start = if frame <= CULANE_LAST_TUNING_FRAME {
            0
        } else {
            CULANE_LAST_TUNING_FRAME + 30
        };
        let first = start + (frame - start) / BLOCK_FRAMES * BLOCK_FRAMES;
        if split.blocks.last().is_none_or(|(f, _)| *f != first) {
            split.blocks.push((first, Score::default()));
        }
        if let Some((_, b)) = split.blocks.last_mut() {
            b.add(&preds, &labels, &rows, 1.0);
        }
        if frame > CULANE_LAST_TUNING_FRAME && !(1530..=2310).contains(&frame) {
            split
                .validate_moving
                .get_or_insert_with(Score::default)
                .add(&preds, &labels, &rows, 1.0);
        }
        let part = if frame <= CULANE_LAST_TUNING_FRAME {
            &mut split.tune
        } else {
            &mut split.validate
        };
        let before = part.matched;
        part.add(&preds, &labels, &rows, 1.0);
        if std::env::var_os("VPT_REAL_FRAMES").is_some() {
            // For a person tuning: each frame's matched lines.
            println!(
                "{}: {}/{}",
                f.display(),
                part.matched - before,
                labels.len()
            );
            if let Some(est) = p.online() {
                println!("  {}", est.summary());
            }
        }
    }
    let enough = 50 / playback.every.max(1) as usize;
    assert!(
        split.tune.labels > enough
            && (last <= CULANE_LAST_TUNING_FRAME || split.validate.labels > enough)
    );
    split
}

/// For a person tuning: the vote image with the windows (seen 255, predicted 128) and the
/// frame's predictions and labels as JSON, into `dir`.
pub fn debug_dump(
    p: &LanePipeline,
    dir: &Path,
    frame: &Path,
    preds: &[Vec<Option<f64>>],
    labels: &[Vec<Option<f64>>],
    rows: &[f64],
) {
    std::fs::create_dir_all(dir).expect("dir");
    // TuSimple frames are all `20.jpg`: their clip folders name them.
    let name = frame
        .iter()
        .rev()
        .take(3)
        .map(|c| c.to_string_lossy().replace(".jpg", ""))
        .collect::<Vec<_>>()
        .join("-");
    let mut v = p.votes().clone();
    v.data.iter_mut().for_each(|x| *x = x.saturating_mul(60));
    let cfg = *p.view().config();
    for t in p.trackers() {
        for w in t.windows() {
            let c = ((w.x_m - cfg.left_m) / cfg.m_per_px) as isize;
            let r = ((cfg.far_m - w.y_m) / cfg.m_per_px) as isize;
            for dc in -2..=2 {
                let cc = c + dc;
                if cc >= 0 && (cc as usize) < v.width && r >= 0 && (r as usize) < v.height {
                    v.data[r as usize * v.width + cc as usize] = if w.seen { 255 } else { 200 };
                }
            }
        }
    }
    v.save_png(&dir.join(format!("{name}-votes.png")))
        .expect("png");
    p.birdseye()
        .save_png(&dir.join(format!("{name}-bird.png")))
        .expect("png");
    for (k, c) in p.equalized().iter().enumerate() {
        c.save_png(&dir.join(format!("{name}-eq{k}.png")))
            .expect("png");
    }
    let windows: Vec<Vec<(f64, f64, bool)>> = p
        .trackers()
        .iter()
        .map(|t| t.windows().iter().map(|w| (w.x_m, w.y_m, w.seen)).collect())
        .collect();
    let json = serde_json::json!({ "preds": preds, "labels": labels, "rows": rows,
        "frame": frame.to_string_lossy(), "windows": windows });
    std::fs::write(dir.join(format!("{name}.json")), json.to_string()).expect("json");
}

/// The two labelled lines nearest the image centre at the bottom row, left then right: the ego
/// lane. A line that ends higher up (a road edge leaving the image's side) is extended to the
/// bottom row along the straight line through its lowest five points, so that it is compared
/// where the ego lane's lines are, not at its last labelled row.
pub fn ego_lines(
    lanes: &[Vec<Option<f64>>],
    rows: &[f64],
    centre_px: f64,
) -> Vec<Vec<Option<f64>>> {
    let bottom_row = rows.iter().copied().fold(f64::MIN, f64::max);
    let bottom = |l: &Vec<Option<f64>>| -> Option<f64> {
        let pts: Vec<(f64, f64)> = l
            .iter()
            .zip(rows)
            .filter_map(|(x, &y)| x.map(|x| (x, y)))
            .collect();
        let low = &pts[pts.len().saturating_sub(5)..];
        match low {
            [] => None,
            [(x, _)] => Some(*x),
            _ => {
                let n = low.len() as f64;
                let (my, mx) = (
                    low.iter().map(|p| p.1).sum::<f64>() / n,
                    low.iter().map(|p| p.0).sum::<f64>() / n,
                );
                let syy: f64 = low.iter().map(|p| (p.1 - my).powi(2)).sum();
                let sxy: f64 = low.iter().map(|p| (p.1 - my) * (p.0 - mx)).sum();
                Some(mx + sxy / syy * (bottom_row - my))
            }
        }
    };
    let left = lanes
        .iter()
        .filter(|l| bottom(l).is_some_and(|x| x < centre_px))
        .max_by(|a, b| bottom(a).partial_cmp(&bottom(b)).expect("finite"));
    let right = lanes
        .iter()
        .filter(|l| bottom(l).is_some_and(|x| x >= centre_px))
        .min_by(|a, b| bottom(a).partial_cmp(&bottom(b)).expect("finite"));
    left.into_iter().chain(right).cloned().collect()
}

/// The TuSimple clip the settings were chosen on (and `tusimple.ron` calibrated on, frame
/// 33600): its 4 frames are the tuning part, the 6 frames of clip 0313-2 the validation part.
pub const TUSIMPLE_TUNING_CLIP: &str = "clips/0313-1/";

/// The ten TuSimple frames, each a fresh start, scored on the full-resolution labels, split by
/// clip ([`TUSIMPLE_TUNING_CLIP`]).
pub fn tusimple_score() -> Split {
    tusimple_score_with(&|_, _| {})
}

/// [`tusimple_score`] of the frames changed by `edit` (given each frame and its place in the
/// label file, a seed).
pub fn tusimple_score_with(edit: &dyn Fn(&mut Rgb, u64)) -> Split {
    tusimple_score_side(edit, Side::AsTaken)
}

/// [`tusimple_score`] with the frames, labels and camera mirrored ([`Side::Mirrored`]).
pub fn tusimple_score_mirrored() -> Split {
    tusimple_score_side(&|_, _| {}, Side::Mirrored)
}

/// [`tusimple_score_with`], the frames taken or mirrored (`side`).
fn tusimple_score_side(edit: &dyn Fn(&mut Rgb, u64), side: Side) -> Split {
    // Scored as the official script does, on the full-resolution labels (20 px tolerance):
    // predictions at the 512x288 rows, scaled by 2.5.
    let dir = data().join("tusimple");
    let text =
        std::fs::read_to_string(dir.join("label_data_fullres_1280x720.json")).expect("labels");
    let (camera, config) = scored_files("TuSimple", ("tusimple.ron", "tusimple-pipeline.ron"));
    let mut split = Split::default();
    for (k, line) in text.lines().filter(|l| !l.trim().is_empty()).enumerate() {
        let v: serde_json::Value = serde_json::from_str(line).expect("JSON");
        let rows: Vec<f64> = v["h_samples"]
            .as_array()
            .expect("h_samples")
            .iter()
            .filter_map(serde_json::Value::as_f64)
            .collect();
        let lanes: Vec<Vec<Option<f64>>> = v["lanes"]
            .as_array()
            .expect("lanes")
            .iter()
            .map(|l| {
                l.as_array()
                    .expect("lane")
                    .iter()
                    .map(|x| x.as_f64().filter(|&x| x >= 0.0))
                    .collect()
            })
            .collect();
        let mut img =
            Rgb::load(&dir.join(v["raw_file"].as_str().expect("raw_file"))).expect("image");
        edit(&mut img, k as u64);
        let (lanes, cam) = match side {
            Side::AsTaken => (lanes, self::camera(&camera)),
            Side::Mirrored => {
                mirror_image(&mut img);
                // The labels are of the full 1280x720 frame, 2.5 times the 512x288 one's
                // pixels: its last column, 511, is 1277.5 there.
                let last_column = 2.5 * (img.width as f64 - 1.0);
                let lanes = lanes
                    .iter()
                    .rev()
                    .map(|l| l.iter().map(|x| x.map(|x| last_column - x)).collect())
                    .collect();
                (lanes, mirrored(&self::camera(&camera)))
            }
        };
        // The ego lines either side of the image's centre column, mirrored too.
        let centre = match side {
            Side::AsTaken => 640.0,
            Side::Mirrored => 2.5 * (img.width as f64 - 1.0) - 640.0,
        };
        let labels = ego_lines(&lanes, &rows, centre);
        let mut p = pipeline_on(cam, &config);
        let small: Vec<f64> = rows.iter().map(|r| r / 2.5).collect();
        let preds = predictions(&mut p, &img, &small);
        if let Some(dir) = std::env::var_os("VPT_REAL_DEBUG") {
            // Labels at the 512x288 image's scale, like the predictions.
            let small_labels: Vec<Vec<Option<f64>>> = labels
                .iter()
                .map(|l| l.iter().map(|x| x.map(|x| x / 2.5)).collect())
                .collect();
            let frame = data()
                .join("tusimple")
                .join(v["raw_file"].as_str().expect("raw_file"));
            debug_dump(&p, Path::new(&dir), &frame, &preds, &small_labels, &small);
        }
        let raw = v["raw_file"].as_str().expect("raw_file");
        let part = if raw.starts_with(TUSIMPLE_TUNING_CLIP) {
            &mut split.tune
        } else {
            &mut split.validate
        };
        let before = part.matched;
        part.add(&preds, &labels, &rows, 2.5);
        if std::env::var_os("VPT_REAL_FRAMES").is_some() {
            println!("{raw}: {}/{}", part.matched - before, labels.len());
        }
    }
    assert!(split.tune.labels >= 8 && split.validate.labels >= 12);
    split
}

pub mod appearance;
