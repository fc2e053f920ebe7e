//! The virtual park scene of the paper's section 4.1: tracks as data, a camera renderer, vehicle
//! models and the metrics of a tracking run.
//!
//! The simulator knows nothing of controllers: `controller` plugs it into its own run loop as a
//! frame source (the rendered camera, and the true pose for localization-based plugins) and a
//! command sink (the steering actuator), so the loop it runs is the loop the vehicle runs.
//!
//! Everything here is hand-written, because no crate does it: the track geometry (straights
//! and arcs with an exact nearest-point query), the renderer (a ray per sub-pixel sample
//! through the same camera model lane-vision inverts, shaded from the road model: paint, wear,
//! asphalt texture, tree shadows, night with a headlight cone and sensor noise), the bicycle
//! models and the metrics.
//!
//! Frames: world x, y with yaw counter-clockwise from x; the vehicle frame is ISO 8855 (x
//! forward, y left); a road-wheel angle > 0 turns left; a lateral offset > 0 is left of the
//! driving direction.

pub mod latency;
pub mod metrics;
pub mod render;
pub mod scenario;
pub mod track;
pub mod vehicle;

pub use metrics::{Metrics, Sample};
pub use render::{Appearance, DrawnPixels, Renderer};
pub use scenario::{Scenario, Shot, Simulation};
pub use track::Track;
pub use vehicle::{Vehicle, VehicleParams, VehicleState};

use lane_vision::span::{Problem, Seg};

/// Why a track or scenario did not load.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum SimError {
    /// A file that could not be read.
    #[error("{file}: {message}")]
    Io {
        /// The file.
        file: String,
        /// The system's message.
        message: String,
    },
    /// A RON syntax or type error.
    #[error("{file}:{line}:{column}: {message}")]
    Parse {
        /// The file.
        file: String,
        /// Line, from 1.
        line: usize,
        /// Column, from 1.
        column: usize,
        /// ron's message.
        message: String,
    },
    /// Values that make no scene.
    #[error("{file}: {message}")]
    Invalid {
        /// The file.
        file: String,
        /// What is wrong.
        message: String,
    },
    /// A value out of range, where its file has it.
    #[error(transparent)]
    Value(lane_vision::span::Located),
}

impl SimError {
    /// `problem` located in `text`, the RON it was read from (`file` names it).
    #[must_use]
    pub fn located(text: &str, file: &str, problem: &Problem) -> Self {
        Self::Value(problem.locate(text, file))
    }
}

/// `v` within `lo..=hi` (so finite), or the problem naming `name`.
fn within(name: &'static str, v: f64, lo: f64, hi: f64) -> Result<(), Problem> {
    if (lo..=hi).contains(&v) {
        Ok(())
    } else {
        Err(Problem::new(
            vec![Seg::Field(name)],
            format!("must lie in [{lo}, {hi}], got {v}"),
        ))
    }
}

/// A file's text, or [`SimError::Io`] naming it.
fn read(path: &std::path::Path) -> Result<String, SimError> {
    ron_span::input::read_text(path).map_err(|e| SimError::Io {
        file: path.display().to_string(),
        message: e.to_string(),
    })
}

/// RON text as `T`, or [`SimError::Parse`] with the file, line and column.
fn parse_ron<T: serde::de::DeserializeOwned>(text: &str, file: &str) -> Result<T, SimError> {
    ron::from_str(text).map_err(|e| SimError::Parse {
        file: file.to_string(),
        line: e.span.start.line,
        column: e.span.start.col,
        message: lane_vision::span::name_position(
            text,
            e.span.start.line,
            e.span.start.col,
            &e.code,
        ),
    })
}
