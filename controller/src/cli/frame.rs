//! `vpt frame` and `vpt frames`: the lane pipeline on images, with pictures a person can look
//! at, a CSV of measurements, stage timing, and TuSimple-format predictions.

use std::io::Write;
use std::path::{Path, PathBuf};
use std::process::ExitCode;

use lane_vision::image::Rgb;
use lane_vision::{Camera, FrameResult, LanePipeline, PipelineConfig};
use plotters::prelude::*;

use crate::run::stats;
use crate::{Error, Result};

fn usage(m: impl Into<String>) -> Error {
    Error::Usage(m.into())
}

/// Deepest folder below its folder that `vpt frames` looks into for sequences of frames.
pub const MAX_TREE_DEPTH: usize = 8;

/// What `vpt frames` found to run in a folder: its sequences of frames, and what it passed by.
#[derive(Debug, Default)]
pub struct Sequences {
    /// Each sequence's frames, in name order; the sequences in their folders' name order.
    pub runs: Vec<Vec<PathBuf>>,
    /// Folders below that could not be read, each with why (the others are run).
    pub unreadable: Vec<String>,
    /// Folders of frames below a folder of frames, which are not run (its own frames are).
    pub not_run: Vec<PathBuf>,
    /// Whether the folder is a tree: no frames of its own, its sequences in folders below.
    pub tree: bool,
}

/// The sequences of frames `vpt frames` runs over `dir`: its own frames, one sequence; where it
/// holds none, every folder below it that holds frames, each a sequence, in name order (a
/// CULane-style tree: driver / video / frames). Below a folder of frames nothing more is run
/// (its folders of frames are listed in [`Sequences::not_run`]), nor looked for deeper than
/// [`MAX_TREE_DEPTH`]; links to folders are not followed (a link to a folder above would
/// loop). A folder below that cannot be read is listed and passed by.
///
/// # Errors
/// An unreadable `dir`, or no frames at all.
pub fn sequences(dir: &Path) -> std::result::Result<Sequences, String> {
    let subfolders = |dir: &Path| -> std::result::Result<Vec<PathBuf>, String> {
        let mut subs: Vec<PathBuf> = std::fs::read_dir(dir)
            .map_err(|e| format!("{}: {e}", dir.display()))?
            .filter_map(std::result::Result::ok)
            .filter(|e| e.file_type().is_ok_and(|t| t.is_dir()))
            .map(|e| e.path())
            .collect();
        subs.sort();
        Ok(subs)
    };
    let mut found = Sequences::default();
    if let Ok(files) = crate::run::image_files(dir) {
        // A stray picture at a tree's top (a thumbnail, a screenshot) would otherwise hide
        // every sequence below it without a word.
        found.not_run = subfolders(dir)
            .unwrap_or_default()
            .into_iter()
            .filter(|sub| crate::run::image_files(sub).is_ok())
            .collect();
        found.runs.push(files);
        return Ok(found);
    }
    found.tree = true;
    let mut stack = vec![(subfolders(dir)?, 1usize)];
    // Depth first, in name order: each level's folders are taken from the front.
    while let Some((subs, depth)) = stack.last_mut() {
        let depth = *depth;
        if subs.is_empty() {
            stack.pop();
            continue;
        }
        let sub = subs.remove(0);
        match crate::run::image_files(&sub) {
            Ok(files) => found.runs.push(files),
            Err(_) if depth < MAX_TREE_DEPTH => match subfolders(&sub) {
                Ok(below) => stack.push((below, depth + 1)),
                Err(e) => found.unreadable.push(e),
            },
            Err(_) => {}
        }
    }
    if found.runs.is_empty() {
        let why = if found.unreadable.is_empty() {
            String::new()
        } else {
            format!(
                " ({} unreadable: {})",
                found.unreadable.len(),
                found.unreadable.join("; ")
            )
        };
        return Err(format!(
            "{}: no .jpg or .png frames, nor folders of them ({MAX_TREE_DEPTH} levels deep at \
             most; links to folders are not followed){why}",
            dir.display()
        ));
    }
    Ok(found)
}

