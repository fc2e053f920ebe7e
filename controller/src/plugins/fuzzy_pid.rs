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

/// The output the PID acts on.
const OUTPUT: &str = "CTE";

/// What a ruleset needs to steer the vehicle, beyond loading: the inputs EOD and EOA and the one
/// output CTE, and coverage: every input point in the universe fires some rule, unless the
/// output has a default (a gap without one is an error on every frame it is reached).
///
/// # Errors
/// The first requirement that fails, in words, with the file.
pub fn vehicle_check(loaded: &fuzzy_engine::Loaded) -> Result<(), String> {
    let file = loaded.file.display();
    input_order(&loaded.engine).map_err(|e| format!("{file}: {e}"))?;
    if loaded.engine.outputs()[0].default.is_some() {
        return Ok(());
    }
    let options = fuzzy_engine::analysis::Options {
        grid: 41,
        ..fuzzy_engine::analysis::Options::default()
    };
    let analysis = fuzzy_engine::analysis::Analysis::of(loaded, options)
        .map_err(|e| format!("{file}: {e}"))?;
    let c = &analysis.coverage;
    if c.worst_strength > 0.0 {
        return Ok(());
    }
    let at: Vec<String> = c.worst_point.iter().map(|x| format!("{x}")).collect();
    Err(format!(
        "{file}: no rule fires at ({}) and {OUTPUT} has no default: the vehicle needs every input \
         point covered ({})",
        at.join(", "),
        c.method
    ))
}

/// The evaluation slots of EOD and EOA, once the engine is checked to have exactly those
/// inputs and the one output CTE.
fn input_order(engine: &Engine) -> Result<[usize; 2], ControlError> {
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
    // The PID steers from the first output: with another output first, or several, the
    // car would silently steer from the wrong number.
    let outputs: Vec<&str> = engine
        .outputs()
        .iter()
        .map(|o| o.var.name.as_str())
        .collect();
    if outputs != [OUTPUT] {
        return Err(ControlError::Config(format!(
            "the ruleset {} must have exactly one output, {OUTPUT} (it has: {})",
            engine.name(),
            outputs.join(", ")
        )));
    }
    Ok(order)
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
    /// A controller over an already loaded engine (inputs EOD and EOA, the one output CTE);
    /// coverage is not checked here ([`vehicle_check`] does it on a loaded ruleset).
    ///
    /// # Errors
    /// An engine without exactly those inputs and output, or a bad PID configuration.
    pub fn new(
        engine: Arc<Engine>,
        pid: PidConfig,
        feed_forward: bool,
        wheelbase_m: f64,
    ) -> Result<Self, ControlError> {
        pid.validate().map_err(ControlError::Config)?;
        let order = input_order(&engine)?;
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
        vehicle_check(&loaded).map_err(ControlError::Config)?;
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

    fn ruleset_check(&self) -> crate::run::RulesetCheck {
        vehicle_check
    }

    fn replace_ruleset(&mut self, engine: Arc<Engine>) -> Result<(), ControlError> {
        self.replace_engine(engine)
    }
}
