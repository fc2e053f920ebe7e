//! `Stanley` (Thrun et al. 2006): the heading error plus atan(k e / (v + v_soft)) of the front
//! axle's cross-track error e to the nearest path point. Needs the pose and the reference path.

use std::f64::consts::PI;
use std::path::Path;

use serde::{Deserialize, Serialize};

use super::{ControlError, LateralController, Observation, Plugin};

/// `Stanley(...)` parameters.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct StanleyConfig {
    /// Cross-track gain, 1/s.
    pub k: f64,
    /// Speed added to the denominator so that the law stays finite when stopped, m/s.
    #[serde(default = "soft")]
    pub softening_mps: f64,
    /// Wheelbase (rear axle to front axle), metres.
    #[serde(default = "wheelbase")]
    pub wheelbase_m: f64,
}

fn soft() -> f64 {
    1.0
}

fn wheelbase() -> f64 {
    2.0
}

/// The Stanley controller.
#[derive(Debug, Clone)]
pub struct Stanley {
    config: StanleyConfig,
}

fn wrap(a: f64) -> f64 {
    (a + PI).rem_euclid(2.0 * PI) - PI
}

impl Plugin for Stanley {
    type Config = StanleyConfig;

    fn from_config(c: &StanleyConfig, _base_dir: &Path) -> Result<Self, ControlError> {
        if !(c.k > 0.0 && c.softening_mps > 0.0 && c.wheelbase_m > 0.0) {
            return Err(ControlError::Config(format!(
                "Stanley needs positive k, softening and wheelbase, got {c:?}"
            )));
        }
        Ok(Self { config: c.clone() })
    }
}

impl LateralController for Stanley {
    fn name(&self) -> &'static str {
        "Stanley"
    }

    fn needs_lane(&self) -> bool {
        false
    }

    fn update(&mut self, obs: &Observation<'_>, _dt_s: f64) -> Result<f64, ControlError> {
        let (Some(pose), Some(path)) = (obs.pose, obs.path) else {
            return Err(ControlError::NoPose { plugin: "Stanley" });
        };
        let (fx, fy) = (
            pose.x_m + self.config.wheelbase_m * pose.yaw_rad.cos(),
            pose.y_m + self.config.wheelbase_m * pose.yaw_rad.sin(),
        );
        let p = path.nearest(fx, fy);
        let heading_error = wrap(p.heading_rad - pose.yaw_rad);
        // > 0 when the path lies left of the front axle: steer left.
        let e = (p.x_m - fx) * -p.heading_rad.sin() + (p.y_m - fy) * p.heading_rad.cos();
        let delta = heading_error
            + (self.config.k * e).atan2(obs.speed_mps.abs() + self.config.softening_mps);
        Ok(delta.to_degrees())
    }
}
