//! `vpt calibrate`: fit a camera to labelled lane lines over many frames
//! ([`lane_vision::calibrate`]), print the residuals before and after, write the camera RON.
//!
//! Labels: a folder of CULane `*.lines.txt` (frame names are the file stems), or CULane's tree
//! of such folders (driver / video / frames: names are the paths below the folder named), or a
//! TuSimple JSON file, one object a line (frame names are the `raw_file`s). Frames are picked
//! with `--tune` (the fit) and `--validate` (residuals only), each either `FROM..TO` (names
//! compared as text, both ends included, a frame's extension left out) or a name prefix.

use std::fmt::Write as _;
use std::io::Write;
use std::path::{Path, PathBuf};
use std::process::ExitCode;

use lane_vision::calibrate::{
    calibrate, parse_culane_lines, residuals, Calibration, CalibrationSettings, LabelError,
    LabelledFrame, Residuals,
};
use lane_vision::camera::{Camera, CameraConfig};

use crate::{Error, Result};

fn usage(m: impl Into<String>) -> Error {
    Error::Usage(m.into())
}

fn read(p: &Path) -> Result<String> {
    ron_span::input::read_text(p).map_err(|source| Error::Io {
        path: p.to_path_buf(),
        source,
    })
}

/// How deep below the named folder CULane label files are looked for: CULane's own tree is
/// driver / video / frames, two levels; a few more allow a folder of such trees, and bound a
/// loop of linked folders.
const LABEL_DEPTH: usize = 6;

/// The CULane label files in `dir` and below it (to [`LABEL_DEPTH`] levels; hidden entries
/// and linked folders left out), each named by its path below `top` without `.lines.txt`
/// (`00000` in a folder of one sequence, `driver_37_30frame/05181432_0203.MP4/00000` in
/// CULane's tree). Every folder's labels are read, a folder's own and its subfolders' alike
/// (where `vpt frames` runs only a folder's own frames), and an unreadable folder stops the
/// fit with its name.
fn culane_labels_below(
    top: &Path,
    dir: &Path,
    depth: usize,
    frames: &mut Vec<LabelledFrame>,
) -> Result<()> {
    let io = |source| Error::Io {
        path: dir.to_path_buf(),
        source,
    };
    for e in std::fs::read_dir(dir).map_err(io)? {
        let e = e.map_err(io)?;
        let p = e.path();
        let Some(file) = p.file_name().and_then(|n| n.to_str()) else {
            continue;
        };
        if file.starts_with('.') {
            continue;
        }
        // A linked folder is not followed, as `vpt frames` does not: a link back up (`loop ->
        // .`) read every label again under a new name, 630 frames for 90.
        if e.file_type().map_err(io)?.is_dir() {
            if depth < LABEL_DEPTH {
                culane_labels_below(top, &p, depth + 1, frames)?;
            }
        } else if let Some(stem) = file.strip_suffix(".lines.txt") {
            let below = p.parent().and_then(|d| d.strip_prefix(top).ok());
            let name = match below {
                Some(d) if !d.as_os_str().is_empty() => {
                    format!("{}/{stem}", d.to_string_lossy())
                }
                _ => stem.to_string(),
            };
            let frame = parse_culane_lines(&read(&p)?, &p.display().to_string(), &name)
                .map_err(|e| usage(e.to_string()))?;
            frames.push(frame);
        }
    }
    Ok(())
}

/// Reads the labelled frames at `path` (a CULane folder, or a tree of them, or a TuSimple
/// JSON file), sorted by name.
///
/// # Errors
/// Unreadable files, or labels that are not numbers, located by file, line and column.
pub fn read_labels(path: &Path) -> Result<Vec<LabelledFrame>> {
    let mut frames = Vec::new();
    if path.is_dir() {
        culane_labels_below(path, path, 0, &mut frames)?;
        if frames.is_empty() {
            return Err(usage(format!(
                "{}: no CULane label files (*.lines.txt) here or in its folders; name the \
                 folder holding the frames' labels (or CULane's tree of them), or a TuSimple \
                 label file",
                path.display()
            )));
        }
    } else if path.to_string_lossy().ends_with(".lines.txt") {
        return Err(usage(format!(
            "{}: one CULane label file; name the folder holding the sequence's label files",
            path.display()
        )));
    } else {
        frames = parse_tusimple(&read(path)?, &path.display().to_string())
            .map_err(|e| usage(e.to_string()))?;
    }
    frames.sort_by(|a, b| a.name.cmp(&b.name));
    Ok(frames)
}

