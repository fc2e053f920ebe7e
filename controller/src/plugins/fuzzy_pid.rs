//! `FuzzyPid`: the paper's method. The fuzzy engine turns EOD and EOA into CTE (Table 1), the
//! incremental PID turns CTE into the road-wheel angle. An optional curvature feed-forward
//! (atan(wheelbase x curvature), off for the paper's runs) adds the angle the line's bend needs.

use std::path::{Path, PathBuf};
use std::sync::Arc;

use fuzzy_engine::{Engine, Evaluator};
use serde::{Deserialize, Serialize};

use super::{ControlError, LateralController, Observation, Plugin};
use crate::pid::{IncrementalPid, PidConfig};

/// `FuzzyPid(...)` parameters.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct FuzzyPidConfig {
    /// The ruleset (.ron, .fll, .fis or .fcl) with inputs EOD and EOA and one output.
    pub ruleset: PathBuf,
    /// The PID.
    pub pid: PidConfig,
    /// Add atan(wheelbase x curvature) of the measured line.
    #[serde(default)]
    pub feed_forward: bool,
    /// Wheelbase for the feed-forward, metres.
    #[serde(default = "wheelbase")]
    pub wheelbase_m: f64,
}

fn wheelbase() -> f64 {
    2.0
}

/// The fuzzy-PID controller.
#[derive(Debug, Clone)]
pub struct FuzzyPid {
    evaluator: Evaluator,
    order: [usize; 2],
    pid: IncrementalPid,
    feed_forward: bool,
    wheelbase_m: f64,
    last_cte: Option<f64>,
    ruleset: Option<PathBuf>,
}

impl FuzzyPid {
    /// A controller over an already loaded engine (inputs named EOD and EOA).
    ///
    /// # Errors
    /// An engine without inputs EOD and EOA, or a bad PID configuration.
    pub fn new(
        engine: Arc<Engine>,
        pid: PidConfig,
        feed_forward: bool,
        wheelbase_m: f64,
    ) -> Result<Self, ControlError> {
        pid.validate().map_err(ControlError::Config)?;
        let find = |n: &str| {
            engine.input_index(n).ok_or_else(|| {
                ControlError::Config(format!("the ruleset {} has no input {n}", engine.name()))
            })
        };
        let order = [find("EOD")?, find("EOA")?];
        if engine.inputs().len() != 2 {
            return Err(ControlError::Config(format!(
                "the ruleset {} must have exactly the inputs EOD and EOA",
                engine.name()
            )));
        }
        Ok(Self {
            evaluator: Evaluator::new(engine),
            order,
            pid: IncrementalPid::new(pid),
            feed_forward,
            wheelbase_m,
            last_cte: None,
            ruleset: None,
        })
    }

    /// Replaces the ruleset between frames (hot reload), keeping the PID's state.
    ///
    /// # Errors
    /// A ruleset without inputs EOD and EOA; the old one then stays.
    pub fn replace_engine(&mut self, engine: Arc<Engine>) -> Result<(), ControlError> {
        let next = Self::new(
            engine,
            *self.pid.config(),
            self.feed_forward,
            self.wheelbase_m,
        )?;
        self.evaluator = next.evaluator;
        self.order = next.order;
        Ok(())
    }
}

impl Plugin for FuzzyPid {
    type Config = FuzzyPidConfig;

    fn from_config(c: &FuzzyPidConfig, base_dir: &Path) -> Result<Self, ControlError> {
        let path = if c.ruleset.is_absolute() {
            c.ruleset.clone()
        } else {
            base_dir.join(&c.ruleset)
        };
        let loaded = fuzzy_engine::load_path(&path)?;
        let mut plugin = Self::new(loaded.engine, c.pid, c.feed_forward, c.wheelbase_m)?;
        plugin.ruleset = Some(path);
        Ok(plugin)
    }
}

impl LateralController for FuzzyPid {
    fn name(&self) -> &'static str {
        "FuzzyPid"
    }

    fn update(&mut self, obs: &Observation<'_>, dt_s: f64) -> Result<f64, ControlError> {
        let lane = obs
            .lane
            .ok_or(ControlError::NoLane { plugin: "FuzzyPid" })?;
        let mut inputs = [0.0; 2];
        inputs[self.order[0]] = lane.eod_m;
        inputs[self.order[1]] = lane.eoa_deg;
        let cte = self.evaluator.evaluate(&inputs)?[0];
        self.last_cte = Some(cte);
        let mut deg = self.pid.update(cte, dt_s);
        if self.feed_forward {
            // A line bending right (curvature > 0) needs a right (negative) angle.
            deg -= (self.wheelbase_m * lane.curvature_per_m)
                .atan()
                .to_degrees();
        }
        Ok(deg)
    }

    fn last_cte(&self) -> Option<f64> {
        self.last_cte
    }

    fn reset(&mut self) {
        self.pid.reset();
        self.last_cte = None;
    }

    fn ruleset_path(&self) -> Option<&Path> {
        self.ruleset.as_deref()
    }

    fn replace_ruleset(&mut self, engine: Arc<Engine>) -> Result<(), ControlError> {
        self.replace_engine(engine)
    }
}