/// `path` as a JSON string: quoted, escaped as JSON escapes (a file name may hold any
/// character; Rust's `{:?}` writes some, `\u{301}`, as no JSON reader takes them).
fn json_string(path: &Path) -> String {
    serde_json::to_string(&path.display().to_string()).unwrap_or_else(|_| "\"\"".into())
}

/// `path` as a CSV field: quoted, its quotes doubled, where it holds a comma, a quote or a line
/// break (RFC 4180); else as it is.
fn csv_field(path: &Path) -> String {
    let text = path.display().to_string();
    if text.contains([',', '"', '\n', '\r']) {
        format!("\"{}\"", text.replace('"', "\"\""))
    } else {
        text
    }
}

/// The camera the command uses when none is given and the frames' folder names none.
pub const DEFAULT_CAMERA: &str = "lane-vision/cameras/park.ron";

/// The camera to measure the frames of `folder` with: `given`, which must agree with the
/// folder's `camera.ron` when it has one; else the folder's own; else [`DEFAULT_CAMERA`].
///
/// # Errors
/// Unreadable or invalid descriptions, or a given camera the folder says is not its own.
pub fn camera_for(folder: &Path, given: Option<&Path>) -> Result<Camera> {
    let load = |p: &Path| -> Result<Camera> {
        let text = ron_span::input::read_text(p).map_err(|source| Error::Io {
            path: p.to_path_buf(),
            source,
        })?;
        Camera::from_ron(&text, &p.display().to_string()).map_err(|e| usage(e.to_string()))
    };
    match given {
        Some(p) => {
            let cam = load(p)?;
            crate::sidecar::check(folder, &cam, &p.display().to_string()).map_err(usage)?;
            Ok(cam)
        }
        None => match crate::sidecar::read(folder).map_err(usage)? {
            Some((_, cam)) => Ok(cam),
            None if Path::new(DEFAULT_CAMERA).is_file() => load(Path::new(DEFAULT_CAMERA)),
            None => Err(usage(format!(
                "{} has no {} and no --camera was given (the default {DEFAULT_CAMERA} is \
                 found only from the repository's root)",
                folder.display(),
                crate::sidecar::FILE
            ))),
        },
    }
}

/// Which camera file [`camera_for`] takes for `folder` (a tree's sequence without one of its
/// own takes the tree's, at `top`): what a message about the frames' size names, so that the
/// engineer sees which camera was assumed.
fn camera_name(folder: &Path, top: &Path, given: Option<&Path>) -> String {
    let own = |f: &Path| Some(f.join(crate::sidecar::FILE)).filter(|c| c.is_file());
    match given {
        Some(p) => p.display().to_string(),
        None => match own(folder).or_else(|| own(top)) {
            Some(c) => c.display().to_string(),
            None => format!("{DEFAULT_CAMERA}, the default; --camera names another"),
        },
    }
}

/// The pipeline for a camera and optional pipeline settings.
///
/// # Errors
/// Unreadable or invalid settings.
pub fn pipeline(cam: Camera, settings: Option<&Path>) -> Result<LanePipeline> {
    let read = |p: &Path| {
        ron_span::input::read_text(p).map_err(|source| Error::Io {
            path: p.to_path_buf(),
            source,
        })
    };
    let cfg = match settings {
        Some(p) => PipelineConfig::from_ron(&read(p)?, &p.display().to_string())
            .map_err(|e| usage(e.to_string()))?,
        None => PipelineConfig::default(),
    };
    // A camera the settings cannot use (online calibration of a homography whose lines never
    // meet) is named with the settings' file.
    LanePipeline::new(cam, cfg).map_err(|e| match settings {
        Some(p) => usage(format!("{}: {e}", p.display())),
        None => usage(format!(
            "{e} (with the default pipeline settings; --pipeline names settings for this camera)"
        )),
    })
}