/// TuSimple labels: one JSON object a line with `raw_file`, `h_samples` (rows) and `lanes`
/// (a column per row, < 0 where the line is absent).
///
/// # Errors
/// A line that is not such an object, located.
pub fn parse_tusimple(text: &str, file: &str) -> Result<Vec<LabelledFrame>, LabelError> {
    let mut frames = Vec::new();
    for (k, line) in text.lines().enumerate() {
        if line.trim().is_empty() {
            continue;
        }
        let err = |column: usize, message: String| LabelError {
            file: file.to_string(),
            line: k + 1,
            column,
            message,
        };
        let v: serde_json::Value =
            serde_json::from_str(line).map_err(|e| err(e.column(), e.to_string()))?;
        let field = |name: &str| v.get(name).ok_or_else(|| err(1, format!("no `{name}`")));
        let name = field("raw_file")?
            .as_str()
            .ok_or_else(|| err(1, "`raw_file` is not text".into()))?
            .to_string();
        let numbers = |x: &serde_json::Value, what: &str| -> Result<Vec<f64>, LabelError> {
            x.as_array()
                .ok_or_else(|| err(1, format!("`{what}` is not a list")))?
                .iter()
                .map(|n| {
                    n.as_f64()
                        .filter(|n| n.is_finite())
                        .ok_or_else(|| err(1, format!("`{what}` holds `{n}`, not a number")))
                })
                .collect()
        };
        let rows = numbers(field("h_samples")?, "h_samples")?;
        let lanes = field("lanes")?
            .as_array()
            .ok_or_else(|| err(1, "`lanes` is not a list".into()))?;
        let mut lines = Vec::new();
        for lane in lanes {
            let us = numbers(lane, "lanes")?;
            if us.len() != rows.len() {
                return Err(err(
                    1,
                    format!(
                        "a lane has {} columns for {} h_samples rows",
                        us.len(),
                        rows.len()
                    ),
                ));
            }
            let pts: Vec<(f64, f64)> = us
                .iter()
                .zip(&rows)
                .filter(|(u, _)| **u >= 0.0)
                .map(|(&u, &v)| (u, v))
                .collect();
            if !pts.is_empty() {
                lines.push(pts);
            }
        }
        frames.push(LabelledFrame { name, lines });
    }
    Ok(frames)
}

/// `name` without a label file's extension (`.lines.txt`) or a frame's
/// ([`crate::run::FRAME_EXTENSIONS`]), any case, so that `00000.jpg..00600.jpg` picks as
/// `00000..00600` does (as text, `00000` sorts before `00000.jpg`, and the first frame was
/// left out).
fn without_extension(name: &str) -> &str {
    let strip = |ext: &str| {
        let n = name.len();
        (n > ext.len() + 1
            && name.is_char_boundary(n - ext.len() - 1)
            && name[n - ext.len() - 1..].starts_with('.')
            && name[n - ext.len()..].eq_ignore_ascii_case(ext))
        .then(|| &name[..n - ext.len() - 1])
    };
    std::iter::once("lines.txt")
        .chain(crate::run::FRAME_EXTENSIONS)
        .find_map(strip)
        .unwrap_or(name)
}

/// Whether frame `name` is in `set`: `FROM..TO` (text order, both included; either end may
/// be left open, `01350..` or `..01320`) or a prefix; a frame's or a label file's extension
/// on either side is left out of the comparison.
#[must_use]
pub fn in_set(name: &str, set: &str) -> bool {
    let name = without_extension(name);
    match set.split_once("..") {
        Some((from, to)) => {
            let (from, to) = (without_extension(from), without_extension(to));
            from <= name && (to.is_empty() || name <= to)
        }
        // A set naming a frame with its extension is that frame (`a/1.jpg` is not `a/10`).
        None if without_extension(set).len() < set.len() => name == without_extension(set),
        None => name.starts_with(set),
    }
}

/// Fewest frames with a vanishing point a fit is not warned about: 10. CULane's sequence
/// gives 38 of its 45 tuning frames; the median of a handful moves with one frame's labels.
const FEW_FRAMES: usize = 10;

