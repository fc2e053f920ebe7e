//! `Pid`: the same incremental PID on a crisp CTE, a weighted sum of EOD and EOA (the paper's
//! SE-NFC baseline). The default weights are the fuzzy stage's average slopes on `park.ron`
//! (0.5 CTE per 0.35 m and per 20 deg), so that the two differ by the fuzzification only.

use std::path::Path;

use serde::{Deserialize, Serialize};

use super::{ControlError, LateralController, Observation, Plugin};
use crate::pid::{IncrementalPid, PidConfig};

/// `Pid(...)` parameters.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct CrispPidConfig {
    /// CTE per metre of EOD.
    #[serde(default = "eod_weight")]
    pub eod_weight_per_m: f64,
    /// CTE per degree of EOA.
    #[serde(default = "eoa_weight")]
    pub eoa_weight_per_deg: f64,
    /// The PID.
    pub pid: PidConfig,
}

fn eod_weight() -> f64 {
    0.5 / 0.35
}

fn eoa_weight() -> f64 {
    0.5 / 20.0
}

/// The crisp PID controller.
#[derive(Debug, Clone)]
pub struct CrispPid {
    config: CrispPidConfig,
    pid: IncrementalPid,
    last_cte: Option<f64>,
}

impl Plugin for CrispPid {
    type Config = CrispPidConfig;

    fn from_config(c: &CrispPidConfig, _base_dir: &Path) -> Result<Self, ControlError> {
        c.pid.validate().map_err(ControlError::Config)?;
        if !(c.eod_weight_per_m.is_finite() && c.eoa_weight_per_deg.is_finite()) {
            return Err(ControlError::Config("Pid weights must be finite".into()));
        }
        Ok(Self {
            config: c.clone(),
            pid: IncrementalPid::new(c.pid),
            last_cte: None,
        })
    }
}

impl LateralController for CrispPid {
    fn name(&self) -> &'static str {
        "Pid"
    }

    fn update(&mut self, obs: &Observation<'_>, dt_s: f64) -> Result<f64, ControlError> {
        let lane = obs.lane.ok_or(ControlError::NoLane { plugin: "Pid" })?;
        let cte = self.config.eod_weight_per_m * lane.eod_m
            + self.config.eoa_weight_per_deg * lane.eoa_deg;
        self.last_cte = Some(cte);
        Ok(self.pid.update(cte, dt_s))
    }

    fn last_cte(&self) -> Option<f64> {
        self.last_cte
    }

    fn reset(&mut self) {
        self.pid.reset();
        self.last_cte = None;
    }
}