/// The bird's-eye view with the windows (green: saw the line, red: predicted) and each fit.
fn overlay(p: &LanePipeline, r: &FrameResult, path: &Path) -> Result<()> {
    crate::plot::register_font();
    let err = |e: String| Error::Plot {
        path: path.to_path_buf(),
        message: e,
    };
    let bird = p.birdseye();
    let (w, h) = (bird.width as u32, bird.height as u32);
    let scale = 3u32;
    let mut buf = vec![0u8; (w * scale * h * scale * 3) as usize];
    for y in 0..h * scale {
        for x in 0..w * scale {
            let s = 3 * ((y / scale) * w + x / scale) as usize;
            let d = 3 * (y * w * scale + x) as usize;
            buf[d..d + 3].copy_from_slice(&bird.data[s..s + 3]);
        }
    }
    {
        let root = BitMapBackend::with_buffer(&mut buf, (w * scale, h * scale)).into_drawing_area();
        let v = p.view().config();
        let px = |x: f64, y: f64| -> (i32, i32) {
            (
                (((x - v.left_m) / v.m_per_px) * f64::from(scale)) as i32,
                (((v.far_m - y) / v.m_per_px) * f64::from(scale)) as i32,
            )
        };
        let band_h = (v.far_m - v.near_m)
            / p.trackers().first().map_or(1, |t| t.windows().len().max(1)) as f64;
        for t in p.trackers() {
            for win in t.windows() {
                let half = 0.3;
                let (a, b) = (
                    px(win.x_m - half, win.y_m + 0.5 * band_h),
                    px(win.x_m + half, win.y_m - 0.5 * band_h),
                );
                let color = if win.seen { GREEN } else { RED };
                root.draw(&Rectangle::new([a, b], color.stroke_width(1)))
                    .map_err(|e| err(e.to_string()))?;
            }
        }
        for f in p.fits().iter().flatten() {
            let pts: Vec<(i32, i32)> = (0..=100)
                .map(|k| {
                    let y = v.near_m + (v.far_m - v.near_m) * f64::from(k) / 100.0;
                    px(f.x_at(y), y)
                })
                .collect();
            root.draw(&PathElement::new(pts, YELLOW.stroke_width(2)))
                .map_err(|e| err(e.to_string()))?;
        }
        let m = r.measurement;
        // The far point: where EOD and EOA are read, on the line that gave them.
        let far = p.config().far_point_m;
        let (_, far_row) = px(0.0, far);
        root.draw(&PathElement::new(
            vec![(0, far_row), ((w * scale) as i32, far_row)],
            CYAN.mix(0.6).stroke_width(1),
        ))
        .map_err(|e| err(e.to_string()))?;
        if let Some(f) = p
            .fits()
            .get(m.line as usize)
            .copied()
            .flatten()
            .filter(|_| !m.lost)
        {
            root.draw(&Circle::new(px(f.x_at(far), far), 6, CYAN.stroke_width(2)))
                .map_err(|e| err(e.to_string()))?;
        }
        let text = if m.lost {
            "lost".to_string()
        } else {
            format!(
                "EOD {:+.2} m  EOA {:+.1} deg  confidence {:.2}",
                m.eod_m, m.eoa_deg, m.confidence
            )
        };
        let font = ("sans-serif", 15).into_font().color(&WHITE);
        root.draw(&Text::new(text, (4, 4), font.clone()))
            .map_err(|e| err(e.to_string()))?;
        // A metre scale at the bottom left, and the legend.
        let bottom = (h * scale) as i32 - 14;
        let metre = (f64::from(scale) / v.m_per_px) as i32;
        root.draw(&PathElement::new(
            vec![(8, bottom), (8 + metre, bottom)],
            WHITE.stroke_width(3),
        ))
        .map_err(|e| err(e.to_string()))?;
        root.draw(&Text::new("1 m", (12 + metre, bottom - 8), font.clone()))
            .map_err(|e| err(e.to_string()))?;
        let legend: [(&str, RGBColor); 4] = [
            ("window saw the line", GREEN),
            ("window predicted", RED),
            ("fit", YELLOW),
            (&format!("far point, {far} m"), CYAN),
        ];
        for (k, (label, colour)) in legend.iter().enumerate() {
            let y = 24 + 16 * k as i32;
            root.draw(&Rectangle::new([(6, y + 3), (16, y + 11)], colour.filled()))
                .map_err(|e| err(e.to_string()))?;
            root.draw(&Text::new(label.to_string(), (20, y), font.clone()))
                .map_err(|e| err(e.to_string()))?;
        }
        root.present().map_err(|e| err(e.to_string()))?;
    }
    Rgb {
        width: (w * scale) as usize,
        height: (h * scale) as usize,
        data: buf,
    }
    .save_png(path)
    .map_err(|e| usage(e.to_string()))
}

