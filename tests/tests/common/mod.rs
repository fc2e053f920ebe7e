//! Setup shared by the closed-loop tests: the workspace root, and a 90 deg turn (SET-V's 5 m
//! one, or the park loop's 8 m) written as a track file that a scenario can name.

use std::path::{Path, PathBuf};

use park_sim::track::{Element, TrackConfig};

/// The workspace root (the configs, scenarios and cameras are read from there).
pub fn root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("..")
}

/// SET-V's 5 m turn (90 deg) after `straight_m` of straight and before 14 m more, written as
/// `turn.ron` in a new folder of the temporary directory named after `name` and this process;
/// returns the folder (for the caller to remove) and the file.
pub fn turn_track(name: &str, straight_m: f64) -> (PathBuf, PathBuf) {
    left_turn_track(name, straight_m, 5.0)
}

/// A left turn of 90 deg and `radius_m` after `straight_m` of straight and before 14 m more,
/// written as [`turn_track`] writes it.
pub fn left_turn_track(name: &str, straight_m: f64, radius_m: f64) -> (PathBuf, PathBuf) {
    let dir = std::env::temp_dir().join(format!("{name}-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let track = TrackConfig::open(
        &format!("{radius_m} m turn, short"),
        vec![
            Element::Straight {
                length_m: straight_m,
            },
            Element::Arc {
                radius_m,
                angle_deg: 90.0,
            },
            Element::Straight { length_m: 14.0 },
        ],
    );
    let file = dir.join("turn.ron");
    std::fs::write(
        &file,
        ron::ser::to_string_pretty(&track, ron::ser::PrettyConfig::default()).unwrap(),
    )
    .unwrap();
    (dir, file)
}
