//! Lateral controllers as plugins behind one trait, chosen by name in RON.
//!
//! A plugin is one file: a type implementing [`LateralController`] and [`Plugin`] (its typed
//! configuration and a fallible constructor), and one line in the `registry!` macro below, which
//! makes both the RON variant and the constructor. The README shows a new plugin end to end.
//!
//! Frames: the vehicle frame is ISO 8855 (x forward, y left, z up); poses and paths are in a
//! world frame with the same handedness, yaw counter-clockwise from x. A steering angle > 0 turns
//! left.

pub mod fuzzy_pid;
pub mod pid;
pub mod pure_pursuit;
pub mod stanley;

use std::path::Path;

use lane_vision::LaneMeasurement;
use serde::de::DeserializeOwned;
use serde::{Deserialize, Serialize};

/// Why a controller produced no command.
#[derive(Debug, thiserror::Error)]
pub enum ControlError {
    /// The plugin needs a lane measurement and got none.
    #[error("{plugin} needs a lane measurement")]
    NoLane {
        /// Plugin name.
        plugin: &'static str,
    },
    /// The plugin needs the vehicle's pose and a reference path.
    #[error("{plugin} needs the vehicle's pose and the reference path")]
    NoPose {
        /// Plugin name.
        plugin: &'static str,
    },
    /// The fuzzy stage failed.
    #[error(transparent)]
    Eval(#[from] fuzzy_engine::EvalError),
    /// A configuration that cannot make a controller.
    #[error("{0}")]
    Config(String),
    /// The ruleset did not load.
    #[error(transparent)]
    Load(#[from] fuzzy_engine::LoadError),
}

/// The rear axle's position and heading in the world frame.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Pose {
    /// East-like coordinate, metres.
    pub x_m: f64,
    /// North-like coordinate, metres.
    pub y_m: f64,
    /// Heading, radians, counter-clockwise from x.
    pub yaw_rad: f64,
}

/// A reference path as a polyline of world points, metres.
#[derive(Debug, Clone, PartialEq)]
pub struct ReferencePath {
    points: Vec<(f64, f64)>,
}

/// The nearest point of a path.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PathPoint {
    /// Segment index.
    pub segment: usize,
    /// The point.
    pub x_m: f64,
    /// The point.
    pub y_m: f64,
    /// The path's heading there, radians.
    pub heading_rad: f64,
}

impl ReferencePath {
    /// A path through `points` (at least two, consecutive points distinct).
    ///
    /// # Errors
    /// Fewer than two points, or a repeated point.
    pub fn new(points: Vec<(f64, f64)>) -> Result<Self, ControlError> {
        if points.len() < 2 {
            return Err(ControlError::Config(
                "a reference path needs at least two points".into(),
            ));
        }
        if points.windows(2).any(|w| w[0] == w[1])
            || points.iter().any(|p| !(p.0.is_finite() && p.1.is_finite()))
        {
            return Err(ControlError::Config(
                "a reference path needs distinct, finite consecutive points".into(),
            ));
        }
        Ok(Self { points })
    }

    /// The points.
    #[must_use]
    pub fn points(&self) -> &[(f64, f64)] {
        &self.points
    }

    /// The path point nearest to `(x, y)`.
    #[must_use]
    pub fn nearest(&self, x: f64, y: f64) -> PathPoint {
        let mut best = (
            f64::INFINITY,
            PathPoint {
                segment: 0,
                x_m: self.points[0].0,
                y_m: self.points[0].1,
                heading_rad: 0.0,
            },
        );
        for (k, w) in self.points.windows(2).enumerate() {
            let ((ax, ay), (bx, by)) = (w[0], w[1]);
            let (dx, dy) = (bx - ax, by - ay);
            let t = (((x - ax) * dx + (y - ay) * dy) / (dx * dx + dy * dy)).clamp(0.0, 1.0);
            let (px, py) = (ax + t * dx, ay + t * dy);
            let d = (px - x).hypot(py - y);
            if d < best.0 {
                best = (
                    d,
                    PathPoint {
                        segment: k,
                        x_m: px,
                        y_m: py,
                        heading_rad: dy.atan2(dx),
                    },
                );
            }
        }
        best.1
    }

    /// The point `distance_m` along the path after `from` (the last point when the path ends).
    #[must_use]
    pub fn ahead(&self, from: PathPoint, distance_m: f64) -> (f64, f64) {
        let mut left = distance_m;
        let mut at = (from.x_m, from.y_m);
        for &next in &self.points[from.segment + 1..] {
            let d = (next.0 - at.0).hypot(next.1 - at.1);
            if d >= left {
                let t = left / d;
                return (at.0 + t * (next.0 - at.0), at.1 + t * (next.1 - at.1));
            }
            left -= d;
            at = next;
        }
        at
    }
}