/// The pictures `vpt frame` writes, in its `--out` folder.
pub const PICTURES: [&str; 6] = [
    "birdseye.png",
    "lab_b_clahe.png",
    "hsv_v_clahe.png",
    "hls_l_clahe.png",
    "votes.png",
    "overlay.png",
];

/// `vpt frame`: one image, its pictures and its measurement.
///
/// # Errors
/// An unreadable image, a frame of the wrong size, unwritable pictures.
pub fn frame(
    image: &Path,
    camera: Option<&Path>,
    settings: Option<&Path>,
    out_dir: &Path,
    out: &mut dyn Write,
) -> Result<ExitCode> {
    let folder = match image.parent() {
        Some(d) if !d.as_os_str().is_empty() => d,
        _ => Path::new("."),
    };
    let mut p = pipeline(camera_for(folder, camera)?, settings)?;
    let img = Rgb::load(image).map_err(|e| usage(e.to_string()))?;
    let r = p.process(&img).map_err(|e| {
        usage(format!(
            "{}: {e} (through {})",
            image.display(),
            camera_name(folder, folder, camera)
        ))
    })?;
    // `vpt frame frames/overlay.png --out frames` would draw over the frame it read.
    let outputs = PICTURES.map(|name| out_dir.join(name));
    let sidecar = folder.join(crate::sidecar::FILE);
    let mut inputs: Vec<(&Path, &str)> = vec![(image, "the frame"), (&sidecar, "its camera file")];
    inputs.extend(camera.map(|c| (c, "the camera file")));
    inputs.extend(settings.map(|c| (c, "the pipeline file")));
    for o in &outputs {
        crate::outputs::refuse_inputs(o, "--out", &inputs).map_err(usage)?;
        // Found before any picture is written, not after five of them.
        if o.is_dir() {
            return Err(usage(format!(
                "--out: a folder is in the way of {}",
                o.display()
            )));
        }
    }
    std::fs::create_dir_all(out_dir).map_err(|source| Error::Io {
        path: out_dir.to_path_buf(),
        source,
    })?;
    // Each picture written beside its place and renamed onto it: a link there is replaced.
    let save =
        |img: &dyn Fn(&Path) -> std::result::Result<(), lane_vision::image::ImageFileError>,
         path: &Path| {
            crate::outputs::write_via(path, |tmp| {
                img(tmp).map_err(|e| std::io::Error::other(e.to_string()))
            })
            .map_err(|source| Error::Io {
                path: path.to_path_buf(),
                source,
            })
        };
    save(&|t| p.birdseye().save_png(t), &outputs[0])?;
    for (g, path) in p.equalized().iter().zip(&outputs[1..4]) {
        save(&|t| g.save_png(t), path)?;
    }
    let mut votes = p.votes().clone();
    votes
        .data
        .iter_mut()
        .for_each(|v| *v = v.saturating_mul(85));
    save(&|t| votes.save_png(t), &outputs[4])?;
    crate::outputs::write_via(&outputs[5], |tmp| {
        overlay(&p, &r, tmp).map_err(|e| std::io::Error::other(e.to_string()))
    })
    .map_err(|source| Error::Io {
        path: outputs[5].clone(),
        source,
    })?;
    let m = r.measurement;
    writeln!(
        out,
        "EOD {:+.4} m  EOA {:+.3} deg  curvature {:+.5} 1/m  windows {}/{}  residual {:.3} m{}",
        m.eod_m,
        m.eoa_deg,
        m.curvature_per_m,
        m.windows_seen,
        m.windows_total,
        m.residual_m,
        if m.lost { "  LOST" } else { "" }
    )
    .map_err(Error::stdio)?;
    writeln!(out, "wrote birdseye.png, lab_b_clahe.png, hsv_v_clahe.png, hls_l_clahe.png, votes.png, overlay.png to {}", out_dir.display()).map_err(Error::stdio)?;
    Ok(ExitCode::SUCCESS)
}