fn residual_lines(title: &str, r: &Residuals, s: &mut String) {
    let _ = write!(s, "  {title:<44}");
    for (_, w, _) in &r.width_at_m {
        let _ = write!(s, " {w:>6.3}");
    }
    let _ = writeln!(
        s,
        "   spread {:.3} m   angle {:.2} deg   ({} frames)",
        r.width_spread_m(),
        r.parallel_deg,
        r.frames
    );
}

fn pair(p: (f64, f64)) -> String {
    format!("({:.3}, {:.3})", p.0, p.1)
}

fn list(points: &[(f64, f64)]) -> String {
    points
        .iter()
        .map(|&p| pair(p))
        .collect::<Vec<_>>()
        .join(", ")
}

/// The fitted camera as RON, with comments saying how and on what it was fitted.
#[must_use]
pub fn camera_ron(fit: &Calibration, comment: &str) -> String {
    let mut s = String::new();
    for line in comment.lines() {
        let _ = writeln!(s, "// {line}");
    }
    let mask = |m: &[Vec<(f64, f64)>]| -> String {
        if m.is_empty() {
            return String::new();
        }
        let polys: Vec<String> = m.iter().map(|p| format!("[{}]", list(p))).collect();
        format!("    mask: [{}],\n", polys.join(", "))
    };
    match &fit.config {
        CameraConfig::Homography(c) => {
            let _ = write!(
                s,
                "Homography(\n    width_px: {},\n    height_px: {},\n    image_points: [{}],\n    ground_points: [{}],\n{})\n",
                c.width_px,
                c.height_px,
                list(&c.image_points),
                list(&c.ground_points),
                mask(&c.mask)
            );
        }
        CameraConfig::Mounted(c) => {
            let _ = write!(
                s,
                "Mounted(\n    d_m: {},\n    l_m: {},\n    h_m: {:.4},\n    yaw_deg: {:.4},\n    pitch_deg: {:.4},\n    half_fov_u_deg: {},\n    half_fov_v_deg: {},\n    width_px: {},\n    height_px: {},\n{})\n",
                c.d_m,
                c.l_m,
                c.h_m,
                c.yaw_deg,
                c.pitch_deg,
                c.half_fov_u_deg,
                c.half_fov_v_deg,
                c.width_px,
                c.height_px,
                mask(&c.mask)
            );
        }
    }
    s
}

/// The options of `vpt calibrate`.
#[derive(Debug, Clone)]
pub struct Options {
    /// Labels: a CULane folder or a TuSimple JSON file.
    pub labels: PathBuf,
    /// The starting camera (its form, image size, mask and distance scale are kept).
    pub camera: PathBuf,
    /// Frames to fit on.
    pub tune: Option<String>,
    /// Frames to report residuals on only.
    pub validate: Option<String>,
    /// The ego lane's width, metres.
    pub lane_width_m: f64,
    /// Where to write the fitted camera (not written when absent).
    pub out: Option<PathBuf>,
}

