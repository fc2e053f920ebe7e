//! The camera a folder of frames was taken with: `camera.ron` beside the frames.
//!
//! A frame is only measurable through the camera it was taken with: the same 320x240 image
//! through another camera's description gives another EOD (the park and shuttle cameras differ
//! by 1 m there) without any error. So `vpt synth` and `vpt run --record` write the camera
//! description they used into the folder, and `vpt frame`, `vpt frames` and `vpt run --frames`
//! use it when no camera is given, and refuse a given camera that differs from it.

use std::path::{Path, PathBuf};

use lane_vision::camera::CameraConfig;
use lane_vision::Camera;

/// The sidecar's file name.
pub const FILE: &str = "camera.ron";

/// Writes `camera_ron` (a camera description's text) as `dir`'s sidecar.
///
/// # Errors
/// A folder that cannot be written.
pub fn write(dir: &Path, camera_ron: &str) -> Result<(), String> {
    let path = dir.join(FILE);
    let text = format!(
        "// The camera these frames were taken with, written by vpt {}: `vpt frame`, `vpt frames`\n\
         // and `vpt run --frames` measure them through it.\n{camera_ron}",
        env!("CARGO_PKG_VERSION")
    );
    std::fs::write(&path, text).map_err(|e| format!("{}: {e}", path.display()))
}

/// The sidecar of `dir`, when it has one: its path and camera.
///
/// # Errors
/// A sidecar that does not read or is not a valid camera (located).
pub fn read(dir: &Path) -> Result<Option<(PathBuf, Camera)>, String> {
    let path = dir.join(FILE);
    if !path.exists() {
        return Ok(None);
    }
    // A folder (or anything else) by that name is not "no camera": falling back to the
    // default camera would read the frames through the wrong one without a word.
    if !path.is_file() {
        return Err(format!(
            "{}: not a file (the folder's camera description is a RON file)",
            path.display()
        ));
    }
    let text = ron_span::input::read_text(&path).map_err(|e| format!("{}: {e}", path.display()))?;
    let camera = Camera::from_ron(&text, &path.display().to_string()).map_err(|e| e.to_string())?;
    Ok(Some((path, camera)))
}

fn config(c: &Camera) -> CameraConfig {
    match c {
        Camera::Mounted { config, .. } => CameraConfig::Mounted(config.clone()),
        Camera::Homography { config, .. } => CameraConfig::Homography(config.clone()),
    }
}

/// The lines in which two camera descriptions differ, `a` against `b`, as RON.
fn differences(a: &Camera, b: &Camera) -> String {
    let pretty = |c: &Camera| {
        ron::ser::to_string_pretty(&config(c), ron::ser::PrettyConfig::default())
            .unwrap_or_default()
    };
    let (ta, tb) = (pretty(a), pretty(b));
    let (la, lb): (Vec<&str>, Vec<&str>) = (ta.lines().collect(), tb.lines().collect());
    if la.len() != lb.len() || la.first() != lb.first() {
        return "another kind of camera".into();
    }
    la.iter()
        .zip(&lb)
        .filter(|(x, y)| x != y)
        .map(|(x, y)| {
            let (x, y) = (
                x.trim().trim_end_matches(','),
                y.trim().trim_end_matches(','),
            );
            let value = y.split_once(':').map_or(y, |(_, v)| v.trim());
            // As a camera file writes it: RON's newtype extension, which the files are read
            // with, takes an option's pair without its own parentheses.
            let file_form = |s: &str| {
                if s.contains("Some((") {
                    s.replacen("Some((", "Some(", 1).replacen("))", ")", 1)
                } else {
                    s.to_string()
                }
            };
            format!("{} against {}", file_form(x), file_form(value))
        })
        .collect::<Vec<_>>()
        .join("; ")
}

/// Checks that `camera` (named `name`) is the one `dir`'s frames were taken with, when the
/// folder says.
///
/// # Errors
/// The folder's sidecar describes another camera: the message names both and the differences.
pub fn check(dir: &Path, camera: &Camera, name: &str) -> Result<(), String> {
    match read(dir)? {
        Some((path, theirs)) if theirs != *camera => Err(format!(
            "{}: these frames were taken with another camera than {name} (theirs has {}); \
             measure them through their own camera (leave the camera out) or re-take them",
            path.display(),
            differences(&theirs, camera)
        )),
        _ => Ok(()),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The shipped CULane camera, its vanishing point at `u`.
    fn culane(u: f64) -> Camera {
        let text = std::fs::read_to_string(concat!(
            env!("CARGO_MANIFEST_DIR"),
            "/../lane-vision/cameras/culane.ron"
        ))
        .expect("culane.ron");
        let text = text.replace("Some(743.1, 305.3)", &format!("Some({u:.1}, 305.3)"));
        Camera::from_ron(&text, "culane.ron").expect("camera")
    }

    #[test]
    fn a_differing_vanishing_point_is_written_as_a_camera_file_reads_it() {
        let d = differences(&culane(740.0), &culane(743.1));
        assert_eq!(
            d,
            "vanishing_point_px: Some(740.0, 305.3) against Some(743.1, 305.3)"
        );
        // The form said is the form a camera file takes.
        let text = std::fs::read_to_string(concat!(
            env!("CARGO_MANIFEST_DIR"),
            "/../lane-vision/cameras/culane.ron"
        ))
        .expect("culane.ron");
        assert!(text.contains("vanishing_point_px: Some(743.1, 305.3),"));
    }
}