/// Whether the regular file at `path` begins with a TuSimple label line: a JSON object with
/// `h_samples` and `lanes` and no `run_time` (the predictions `--lanes-out` writes have one).
fn looks_like_labels(path: &Path) -> bool {
    use std::io::Read;
    if !path.is_file() {
        return false;
    }
    let mut head = Vec::new();
    let read = std::fs::File::open(path).and_then(|f| f.take(1 << 20).read_to_end(&mut head));
    if read.is_err() {
        return false;
    }
    let first = head.split(|&b| b == b'\n').next().unwrap_or_default();
    serde_json::from_slice::<serde_json::Value>(first).is_ok_and(|v| {
        v.get("h_samples").is_some() && v.get("lanes").is_some() && v.get("run_time").is_none()
    })
}

/// Refuses a `--lanes-out` file that is one of the run's inputs, a label file or its CSV: a
/// tired engineer's `--lanes-out out/frames/measurements.csv`, `--lanes-out frames/00000.jpg`
/// or `--lanes-out frames/00030.lines.txt` would overwrite it without a word (the same file
/// by a link, hard or symbolic, too).
fn refuse_to_overwrite(
    lanes_out: &Path,
    csv_path: &Path,
    runs: &[Vec<PathBuf>],
    camera: Option<&Path>,
    settings: Option<&Path>,
) -> Result<()> {
    let is_label = lanes_out
        .file_name()
        .and_then(|n| n.to_str())
        .is_some_and(|n| n.ends_with(".lines.txt"));
    if is_label {
        return Err(usage(format!(
            "--lanes-out {}: a CULane label file's name; the predictions are JSON lines \
             (lanes.json)",
            lanes_out.display()
        )));
    }
    if looks_like_labels(lanes_out) {
        return Err(usage(format!(
            "--lanes-out {}: it holds TuSimple labels (its first line has `h_samples` and \
             `lanes` but no `run_time`, which predictions have): it would be overwritten",
            lanes_out.display()
        )));
    }
    let mut inputs: Vec<(PathBuf, &str)> = vec![(csv_path.to_path_buf(), "the measurements CSV")];
    inputs.extend(camera.map(|c| (c.to_path_buf(), "the camera file")));
    inputs.extend(settings.map(|c| (c.to_path_buf(), "the pipeline file")));
    // A file not there yet can be none of the inputs but the CSV, written before it.
    if lanes_out.exists() {
        for files in runs {
            if let Some(folder) = files.first().and_then(|f| f.parent()) {
                inputs.push((folder.join(crate::sidecar::FILE), "a folder's camera file"));
            }
            inputs.extend(files.iter().map(|f| (f.clone(), "a frame")));
        }
    }
    let named: Vec<(&Path, &str)> = inputs.iter().map(|(p, w)| (p.as_path(), *w)).collect();
    crate::outputs::refuse_inputs(lanes_out, "--lanes-out", &named).map_err(usage)
}

