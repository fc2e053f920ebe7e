//! lane-vision: the park shuttle's per-frame lane pipeline (paper sections 3.1 and 3.2), from a
//! camera image to the error of distance (EOD) and the error of angle (EOA) of the tracked line.
//!
//! Stages, each usable on its own: [`camera`] (eqs 3-1..3-4 and homographies), [`ipm`] (the
//! bird's-eye remap), [`color`] (LAB B, HSV V, HLS L as OpenCV scales them), [`clahe`]
//! (OpenCV's CLAHE, hand-written: imageproc has global equalisation only), [`track`] (votes,
//! sliding windows with Kalman filters, the fit); [`LanePipeline`] runs them all with reused
//! buffers, and with [`LanePipeline::set_parallel`] the warp, the channels and CLAHE on
//! rayon's pool (the same bytes on any number of threads). The warp, the channels and CLAHE
//! are written for speed and tested byte for byte against straightforward versions kept in
//! their modules' tests; [`isa`] runs those loops compiled for x86-64-v3 (AVX2) where the CPU
//! has it, chosen at run time, the same bytes. [`online`] (hand-written) estimates the camera's pitch from the lines found over a
//! sequence and corrects the pipeline's camera, when its settings ask for it. [`crossing`]
//! (hand-written) finds a zebra crossing at which the ego lines end, so that they are not drawn
//! past it.
//!
//! Signs (design.md): EOD > 0 when the tracked line's far point lies right of the image centre,
//! EOA > 0 when the line turns right there; curvature > 0 when it bends right.

#![deny(missing_docs)]
#![cfg_attr(not(test), warn(clippy::unwrap_used, clippy::expect_used))]

pub mod calibrate;
pub mod camera;
pub mod clahe;
pub mod color;
pub mod crossing;
pub mod image;
pub mod ipm;
pub mod isa;
pub mod online;
pub mod pipeline;
/// Source positions of RON values (the workspace's `ron-span` crate).
pub use ron_span as span;
pub mod synthetic;
pub mod track;

pub use camera::Camera;
pub use pipeline::{FrameResult, LanePipeline, PipelineConfig};
pub use span::{Problem, Seg};

use serde::{Deserialize, Serialize};

/// What one frame says about the tracked line, in ground units. Never NaN.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct LaneMeasurement {
    /// Error of distance: lateral offset of the line's far point from the image centre line,
    /// metres, > 0 to the right.
    pub eod_m: f64,
    /// Error of angle: the line's tangent angle at the far point, degrees, > 0 turning right.
    pub eoa_deg: f64,
    /// Curvature of the fitted line at the far point, 1/m, > 0 bending right.
    pub curvature_per_m: f64,
    /// Sliding windows that saw the line in this frame.
    pub windows_seen: u32,
    /// Sliding windows in all.
    pub windows_total: u32,
    /// RMS residual of the fit, metres.
    pub residual_m: f64,
    /// Too few windows saw the line: the values are the filters' prediction, not a measurement.
    pub lost: bool,
    /// Index (in the pipeline's `lines`) of the line that gave the values: the tracked one,
    /// or, when it was seen in too few windows, the best-seen other line through its offset.
    #[serde(default)]
    pub line: u32,
    /// How much evidence the values rest on, 0..=1: the share of the sliding windows that saw
    /// the line and agree with its fit (the consensus's support where the pipeline uses one).
    /// 0 when `lost`; 1 when every window agrees. A controller may hold or slow down below a
    /// threshold of its own. A record written before the field existed reads as 0 (no evidence
    /// recorded).
    #[serde(default)]
    pub confidence: f64,
}

impl LaneMeasurement {
    /// A confident measurement of a line at `eod_m` and `eoa_deg` (for tests and the
    /// simulator's ideal perception).
    #[must_use]
    pub fn ideal(eod_m: f64, eoa_deg: f64, curvature_per_m: f64) -> Self {
        Self {
            eod_m,
            eoa_deg,
            curvature_per_m,
            windows_seen: 12,
            windows_total: 12,
            residual_m: 0.0,
            lost: false,
            line: 0,
            confidence: 1.0,
        }
    }
}
