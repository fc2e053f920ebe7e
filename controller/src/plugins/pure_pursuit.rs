//! `PurePursuit` (Coulter 1992): steer the rear axle onto the circle through the path point one
//! look-ahead distance ahead, on the kinematic bicycle model: delta = atan(2 L sin(alpha) / ld).
//! Needs the pose and the reference path (the paper's SET-PP baseline, at 20 Hz).

use std::path::Path;

use serde::{Deserialize, Serialize};

use super::{ControlError, LateralController, Observation, Plugin};

/// How far ahead pure pursuit aims.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub enum Lookahead {
    /// A fixed distance, metres.
    Fixed(f64),
    /// `gain_s x speed`, limited to `[min_m, max_m]`.
    Speed {
        /// Seconds of travel.
        gain_s: f64,
        /// Shortest look-ahead, metres.
        min_m: f64,
        /// Longest look-ahead, metres.
        max_m: f64,
    },
}

/// `PurePursuit(...)` parameters.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PurePursuitConfig {
    /// Look-ahead distance.
    pub lookahead: Lookahead,
    /// Wheelbase, metres.
    #[serde(default = "wheelbase")]
    pub wheelbase_m: f64,
}

fn wheelbase() -> f64 {
    2.0
}

/// The pure pursuit controller.
#[derive(Debug, Clone)]
pub struct PurePursuit {
    config: PurePursuitConfig,
}

impl PurePursuit {
    /// The look-ahead at `speed_mps`, metres.
    #[must_use]
    pub fn lookahead_m(&self, speed_mps: f64) -> f64 {
        match self.config.lookahead {
            Lookahead::Fixed(d) => d,
            Lookahead::Speed {
                gain_s,
                min_m,
                max_m,
            } => (gain_s * speed_mps.abs()).clamp(min_m, max_m),
        }
    }
}

impl Plugin for PurePursuit {
    type Config = PurePursuitConfig;

    fn from_config(c: &PurePursuitConfig, _base_dir: &Path) -> Result<Self, ControlError> {
        let ok = match c.lookahead {
            Lookahead::Fixed(d) => d > 0.0,
            Lookahead::Speed {
                gain_s,
                min_m,
                max_m,
            } => gain_s > 0.0 && min_m > 0.0 && max_m >= min_m,
        };
        if !ok || c.wheelbase_m.is_nan() || c.wheelbase_m <= 0.0 {
            return Err(ControlError::Config(format!(
                "PurePursuit needs a positive look-ahead and wheelbase, got {c:?}"
            )));
        }
        Ok(Self { config: c.clone() })
    }
}

impl LateralController for PurePursuit {
    fn name(&self) -> &'static str {
        "PurePursuit"
    }

    fn needs_lane(&self) -> bool {
        false
    }

    fn update(&mut self, obs: &Observation<'_>, _dt_s: f64) -> Result<f64, ControlError> {
        let (Some(pose), Some(path)) = (obs.pose, obs.path) else {
            return Err(ControlError::NoPose {
                plugin: "PurePursuit",
            });
        };
        let ld = self.lookahead_m(obs.speed_mps);
        let near = path.nearest(pose.x_m, pose.y_m);
        // The goal is ld along the path from the nearest point: on a path the vehicle is close
        // to, that is about ld from the rear axle.
        let (gx, gy) = path.ahead(near, ld);
        let alpha = (gy - pose.y_m).atan2(gx - pose.x_m) - pose.yaw_rad;
        let dist = (gx - pose.x_m).hypot(gy - pose.y_m).max(1e-6);
        Ok((2.0 * self.config.wheelbase_m * alpha.sin() / dist)
            .atan()
            .to_degrees())
    }
}