/// `vpt frames`: a folder in order (the filters carry over), a CSV of measurements, the timing
/// summary, and optionally TuSimple-format predictions.
///
/// A bad frame (unreadable, or not the camera's size) is reported on stderr and counted, its
/// CSV row is left empty, and the others go on; the exit status is then 1.
///
/// # Errors
/// An unreadable folder, unwritable outputs.
#[allow(clippy::too_many_arguments)]
pub fn frames(
    dir: &Path,
    camera: Option<&Path>,
    settings: Option<&Path>,
    out_dir: &Path,
    repeat: usize,
    (lanes_out, h_samples, beyond_m): (Option<&Path>, Option<&str>, f64),
    out: &mut dyn Write,
) -> Result<ExitCode> {
    if !(beyond_m.is_finite() && (0.0..=10_000.0).contains(&beyond_m)) {
        return Err(usage(format!(
            "--beyond-m must lie in [0, 10000] m, got {beyond_m}"
        )));
    }
    let cam = camera_for(dir, camera)?;
    let mut p = pipeline(cam.clone(), settings)?;
    let found = sequences(dir).map_err(usage)?;
    for e in &found.unreadable {
        let _ = writeln!(std::io::stderr(), "unreadable folder, passed by: {e}");
    }
    if !found.not_run.is_empty() {
        let names: Vec<String> = found
            .not_run
            .iter()
            .map(|f| f.display().to_string())
            .collect();
        let _ = writeln!(
            std::io::stderr(),
            "note: {} holds frames of its own, so only they are run, not its {} folder(s) of \
             frames directly below ({}); to run those, move its own frames into a folder beside them",
            dir.display(),
            names.len(),
            names.join(", ")
        );
    }
    let runs = found.runs;
    // A tree (no frames of its own): each sequence through its own camera, even the one of a
    // tree of one (which was measured through the tree's camera, silently wrong).
    let tree = found.tree;
    // Named as frames but not files that can be read as such: reported, counted, not played.
    let not_frames: Vec<PathBuf> = runs
        .iter()
        .filter_map(|files| files.first().and_then(|f| f.parent()))
        .flat_map(crate::run::named_but_not_frames)
        .collect();
    for f in &not_frames {
        let _ = writeln!(
            std::io::stderr(),
            "not a frame, passed by: {} (not a regular file: a FIFO, a device, a folder or a \
             broken link)",
            f.display()
        );
    }
    let height = f64::from(p.camera().size().1);
    let rows: Vec<f64> = match h_samples {
        Some(text) => text
            .split(',')
            .map(|v| {
                v.trim()
                    .parse::<f64>()
                    .ok()
                    // Up to the image's bottom edge: CULane's labels give it as a row (590 of
                    // a 590-row image), and a scorer passes the labels' rows.
                    .filter(|r| r.is_finite() && (0.0..=height).contains(r))
                    .ok_or_else(|| {
                        usage(format!(
                            "--h-samples: '{v}' is not a row of the camera's {height}-row image (0 to {height}, its bottom edge)"
                        ))
                    })
            })
            .collect::<Result<Vec<f64>>>()
            .and_then(|rows| {
                // A scorer pairs the k-th x with the label's k-th row: the rows run one way,
                // down the image (TuSimple) or up it (CULane's labels), in the order given; a
                // row out of that order is a typo (42 for 420), not a choice.
                let down = rows.len() < 2 || rows[1] > rows[0];
                match rows
                    .windows(2)
                    .find(|w| if down { w[1] <= w[0] } else { w[1] >= w[0] })
                {
                    Some(w) if w[1] == w[0] => {
                        Err(usage(format!("--h-samples: row {} repeated", w[0])))
                    }
                    Some(w) => Err(usage(format!(
                        "--h-samples: rows must run one way, down the image or up it (as {} \
                         and {} begin); {} follows {}",
                        rows[0], rows[1], w[1], w[0]
                    ))),
                    None => Ok(rows),
                }
            })?,
        None => (0..p.camera().size().1)
            .step_by(10)
            .map(f64::from)
            .collect(),
    };
    // Every frame's TuSimple line names the same rows.
    let h_samples_text = rows
        .iter()
        .map(|r| format!("{r}"))
        .collect::<Vec<_>>()
        .join(", ");
    std::fs::create_dir_all(out_dir).map_err(|source| Error::Io {
        path: out_dir.to_path_buf(),
        source,
    })?;
    let csv_path = out_dir.join("measurements.csv");
    if let Some(path) = lanes_out {
        refuse_to_overwrite(path, &csv_path, &runs, camera, settings)?;
    }
    let mut csv = String::from(
        "frame,file,eod_m,eoa_deg,curvature_per_m,windows_seen,confidence,residual_m,lost,crossing_m,red_light,time_ms\n",
    );
    let mut lanes = String::new();
    let mut times: [Vec<f64>; 6] = Default::default();
    let mut n = 0usize;
    let mut bad = 0usize;
    // Frames measured with no ego line seen.
    let mut lost = 0usize;
    // Frames whose view had red light painted over (the pipeline's `red_light`).
    let mut red = 0usize;
    // Sequences of a tree not run: their own camera file unreadable, invalid or at odds.
    let mut passed_by = 0usize;
    for pass in 0..repeat.max(1) {
        for (k, files) in runs.iter().enumerate() {
            // Each sequence of a tree is its own drive, maybe its own car: it starts afresh,
            // as if run alone (its lines, filters and online calibration), through its
            // folder's camera where that folder describes one (`camera.ron`; a given camera
            // must agree with it), else the tree's.
            if tree {
                let folder = files[0].parent().unwrap_or(dir);
                // A sequence whose own camera.ron cannot be read or disagrees is reported and
                // passed by, as an unreadable folder is: the tree's other drives still run.
                let own = crate::sidecar::read(folder).map_err(usage).and_then(|own| {
                    if camera.is_some() || own.is_some() {
                        pipeline(camera_for(folder, camera)?, settings).map(Some)
                    } else {
                        Ok(None)
                    }
                });
                match own {
                    Ok(Some(own)) => p = own,
                    Ok(None) if k > 0 || pass > 0 => p = pipeline(cam.clone(), settings)?,
                    Ok(None) => {}
                    Err(e) => {
                        if pass == 0 {
                            let _ = writeln!(
                                std::io::stderr(),
                                "sequence {} passed by: {e}",
                                folder.display()
                            );
                            passed_by += 1;
                        }
                        continue;
                    }
                }
            }
            for f in files {
                // A bad frame is reported and counted, and its row left empty; the others go on.
                let r = match Rgb::load(f).map_err(|e| e.to_string()).and_then(|img| {
                    p.process(&img).map_err(|e| {
                        let folder = f.parent().unwrap_or(dir);
                        format!(
                            "{}: {e} (through {})",
                            f.display(),
                            camera_name(folder, dir, camera)
                        )
                    })
                }) {
                    Ok(r) => r,
                    Err(e) => {
                        if pass == 0 {
                            bad += 1;
                            let _ = writeln!(std::io::stderr(), "bad frame: {e}");
                            csv.push_str(&format!("{n},{},,,,,,,,,,\n", csv_field(f)));
                            if lanes_out.is_some() {
                                let raw = json_string(f.strip_prefix(dir).unwrap_or(f));
                                // The run's rows, as every other frame's: a scorer reading
                                // them finds this frame with no lane, not with no rows.
                                lanes.push_str(&format!(
                                "{{\"raw_file\": {raw}, \"lanes\": [], \"h_samples\": [{h_samples_text}], \"run_time\": 0}}\n"
                            ));
                            }
                        }
                        n += 1;
                        continue;
                    }
                };
                let t = r.times;
                for (k, v) in t.seconds().into_iter().enumerate() {
                    times[k].push(v);
                }
                if pass == 0 {
                    let m = r.measurement;
                    lost += usize::from(m.lost);
                    // A lost line has no EOD, EOA, curvature or residual: empty, not zeros.
                    let value = |v: f64| {
                        if m.lost {
                            String::new()
                        } else {
                            v.to_string()
                        }
                    };
                    // Where the ego lines ended at a zebra crossing: empty where they did not.
                    let crossing = p.crossing_m().map_or(String::new(), |c| format!("{c:.2}"));
                    // Empty where the pipeline has no such gate: not "none seen".
                    let lit = if p.config().red_light.is_some() {
                        let seen = p.red_light_seen();
                        red += usize::from(seen);
                        seen.to_string()
                    } else {
                        String::new()
                    };
                    csv.push_str(&format!(
                        "{n},{},{},{},{},{},{},{},{},{crossing},{lit},{:.3}\n",
                        csv_field(f),
                        value(m.eod_m),
                        value(m.eoa_deg),
                        value(m.curvature_per_m),
                        m.windows_seen,
                        m.confidence,
                        value(m.residual_m),
                        m.lost,
                        t.total_s() * 1e3
                    ));
                    if lanes_out.is_some() {
                        let preds: Vec<String> = p
                            .fits()
                            .iter()
                            .flatten()
                            .map(|fit| {
                                // TuSimple's convention: whole pixels, -2 where not seen.
                                let xs: Vec<String> = p
                                    .line_in_image(fit, &rows, beyond_m)
                                    .iter()
                                    .map(|x| format!("{}", x.map_or(-2.0, f64::round)))
                                    .collect();
                                format!("[{}]", xs.join(", "))
                            })
                            .collect();
                        let raw = json_string(f.strip_prefix(dir).unwrap_or(f));
                        lanes.push_str(&format!("{{\"raw_file\": {}, \"lanes\": [{}], \"h_samples\": [{}], \"run_time\": {:.3}}}\n", raw, preds.join(", "), h_samples_text, t.total_s() * 1e3));
                    }
                }
                n += 1;
            }
        }
    }
    crate::outputs::write_replacing(&csv_path, csv.as_bytes()).map_err(|source| Error::Io {
        path: csv_path.clone(),
        source,
    })?;
    if let Some(path) = lanes_out {
        crate::outputs::write_replacing(path, lanes.as_bytes()).map_err(|source| Error::Io {
            path: path.to_path_buf(),
            source,
        })?;
    }
    let passes = repeat.max(1);
    let distinct = n / passes;
    let bad_text = if bad > 0 {
        format!(" ({bad} bad, left empty)")
    } else {
        String::new()
    };
    let unreadable = if found.unreadable.is_empty() {
        String::new()
    } else {
        format!(
            "; {} folder(s) unreadable, passed by",
            found.unreadable.len()
        )
    };
    let not_frames_text = if not_frames.is_empty() {
        String::new()
    } else {
        format!(
            "; {} named as frames but not files, passed by",
            not_frames.len()
        )
    };
    let passed_text = if passed_by > 0 {
        format!("; {passed_by} sequence(s) passed by (their camera)")
    } else {
        String::new()
    };
    let times_text = if passes > 1 {
        format!(", each run {passes} times for the timing")
    } else {
        String::new()
    };
    let in_runs = match (tree, runs.len()) {
        (false, _) => String::new(),
        (true, 1) => " in 1 sequence".to_string(),
        (true, k) => format!(" in {k} sequences"),
    };
    writeln!(
        out,
        "{distinct} frames{in_runs}{bad_text}{times_text}{unreadable}{passed_text}{not_frames_text}; measurements in {}",
        csv_path.display()
    )
    .map_err(Error::stdio)?;
    let measured = distinct.saturating_sub(bad);
    if lost > 0 {
        writeln!(out, "the lane lost in {lost} of {measured} frames").map_err(Error::stdio)?;
    }
    if measured > 0 && lost == measured {
        // Every frame lost is what settings made for another camera give: say which ran.
        let which = match settings {
            Some(s) => format!("the settings of {}", s.display()),
            None => "the built-in settings, made for the park shuttle's camera (--pipeline names \
                     settings for this camera: lane-vision/cameras/*-pipeline.ron)"
                .to_string(),
        };
        let _ = writeln!(
            std::io::stderr(),
            "warning: the lane was lost in every frame, through {which}"
        );
    }
    if p.config().red_light.is_some() {
        writeln!(
            out,
            "red light (tail lights, red cars) painted over in {red} of {} frames' views",
            distinct - bad
        )
        .map_err(Error::stdio)?;
    }
    writeln!(out, "stage        median ms   p99 ms   max ms").map_err(Error::stdio)?;
    for (name, v) in lane_vision::pipeline::StageTimes::NAMES.iter().zip(&times) {
        let (m, p99, x) = stats(v);
        writeln!(
            out,
            "{name:<10} {:>10.3} {:>8.3} {:>8.3}",
            m * 1e3,
            p99 * 1e3,
            x * 1e3
        )
        .map_err(Error::stdio)?;
    }
    // The pipeline file's `online` settings: what the lines said about the camera's pitch.
    if let Some(est) = p.online() {
        let of = if tree { " (the last sequence)" } else { "" };
        writeln!(out, "{}{of}", est.summary()).map_err(Error::stdio)?;
    }
    Ok(
        if bad > 0 || passed_by > 0 || !found.unreadable.is_empty() || !not_frames.is_empty() {
            ExitCode::from(1)
        } else {
            ExitCode::SUCCESS
        },
    )
}