/// What a controller sees each control period.
#[derive(Debug, Clone, Copy, Default)]
pub struct Observation<'a> {
    /// The lane measurement of this frame (vision-based plugins).
    pub lane: Option<&'a LaneMeasurement>,
    /// The rear axle's pose (localization-based plugins).
    pub pose: Option<Pose>,
    /// Vehicle speed, metres per second.
    pub speed_mps: f64,
    /// The reference path (localization-based plugins).
    pub path: Option<&'a ReferencePath>,
}

/// A lateral controller: one road-wheel angle request per control period.
pub trait LateralController: Send {
    /// The plugin's name, as in RON.
    fn name(&self) -> &'static str;

    /// The road-wheel angle request, degrees, > 0 left, for this period of `dt_s` seconds.
    ///
    /// # Errors
    /// A missing input the plugin needs, or a failed fuzzy evaluation.
    fn update(&mut self, observation: &Observation<'_>, dt_s: f64) -> Result<f64, ControlError>;

    /// The combined error the plugin acted on in the last update, when it has one (for logs).
    fn last_cte(&self) -> Option<f64> {
        None
    }

    /// Whether the plugin steers from the lane measurement (vision-based); a plugin that
    /// answers `false` is given the pose and path from localization instead, lane or not.
    fn needs_lane(&self) -> bool {
        true
    }

    /// Forgets all state (after a stop, or a lost lane).
    fn reset(&mut self) {}

    /// The ruleset file the plugin reads, for hot reload (`None` when it has none).
    fn ruleset_path(&self) -> Option<&Path> {
        None
    }

    /// What a reloaded ruleset must pass before [`LateralController::replace_ruleset`] sees it
    /// (run off the control path by the watcher); the default accepts any that loads.
    fn ruleset_check(&self) -> crate::run::RulesetCheck {
        |_| Ok(())
    }

    /// Replaces the ruleset between frames (hot reload); the default refuses.
    ///
    /// # Errors
    /// A plugin without a ruleset, or a ruleset it cannot use (the old one then stays).
    fn replace_ruleset(
        &mut self,
        engine: std::sync::Arc<fuzzy_engine::Engine>,
    ) -> Result<(), ControlError> {
        let _ = engine;
        Err(ControlError::Config(format!(
            "{} has no ruleset to replace",
            self.name()
        )))
    }
}

/// A plugin's construction from its typed configuration.
pub trait Plugin: LateralController + Sized + 'static {
    /// The configuration, written in RON as the variant's contents.
    type Config: Serialize + DeserializeOwned + std::fmt::Debug + Clone + PartialEq;

    /// Builds the controller; relative paths resolve against `base_dir` (the configuration
    /// file's folder).
    ///
    /// # Errors
    /// A configuration that cannot make a controller, named.
    fn from_config(config: &Self::Config, base_dir: &Path) -> Result<Self, ControlError>;
}

/// One line per plugin: `Variant => module::Type`.
macro_rules! registry {
    ($($variant:ident => $module:ident :: $plugin:ident),* $(,)?) => {
        /// A lateral controller chosen by name, with its parameters, as written in RON.
        #[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
        pub enum ControllerConfig {
            $(
                #[doc = concat!("The `", stringify!($module), "` plugin.")]
                $variant(<$module::$plugin as Plugin>::Config),
            )*
        }

        /// Builds the controller a configuration names.
        ///
        /// # Errors
        /// The plugin's own configuration errors.
        pub fn build(config: &ControllerConfig, base_dir: &Path) -> Result<Box<dyn LateralController>, ControlError> {
            match config {
                $(ControllerConfig::$variant(c) => Ok(Box::new($module::$plugin::from_config(c, base_dir)?)),)*
            }
        }

        /// The names of the registered plugins, as RON writes them.
        pub const PLUGINS: &[&str] = &[$(stringify!($variant)),*];
    };
}

registry! {
    FuzzyPid => fuzzy_pid::FuzzyPid,
    Pid => pid::CrispPid,
    PurePursuit => pure_pursuit::PurePursuit,
    Stanley => stanley::Stanley,
}

impl ControllerConfig {
    /// Reads a controller configuration from RON text; `file` names it in messages.
    ///
    /// # Errors
    /// ron's message with the position (an unknown plugin name is listed with the known ones).
    pub fn from_ron(text: &str, file: &str) -> Result<Self, ControlError> {
        fuzzy_engine::ron_options().from_str(text).map_err(|e| {
            let (line, column) = (e.span.start.line, e.span.start.col);
            ControlError::Config(format!(
                "{file}:{line}:{column}: {} (plugins: {})",
                fuzzy_engine::span::name_position(text, line, column, &e.code),
                PLUGINS.join(", ")
            ))
        })
    }
}