/// Runs `vpt calibrate`.
///
/// # Errors
/// Unreadable or malformed labels or camera (located), no frames in a set, a fit that fails.
pub fn run(o: &Options, out: &mut dyn Write) -> Result<ExitCode> {
    if !(o.lane_width_m > 0.5 && o.lane_width_m < 10.0) {
        return Err(usage(format!(
            "--lane-width-m must lie in (0.5, 10) m, got {}",
            o.lane_width_m
        )));
    }
    if let Some(path) = &o.out {
        // A camera description is a RON file: an --out naming a frame, a label file or the
        // TuSimple JSON is a slip of the hand, and would be overwritten.
        if path.extension().and_then(|e| e.to_str()) != Some("ron") {
            return Err(usage(format!(
                "--out {}: a camera description is written as a .ron file",
                path.display()
            )));
        }
        crate::outputs::refuse_inputs(
            path,
            "--out",
            &[
                (&o.camera, "the starting camera"),
                (&o.labels, "the labels"),
            ],
        )
        .map_err(usage)?;
    }
    let text = read(&o.camera)?;
    let start = Camera::from_ron(&text, &o.camera.display().to_string())
        .map_err(|e| usage(e.to_string()))?;
    let all = read_labels(&o.labels)?;
    // Labels beyond the image are of another camera, or wrong: refused with the size they
    // were checked against (a TuSimple label set at 1280x720 read through a 512x288 camera
    // otherwise fails later, as "no frame has both ego lines near the car"). Lines may run a
    // little past the image's sides, as CULane's are drawn on to its edges.
    let (w, h) = start.size();
    let (w, h) = (f64::from(w), f64::from(h));
    for f in &all {
        let outside = f.lines.iter().flatten().find(|&&(u, v)| {
            !(u.is_finite()
                && v.is_finite()
                && (-w..=2.0 * w).contains(&u)
                && (0.0..=h).contains(&v))
        });
        if let Some((u, v)) = outside {
            return Err(usage(format!(
                "{}: frame {}: a label point at ({u}, {v}) px lies outside the {w}x{h} image of \
                 {} (rows 0 to {h}, columns {} to {}): were these labels made with this camera?",
                o.labels.display(),
                f.name,
                o.camera.display(),
                -w,
                2.0 * w
            )));
        }
    }
    let pick = |set: &Option<String>| -> Vec<LabelledFrame> {
        all.iter()
            .filter(|f| set.as_deref().is_none_or(|s| in_set(&f.name, s)))
            .cloned()
            .collect()
    };
    let tune = pick(&o.tune);
    if tune.is_empty() {
        return Err(usage(format!(
            "{}: no labelled frames in --tune {}",
            o.labels.display(),
            o.tune.as_deref().unwrap_or("(all)")
        )));
    }
    let validate = o.validate.as_ref().map(|_| pick(&o.validate));
    if validate.as_ref().is_some_and(Vec::is_empty) {
        return Err(usage(format!(
            "{}: no labelled frames in --validate {}",
            o.labels.display(),
            o.validate.as_deref().unwrap_or_default()
        )));
    }
    if let Some(v) = &validate {
        // Residuals on frames the fit saw are no holdout: said, not refused (a person may
        // want both sets' rows on purpose).
        let tuned: std::collections::HashSet<&str> = tune.iter().map(|t| t.name.as_str()).collect();
        let both = v.iter().filter(|f| tuned.contains(f.name.as_str())).count();
        if both > 0 {
            let _ = writeln!(
                std::io::stderr(),
                "warning: {both} of the {} --validate frames are in --tune too: their rows are \
                 not a holdout",
                v.len()
            );
        }
    }
    let settings = CalibrationSettings {
        lane_width_m: o.lane_width_m,
        ..CalibrationSettings::default()
    };
    // The fit's failures are of the starting camera and the labels together: both named.
    let fit = calibrate(&start, &tune, &settings).map_err(|e| {
        usage(format!(
            "calibrating {} on {}: {e}",
            o.camera.display(),
            o.labels.display()
        ))
    })?;
    let fitted = Camera::new(fit.config.clone()).map_err(|e| usage(e.to_string()))?;
    if fit.frames_used < FEW_FRAMES {
        let of = if fit.frames_used < tune.len() {
            format!(" of the {} --tune frames", tune.len())
        } else {
            String::new()
        };
        let _ = writeln!(
            std::io::stderr(),
            "warning: {} frame(s){of} gave a vanishing point (two labelled lines meeting); a \
             fit on fewer than {FEW_FRAMES} moves with one frame's labels",
            fit.frames_used
        );
    }

    let mut s = String::new();
    let _ = writeln!(
        s,
        "fitted on {} frames ({} .. {}), {} with a vanishing point",
        tune.len(),
        tune[0].name,
        tune[tune.len() - 1].name,
        fit.frames_used
    );
    let _ = writeln!(
        s,
        "vanishing point ({:.1}, {:.1}) px, frames' median distance from it {:.1} px",
        fit.vanishing_point_px.0, fit.vanishing_point_px.1, fit.vanishing_spread_px
    );
    let _ = writeln!(
        s,
        "pitch {:.3} deg, yaw {:.3} deg (> 0 right), height {:.3} m (lane width {} m)",
        fit.pitch_deg, fit.yaw_deg, fit.height_m, o.lane_width_m
    );
    let _ = write!(s, "{:<44}", "ego lane width (m) at");
    for d in lane_vision::calibrate::RESIDUAL_DISTANCES_M {
        let _ = write!(s, " {:>6}", format!("{d:.0} m"));
    }
    let _ = writeln!(s);
    let range = settings.width_range_m;
    let mut sets = vec![("tune", &tune)];
    if let Some(v) = &validate {
        sets.push(("validate", v));
    }
    for (label, frames) in sets {
        residual_lines(
            &format!("{label}, {}", o.camera.display()),
            &residuals(&start, frames, range),
            &mut s,
        );
        residual_lines(
            &format!("{label}, fitted"),
            &residuals(&fitted, frames, range),
            &mut s,
        );
    }
    if let Some(path) = &o.out {
        let comment = format!(
            "Fitted by `vpt calibrate` from {} ({} frames: {} .. {}{}), starting from {}:\n\
             the labels' common vanishing point ({:.1}, {:.1}) px sets the horizon (pitch {:.3} deg,\n\
             yaw {:.3} deg), a constant {} m ego lane near the car sets the height ({:.3} m); the\n\
             distance scale (a pinhole's focal length, which lane lines cannot observe) and the\n\
             mask are the starting camera's.",
            o.labels.display(),
            tune.len(),
            tune[0].name,
            tune[tune.len() - 1].name,
            o.tune
                .as_ref()
                .map(|t| format!(", --tune {t}"))
                .unwrap_or_default(),
            o.camera.display(),
            fit.vanishing_point_px.0,
            fit.vanishing_point_px.1,
            fit.pitch_deg,
            fit.yaw_deg,
            o.lane_width_m,
            fit.height_m
        );
        let ron = camera_ron(&fit, &comment);
        // What is written must load: the same check every reader makes.
        Camera::from_ron(&ron, &path.display().to_string()).map_err(|e| usage(e.to_string()))?;
        crate::outputs::write_replacing(path, ron.as_bytes()).map_err(|source| Error::Io {
            path: path.clone(),
            source,
        })?;
        let _ = writeln!(s, "wrote {}", path.display());
    }
    out.write_all(s.as_bytes()).map_err(Error::stdio)?;
    Ok(ExitCode::SUCCESS)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn sets_are_ranges_or_prefixes() {
        assert!(in_set("01320", "00000..01320"));
        assert!(!in_set("01350", "00000..01320"));
        // Open ends.
        assert!(in_set("02670", "01350..") && !in_set("01320", "01350.."));
        assert!(in_set("00000", "..01320") && !in_set("01350", "..01320"));
        assert!(in_set("clips/0313-1/8260/20.jpg", "clips/0313-1/"));
        assert!(!in_set("clips/0313-2/520/20.jpg", "clips/0313-1/"));
        // Frame or label names with their extension pick as the names do.
        assert!(in_set("00000", "00000.jpg..00600.jpg"));
        assert!(in_set("00600", "00000.jpg..00600.JPG"));
        assert!(!in_set("00630", "00000.jpg..00600.jpg"));
        assert!(in_set("00000", "00000.lines.txt.."));
        assert!(in_set(
            "clips/0313-1/60/20.jpg",
            "clips/0313-1/60/20.jpg..clips/0313-1/60/20.jpg"
        ));
        assert!(in_set("00030", "00030.png"));
        // A frame named with its extension is that frame, not a prefix.
        assert!(!in_set("a/10.jpg", "a/1.jpg") && in_set("a/1.jpg", "a/1.jpg"));
        assert!(in_set("a/10.jpg", "a/1"));
    }

    #[test]
    fn tusimple_errors_are_located() {
        let good = r#"{"raw_file": "a", "h_samples": [1, 2], "lanes": [[-2, 5]]}"#;
        let e = parse_tusimple(&format!("{good}\n{{\"raw_file\": 3"), "l.json").unwrap_err();
        assert_eq!(e.line, 2, "{e}");
        assert!(e.to_string().starts_with("l.json:2:"), "{e}");
        let e = parse_tusimple(
            r#"{"raw_file": "a", "h_samples": [1, 2], "lanes": [[5]]}"#,
            "m.json",
        )
        .unwrap_err();
        assert!(e.to_string().contains("1 columns for 2"), "{e}");
        let f = parse_tusimple(good, "g").unwrap();
        assert_eq!(f[0].lines, vec![vec![(5.0, 2.0)]]);
    }
}
