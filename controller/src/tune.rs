//! `vpt tune`: a controller's parameters (PID gains, pure pursuit's look-ahead, the fuzzy
//! stage's membership peaks) optimised by CMA-ES against training scenarios of the virtual park,
//! then evaluated on validation scenarios it never saw: MATLAB's `tunefis` workflow with the
//! held-out check `tunefis` does not make.
//!
//! A tuning is a sequence of stages, each a list of independent simulated runs (the start point
//! on every scenario, then each CMA-ES generation's candidates on the training scenarios, then
//! the best point on the validation ones). [`drive`] replays the optimiser from its seed over the
//! runs already done and names the next stage's missing runs; whoever runs them (this process's
//! threads, or shards on other machines, see [`crate::shard`]) gives the same results, so the
//! optimiser sees the same costs in the same order: the same seed gives the same tuned point
//! with any number of threads or shards.
//!
//! Membership peaks are tuned by halves: a variable whose terms are a symmetric partition
//! (neighbouring triangles meeting at each other's peaks, trapezoid shoulders or whole triangles
//! at the ends, odd about zero, as `rulesets/park.ron`'s are) is written by the positive
//! distances between neighbouring peaks; the negative half is its mirror. Order and odd
//! symmetry therefore hold by construction; monotonicity and coverage are what `vpt rules check
//! --strict` tests, and a candidate that fails the ruleset's promises is refused without a run.

use std::cell::RefCell;
use std::collections::HashMap;
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicU64, Ordering};

use fuzzy_engine::span::{Problem, Seg};
use fuzzy_engine::{MembershipFunction, System, Term};
use park_sim::Scenario;
use serde::{Deserialize, Serialize};

use crate::plugins::pure_pursuit::Lookahead;
use crate::plugins::ControllerConfig;
use crate::sim;

/// A closed range of one parameter.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Bounds {
    /// Smallest value.
    pub min: f64,
    /// Largest value.
    pub max: f64,
}

/// The membership peaks of one variable, tuned by the distances between neighbouring peaks of
/// its positive half (from the zero term outwards).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PeaksSpec {
    /// The input or output variable (`EOD`, `CTE`).
    pub variable: String,
    /// Bounds of each step, in the variable's unit, one per term of the positive half.
    pub steps: Vec<Bounds>,
}

/// What may be tuned.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub enum Parameter {
    /// The PID's proportional gain.
    Kp(Bounds),
    /// The PID's integral gain.
    Ki(Bounds),
    /// The PID's derivative gain.
    Kd(Bounds),
    /// Pure pursuit's fixed look-ahead, metres.
    Lookahead(Bounds),
    /// The membership peaks of a variable of the controller's ruleset.
    Peaks(PeaksSpec),
}

/// One scenario to train or validate on.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct CaseSpec {
    /// The park-sim scenario.
    pub scenario: PathBuf,
    /// Another controller to run it with (its ruleset is replaced by the tuned one when it is
    /// the same file; its gains stay); the tuned controller when absent.
    #[serde(default)]
    pub controller: Option<PathBuf>,
    /// Its share of the cost.
    #[serde(default = "one")]
    pub weight: f64,
}

fn one() -> f64 {
    1.0
}

/// The cost of one run, a weighted sum; a candidate's cost is the weighted mean over the
/// training scenarios.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct CostWeights {
    /// Per metre of the midpoint's largest cross-track error.
    #[serde(default)]
    pub max_mid: f64,
    /// Per metre of the midpoint's RMS cross-track error.
    #[serde(default)]
    pub rms_mid: f64,
    /// Added when the vehicle left the road or the loop stopped it.
    #[serde(default)]
    pub left_road: f64,
    /// Per degree of the RMS frame-to-frame change of the steering command (its fluctuation).
    #[serde(default)]
    pub steer_change_rms: f64,
    /// Per metre of the front axle's largest cross-track error.
    #[serde(default)]
    pub max_front: f64,
    /// Per metre of the rear axle's largest cross-track error: the midpoint's figure alone
    /// lets a tuning trade it for a rear axle that cuts a tight turn (its wheels on the kerb).
    #[serde(default)]
    pub max_rear: f64,
}

/// The optimiser and its budget.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub enum Optimiser {
    /// CMA-ES (the `cmaes` crate) over the parameters scaled to [0, 1] by their bounds.
    Cmaes {
        /// Candidates per generation (at least 4).
        population: usize,
        /// Initial step size, as a fraction of each parameter's range (0, 1].
        sigma: f64,
        /// Generations at most.
        generations: usize,
    },
}

/// A tuning file, as `controller/experiments/tune-*.ron` write it; paths relative to it.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TuneFile {
    /// The vehicle configuration (camera, pipeline, steering, CAN frame, loop).
    pub vehicle: PathBuf,
    /// The controller tuned (a `ControllerConfig` RON file).
    pub controller: PathBuf,
    /// What is tuned, within which bounds.
    pub parameters: Vec<Parameter>,
    /// The scenarios the cost is measured on.
    pub training: Vec<CaseSpec>,
    /// Scenarios never used by the optimiser, run at the start and the best point.
    #[serde(default)]
    pub validation: Vec<CaseSpec>,
    /// The cost of a run.
    pub cost: CostWeights,
    /// The optimiser.
    pub optimiser: Optimiser,
    /// The optimiser's seed.
    pub seed: u64,
}

/// The cost of a run that could not be made or measured (a refused ruleset, a non-finite
/// figure): more than any run that stays on the road costs with sensible weights.
pub const REFUSED_COST: f64 = 1e3;

/// A figure that could not be measured (JSON has no NaN).
pub const UNMEASURED: f64 = 1e9;

/// Cost per squared unit of scaled distance outside the bounds (CMA-ES samples there; the
/// point is evaluated at the nearest point inside, plus this).
const OUTSIDE_COST: f64 = 1e2;

/// Where a tuned value goes.
#[derive(Debug, Clone, PartialEq)]
enum Target {
    Kp,
    Ki,
    Kd,
    Lookahead,
    /// Step `k` (from 0, outwards) of a variable's positive half.
    Step {
        variable: String,
        k: usize,
    },
}

/// One scalar parameter.
#[derive(Debug, Clone, PartialEq)]
pub struct Param {
    /// Its name in reports (`Kp`, `EOD step 2`).
    pub name: String,
    /// Its bounds.
    pub bounds: Bounds,
    target: Target,
}

/// Which list a scenario is in.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub enum Role {
    /// Seen by the optimiser.
    Training,
    /// Not seen by the optimiser.
    Validation,
}

/// A loaded scenario with the controller it runs with.
#[derive(Debug, Clone)]
pub struct Case {
    /// The scenario's file.
    pub file: PathBuf,
    /// The scenario.
    pub scenario: Scenario,
    /// Its controller as loaded.
    pub controller: ControllerConfig,
    /// That controller's folder (its ruleset path is relative to it).
    pub controller_dir: PathBuf,
    /// Whether that controller is the tuned one (its gains are set from the candidate).
    pub tuned: bool,
    /// Its share of the cost.
    pub weight: f64,
    /// What its runs depend on besides the point ([`case_fingerprint`]): part of each run's
    /// key, so that a result made with another scenario, track, vehicle or controller is not
    /// taken for this one's.
    pub fingerprint: u64,
}

/// FNV-1a, 64 bits: a stable hash (the same in every build and on every machine, which
/// `std`'s hasher does not promise), for the runs' keys.
fn fnv1a(hash: u64, bytes: &[u8]) -> u64 {
    bytes.iter().fold(hash, |h, &b| {
        (h ^ u64::from(b)).wrapping_mul(0x0000_0100_0000_01b3)
    })
}

/// Hashes file `p` into `h`: its name, and its length and bytes when it can be read (a file
/// that cannot be read adds its name alone; a run that needs it fails anyway).
fn hash_file(h: u64, p: &Path) -> u64 {
    let h = fnv1a(h, p.to_string_lossy().as_bytes());
    match ron_span::input::read_bounded(p, ron_span::input::MAX_TEXT_BYTES) {
        Ok(bytes) => fnv1a(fnv1a(h, &(bytes.len() as u64).to_le_bytes()), &bytes),
        Err(_) => h,
    }
}

/// What every case's runs read of the vehicle: the text of its file `file` and the bytes of
/// the camera and pipeline files it names (`config`, as loaded from that text).
#[must_use]
pub fn vehicle_fingerprint(file: &Path, text: &str, config: &crate::run::VehicleConfig) -> u64 {
    let dir = file.parent().unwrap_or(Path::new("."));
    let mut h = fnv1a(0xcbf2_9ce4_8422_2325, text.as_bytes());
    h = hash_file(h, &relative(dir, &config.camera));
    if let Some(p) = &config.pipeline {
        h = hash_file(h, &relative(dir, p));
    }
    h
}

/// A fingerprint of what a case's runs read besides the point: the vehicle's
/// ([`vehicle_fingerprint`]), the scenario and the controller as loaded, and the bytes of the
/// scenario, track and ruleset files.
#[must_use]
pub fn case_fingerprint(case: &Case, vehicle: u64) -> u64 {
    let mut h = fnv1a(vehicle, format!("{:?}", case.scenario).as_bytes());
    h = fnv1a(h, format!("{:?}", case.controller).as_bytes());
    h = hash_file(h, &case.file);
    let scenario_dir = case.file.parent().unwrap_or(Path::new("."));
    h = hash_file(h, &relative(scenario_dir, &case.scenario.track));
    if let ControllerConfig::FuzzyPid(f) = &case.controller {
        h = hash_file(h, &relative(&case.controller_dir, &f.ruleset));
    }
    h
}

/// A checked tuning, ready to run.
#[derive(Debug, Clone)]
pub struct Tuning {
    /// The tuning file.
    pub file: PathBuf,
    /// The vehicle configuration.
    pub vehicle: PathBuf,
    /// The tuned controller's file.
    pub controller_file: PathBuf,
    /// The tuned controller as loaded.
    pub controller: ControllerConfig,
    /// The ruleset whose peaks are tuned: its file (canonical) and system, when peaks are.
    pub ruleset: Option<(PathBuf, System)>,
    /// The scalar parameters, in the file's order (a `Peaks` entry gives one per step).
    pub params: Vec<Param>,
    /// The start point: the values the files hold.
    pub start: Vec<f64>,
    /// Training scenarios.
    pub training: Vec<Case>,
    /// Validation scenarios.
    pub validation: Vec<Case>,
    /// The cost.
    pub cost: CostWeights,
    /// The optimiser.
    pub optimiser: Optimiser,
    /// Its seed.
    pub seed: u64,
}

fn problem(path: Vec<Seg>, message: impl Into<String>) -> Problem {
    Problem::new(path, message)
}

fn relative(base: &Path, p: &Path) -> PathBuf {
    if p.is_absolute() {
        p.to_path_buf()
    } else {
        base.join(p)
    }
}

fn pid_of(c: &mut ControllerConfig) -> Option<&mut crate::pid::PidConfig> {
    match c {
        ControllerConfig::FuzzyPid(f) => Some(&mut f.pid),
        ControllerConfig::Pid(p) => Some(&mut p.pid),
        _ => None,
    }
}

/// The shape of a variable's outermost terms.
#[derive(Debug, Clone, Copy, PartialEq)]
enum End {
    /// A shoulder: full from the last peak to `c`, falling to `d` (both kept).
    Shoulder { c: f64, d: f64 },
    /// A whole triangle as wide on its outer side as on its inner one.
    Triangle,
}

/// The peak of a term of the positive half (a right shoulder's peak is where it becomes full).
fn peak(mf: &MembershipFunction) -> Option<f64> {
    match *mf {
        MembershipFunction::Triangle { b, .. } | MembershipFunction::Trapezoid { b, .. } => Some(b),
        _ => None,
    }
}

/// The positive half of a symmetric partition (peaks from 0 outwards) and its end shape, or why
/// the terms are not one.
fn partition(terms: &[Term]) -> Result<(Vec<f64>, End), String> {
    let n = terms.len();
    if n < 3 || n % 2 == 0 {
        return Err(format!(
            "has {n} terms: a symmetric partition has an odd number, at least 3"
        ));
    }
    let m = n / 2;
    let peaks: Vec<f64> = terms[m..]
        .iter()
        .enumerate()
        .map(|(j, t)| {
            peak(&t.mf).ok_or_else(|| {
                format!(
                    "term {} (the {}th from the middle) is a {}: only triangles and trapezoids are tuned",
                    t.name,
                    j,
                    t.mf.kind()
                )
            })
        })
        .collect::<Result<_, _>>()?;
    let end = match terms[n - 1].mf {
        MembershipFunction::Trapezoid { c, d, .. } => End::Shoulder { c, d },
        _ => End::Triangle,
    };
    let steps: Vec<f64> = peaks.windows(2).map(|w| w[1] - w[0]).collect();
    let rebuilt = build_terms(terms, &steps, end);
    let close = |a: f64, b: f64| (a - b).abs() <= 1e-9 * (1.0 + a.abs().max(b.abs()));
    for (t, r) in terms.iter().zip(&rebuilt) {
        let same = match (&t.mf, &r.mf) {
            (
                MembershipFunction::Triangle { a, b, c },
                MembershipFunction::Triangle {
                    a: a2,
                    b: b2,
                    c: c2,
                },
            ) => close(*a, *a2) && close(*b, *b2) && close(*c, *c2),
            (
                MembershipFunction::Trapezoid { a, b, c, d },
                MembershipFunction::Trapezoid {
                    a: a2,
                    b: b2,
                    c: c2,
                    d: d2,
                },
            ) => close(*a, *a2) && close(*b, *b2) && close(*c, *c2) && close(*d, *d2),
            _ => false,
        };
        if !same {
            return Err(format!(
                "term {} is {:?}, not the symmetric partition's {:?} (neighbouring triangles meeting at each other's peaks, odd about 0)",
                t.name, t.mf, r.mf
            ));
        }
    }
    Ok((peaks, end))
}

/// The terms of a symmetric partition with these positive steps (names from `like`).
fn build_terms(like: &[Term], steps: &[f64], end: End) -> Vec<Term> {
    let n = like.len();
    let m = n / 2;
    let p: Vec<f64> = std::iter::once(0.0)
        .chain((0..m).scan(0.0, |peak, j| {
            *peak += steps.get(j).copied().unwrap_or(0.0);
            Some(*peak)
        }))
        .collect();
    let positive = |j: usize| -> MembershipFunction {
        if j == 0 {
            MembershipFunction::Triangle {
                a: -p[1],
                b: 0.0,
                c: p[1],
            }
        } else if j < m {
            MembershipFunction::Triangle {
                a: p[j - 1],
                b: p[j],
                c: p[j + 1],
            }
        } else {
            match end {
                End::Shoulder { c, d } => MembershipFunction::Trapezoid {
                    a: p[m - 1],
                    b: p[m],
                    c,
                    d,
                },
                End::Triangle => MembershipFunction::Triangle {
                    a: p[m - 1],
                    b: p[m],
                    c: p[m] + (p[m] - p[m - 1]),
                },
            }
        }
    };
    let mirror = |mf: MembershipFunction| match mf {
        MembershipFunction::Triangle { a, b, c } => MembershipFunction::Triangle {
            a: -c,
            b: -b,
            c: -a,
        },
        MembershipFunction::Trapezoid { a, b, c, d } => MembershipFunction::Trapezoid {
            a: -d,
            b: -c,
            c: -b,
            d: -a,
        },
        other => other,
    };
    (0..n)
        .map(|i| Term {
            name: like[i].name.clone(),
            mf: if i >= m {
                positive(i - m)
            } else {
                mirror(positive(m - i))
            },
        })
        .collect()
}

/// The peaks of the positive half of `variable` in `system`, from 0 outwards: what a property
/// test checks after [`Tuning::ruleset_at`].
///
/// # Errors
/// No such variable, or terms that are not a symmetric partition.
pub fn positive_peaks(system: &System, variable: &str) -> Result<Vec<f64>, String> {
    let terms = variable_terms(system, variable)
        .ok_or_else(|| format!("no variable {variable}"))?
        .0;
    partition(terms).map(|(p, _)| p)
}

fn variable_terms<'a>(system: &'a System, name: &str) -> Option<(&'a [Term], bool)> {
    if let Some(v) = system.inputs.iter().find(|v| v.name == name) {
        return Some((v.terms.as_slice(), false));
    }
    system
        .outputs
        .iter()
        .find(|v| v.name == name)
        .map(|v| (v.terms.as_slice(), true))
}

/// `system` with `variable`'s positive steps set (mirrored); an output's universe grows to hold
/// its end triangles.
fn set_steps(system: &mut System, variable: &str, steps: &[f64]) -> Result<(), String> {
    if let Some(v) = system.inputs.iter_mut().find(|v| v.name == variable) {
        let (_, end) = partition(&v.terms)?;
        v.terms = build_terms(&v.terms, steps, end);
        return Ok(());
    }
    let v = system
        .outputs
        .iter_mut()
        .find(|v| v.name == variable)
        .ok_or_else(|| format!("no variable {variable}"))?;
    let (_, end) = partition(&v.terms)?;
    v.terms = build_terms(&v.terms, steps, end);
    let reach = v
        .terms
        .iter()
        .filter_map(|t| match t.mf {
            MembershipFunction::Triangle { c, .. } => Some(c),
            MembershipFunction::Trapezoid { d, .. } => Some(d),
            _ => None,
        })
        .fold(f64::NEG_INFINITY, f64::max);
    if reach > v.universe.max {
        v.universe.max = reach;
        v.universe.min = -reach;
    }
    Ok(())
}

/// Whether `system` keeps the properties it promises (`vpt rules check --strict`): the
/// violations, none when it does.
///
/// # Errors
/// A system that does not validate or evaluate.
pub fn strict_violations(system: &System) -> Result<Vec<String>, String> {
    let loaded = fuzzy_engine::from_system(system.clone(), "", "<tuned ruleset>")
        .map_err(|e| e.to_string())?;
    let analysis = fuzzy_engine::Analysis::of(&loaded, fuzzy_engine::analysis::Options::default())
        .map_err(|e| e.to_string())?;
    Ok(analysis
        .located_violations(Some(&loaded.system))
        .into_iter()
        .map(|(_, t)| t)
        .collect())
}

impl Tuning {
    /// Reads and checks a tuning file: every problem located (file, line, column, the field).
    ///
    /// # Errors
    /// An unreadable file, a RON error, a value out of range, a parameter the controller or its
    /// ruleset does not have, a scenario or controller that does not load.
    pub fn load(path: &Path) -> Result<Self, String> {
        let text =
            ron_span::input::read_text(path).map_err(|e| format!("{}: {e}", path.display()))?;
        let file: TuneFile = crate::run::parse_ron(&text, path)?;
        let located = |p: Problem| p.locate(&text, &path.display().to_string()).to_string();
        let base = path.parent().unwrap_or(Path::new("."));
        Self::check(file, base, path).map_err(|e| match e {
            Checked::At(p) => located(p),
            Checked::Other(s) => s,
        })
    }

    fn check(f: TuneFile, base: &Path, path: &Path) -> Result<Self, Checked> {
        use Checked::At;
        let field = |name: &'static str| vec![Seg::Field(name)];
        // A file the tuning names that cannot be read is located at its field here; one that
        // reads but is wrong, in itself (its loader's message).
        let readable = |path: Vec<Seg>, file: &Path| -> Result<(), Checked> {
            std::fs::metadata(file)
                .and_then(|m| {
                    if m.is_file() {
                        Ok(())
                    } else {
                        Err(std::io::Error::other("not a file"))
                    }
                })
                .map_err(|e| At(problem(path, format!("{}: {e}", file.display()))))
        };
        let controller_file = relative(base, &f.controller);
        readable(field("controller"), &controller_file)?;
        let controller = sim::load_controller(&controller_file).map_err(Checked::Other)?;
        let vehicle_file = relative(base, &f.vehicle);
        readable(field("vehicle"), &vehicle_file)?;
        let vehicle_text = ron_span::input::read_text(&vehicle_file).map_err(|e| {
            At(problem(
                field("vehicle"),
                format!("{}: {e}", vehicle_file.display()),
            ))
        })?;
        let vehicle_config = crate::run::VehicleConfig::from_ron(&vehicle_text, &vehicle_file)
            .map_err(Checked::Other)?;
        let vehicle_print = vehicle_fingerprint(&vehicle_file, &vehicle_text, &vehicle_config);
        let controller_dir = controller_file
            .parent()
            .unwrap_or(Path::new("."))
            .to_path_buf();
        if f.parameters.is_empty() {
            return Err(At(problem(field("parameters"), "nothing to tune")));
        }
        let ruleset_file = match &controller {
            ControllerConfig::FuzzyPid(c) => Some(relative(&controller_dir, &c.ruleset)),
            _ => None,
        };
        let mut ruleset: Option<(PathBuf, System)> = None;
        let mut params = Vec::new();
        let mut start = Vec::new();
        let mut seen: Vec<String> = Vec::new();
        for (i, p) in f.parameters.iter().enumerate() {
            let at = |sub: Vec<Seg>, m: String| {
                let mut path = vec![Seg::Field("parameters"), Seg::Index(i)];
                path.extend(sub);
                At(problem(path, m))
            };
            let check_bounds = |b: &Bounds, sub: Vec<Seg>| -> Result<(), Checked> {
                if !(b.min.is_finite() && b.max.is_finite() && b.min < b.max) {
                    return Err(at(
                        sub,
                        format!(
                            "bounds must be finite with min < max (got min {}, max {})",
                            b.min, b.max
                        ),
                    ));
                }
                Ok(())
            };
            let within = |b: &Bounds, v: f64, what: &str, sub: Vec<Seg>| {
                if v < b.min || v > b.max {
                    return Err(at(
                        sub,
                        format!(
                            "the start value {v} ({what}) is outside [{}, {}]",
                            b.min, b.max
                        ),
                    ));
                }
                Ok(())
            };
            let key = match p {
                Parameter::Peaks(s) => format!("Peaks {}", s.variable),
                other => format!("{other:?}")
                    .split('(')
                    .next()
                    .unwrap_or("")
                    .to_string(),
            };
            if seen.contains(&key) {
                return Err(at(vec![], format!("{key} is tuned twice")));
            }
            seen.push(key);
            let mut c = controller.clone();
            match p {
                Parameter::Kp(b) | Parameter::Ki(b) | Parameter::Kd(b) => {
                    check_bounds(b, vec![])?;
                    let (name, target) = match p {
                        Parameter::Kp(_) => ("Kp", Target::Kp),
                        Parameter::Ki(_) => ("Ki", Target::Ki),
                        _ => ("Kd", Target::Kd),
                    };
                    let Some(pid) = pid_of(&mut c) else {
                        return Err(at(
                            vec![],
                            format!(
                                "{name}: {} has no PID (FuzzyPid or Pid)",
                                controller_file.display()
                            ),
                        ));
                    };
                    let v = match target {
                        Target::Kp => pid.kp,
                        Target::Ki => pid.ki,
                        _ => pid.kd,
                    };
                    if b.min < 0.0 {
                        return Err(at(
                            vec![Seg::Field("min")],
                            format!("{name} must not be negative (got min {})", b.min),
                        ));
                    }
                    within(b, v, &controller_file.display().to_string(), vec![])?;
                    params.push(Param {
                        name: name.into(),
                        bounds: *b,
                        target,
                    });
                    start.push(v);
                }
                Parameter::Lookahead(b) => {
                    check_bounds(b, vec![])?;
                    let ControllerConfig::PurePursuit(pp) = &controller else {
                        return Err(at(
                            vec![],
                            format!(
                                "Lookahead: {} is not PurePursuit",
                                controller_file.display()
                            ),
                        ));
                    };
                    let Lookahead::Fixed(v) = pp.lookahead else {
                        return Err(at(
                            vec![],
                            "Lookahead: only a Fixed look-ahead is tuned".to_string(),
                        ));
                    };
                    if b.min <= 0.0 {
                        return Err(at(
                            vec![Seg::Field("min")],
                            format!("the look-ahead must be positive (got min {})", b.min),
                        ));
                    }
                    within(b, v, &controller_file.display().to_string(), vec![])?;
                    params.push(Param {
                        name: "lookahead_m".into(),
                        bounds: *b,
                        target: Target::Lookahead,
                    });
                    start.push(v);
                }
                Parameter::Peaks(s) => {
                    let Some(rfile) = &ruleset_file else {
                        return Err(at(
                            vec![],
                            format!(
                                "Peaks: {} has no ruleset (FuzzyPid)",
                                controller_file.display()
                            ),
                        ));
                    };
                    if ruleset.is_none() {
                        let loaded = fuzzy_engine::load_path(rfile)
                            .map_err(|e| Checked::Other(e.to_string()))?;
                        let canonical = rfile.canonicalize().unwrap_or_else(|_| rfile.clone());
                        ruleset = Some((canonical, loaded.system));
                    }
                    let Some((_, system)) = &ruleset else {
                        continue;
                    };
                    let Some((terms, output)) = variable_terms(system, &s.variable) else {
                        return Err(at(
                            vec![Seg::Field("variable")],
                            format!(
                                "{} has no variable {} (inputs: {}; outputs: {})",
                                rfile.display(),
                                s.variable,
                                system
                                    .inputs
                                    .iter()
                                    .map(|v| v.name.as_str())
                                    .collect::<Vec<_>>()
                                    .join(", "),
                                system
                                    .outputs
                                    .iter()
                                    .map(|v| v.name.as_str())
                                    .collect::<Vec<_>>()
                                    .join(", ")
                            ),
                        ));
                    };
                    let (peaks, end) = partition(terms).map_err(|m| {
                        at(
                            vec![Seg::Field("variable")],
                            format!("{} in {}: {m}", s.variable, rfile.display()),
                        )
                    })?;
                    let m = peaks.len() - 1;
                    if s.steps.len() != m {
                        return Err(at(
                            vec![Seg::Field("steps")],
                            format!(
                                "{} has {} terms on its positive side, so {m} steps (got {})",
                                s.variable,
                                m,
                                s.steps.len()
                            ),
                        ));
                    }
                    let mut reach = 0.0;
                    for (k, b) in s.steps.iter().enumerate() {
                        let sub = vec![Seg::Field("steps"), Seg::Index(k)];
                        check_bounds(b, sub.clone())?;
                        if b.min <= 0.0 {
                            return Err(at(
                                sub,
                                format!(
                                    "a step must be positive, so that the peaks keep their order (got min {})",
                                    b.min
                                ),
                            ));
                        }
                        let v = peaks[k + 1] - peaks[k];
                        within(b, v, &rfile.display().to_string(), sub)?;
                        reach += b.max;
                        params.push(Param {
                            name: format!("{} step {}", s.variable, k + 1),
                            bounds: *b,
                            target: Target::Step {
                                variable: s.variable.clone(),
                                k,
                            },
                        });
                        start.push(v);
                    }
                    if let (End::Shoulder { c, .. }, false) = (end, output) {
                        if reach > c {
                            return Err(at(
                                vec![Seg::Field("steps")],
                                format!(
                                    "the largest steps put {}'s last peak at {reach}, past its shoulder's end {c}",
                                    s.variable
                                ),
                            ));
                        }
                    }
                }
            }
        }
        let vehicle = vehicle_file;
        let cases = |list: &[CaseSpec], name: &'static str| -> Result<Vec<Case>, Checked> {
            list.iter()
                .enumerate()
                .map(|(k, c)| {
                    if !(c.weight.is_finite() && c.weight > 0.0) {
                        return Err(At(problem(
                            vec![Seg::Field(name), Seg::Index(k), Seg::Field("weight")],
                            format!("a weight must be positive (got {})", c.weight),
                        )));
                    }
                    let file = relative(base, &c.scenario);
                    readable(
                        vec![Seg::Field(name), Seg::Index(k), Seg::Field("scenario")],
                        &file,
                    )?;
                    let scenario = Scenario::load(&file).map_err(|e| {
                        Checked::Other(format!("{}: {name}[{k}]: {e}", path.display()))
                    })?;
                    let (controller, controller_dir, tuned) = match &c.controller {
                        None => (controller.clone(), controller_dir.clone(), true),
                        Some(p) => {
                            let p = relative(base, p);
                            readable(
                                vec![Seg::Field(name), Seg::Index(k), Seg::Field("controller")],
                                &p,
                            )?;
                            let same = p.canonicalize().ok().is_some()
                                && p.canonicalize().ok() == controller_file.canonicalize().ok();
                            (
                                sim::load_controller(&p).map_err(Checked::Other)?,
                                p.parent().unwrap_or(Path::new(".")).to_path_buf(),
                                same,
                            )
                        }
                    };
                    let mut case = Case {
                        file,
                        scenario,
                        controller,
                        controller_dir,
                        tuned,
                        weight: c.weight,
                        fingerprint: 0,
                    };
                    case.fingerprint = case_fingerprint(&case, vehicle_print);
                    Ok(case)
                })
                .collect()
        };
        if f.training.is_empty() {
            return Err(At(problem(
                field("training"),
                "no training scenario: the optimiser would have nothing to measure",
            )));
        }
        let training = cases(&f.training, "training")?;
        let validation = cases(&f.validation, "validation")?;
        let w = f.cost;
        for (name, v) in [
            ("max_mid", w.max_mid),
            ("rms_mid", w.rms_mid),
            ("left_road", w.left_road),
            ("steer_change_rms", w.steer_change_rms),
            ("max_front", w.max_front),
            ("max_rear", w.max_rear),
        ] {
            if !(v.is_finite() && v >= 0.0) {
                return Err(At(problem(
                    vec![Seg::Field("cost"), Seg::Field(name)],
                    format!("a weight must be finite and not negative (got {v})"),
                )));
            }
        }
        if w.max_mid + w.rms_mid + w.left_road + w.steer_change_rms + w.max_front + w.max_rear
            <= 0.0
        {
            return Err(At(problem(
                field("cost"),
                "every weight is 0: every candidate would cost the same",
            )));
        }
        let Optimiser::Cmaes {
            population,
            sigma,
            generations,
        } = f.optimiser;
        let opt = |name: &'static str, m: String| {
            At(problem(vec![Seg::Field("optimiser"), Seg::Field(name)], m))
        };
        if !(4..=1000).contains(&population) {
            return Err(opt(
                "population",
                format!("population must be in [4, 1000] (got {population})"),
            ));
        }
        if !(sigma > 0.0 && sigma <= 1.0) {
            return Err(opt(
                "sigma",
                format!("sigma is a fraction of each range, in (0, 1] (got {sigma})"),
            ));
        }
        if !(1..=10_000).contains(&generations) {
            return Err(opt(
                "generations",
                format!("generations must be in [1, 10000] (got {generations})"),
            ));
        }
        Ok(Self {
            file: path.to_path_buf(),
            vehicle,
            controller_file,
            controller,
            ruleset,
            params,
            start,
            training,
            validation,
            cost: f.cost,
            optimiser: f.optimiser,
            seed: f.seed,
        })
    }

    /// The tuned controller at `x` (its ruleset path unchanged).
    #[must_use]
    pub fn controller_at(&self, x: &[f64]) -> ControllerConfig {
        let mut c = self.controller.clone();
        for (p, v) in self.params.iter().zip(x) {
            match (&p.target, pid_of(&mut c)) {
                (Target::Kp, Some(pid)) => pid.kp = *v,
                (Target::Ki, Some(pid)) => pid.ki = *v,
                (Target::Kd, Some(pid)) => pid.kd = *v,
                _ => {}
            }
            if let (Target::Lookahead, ControllerConfig::PurePursuit(pp)) = (&p.target, &mut c) {
                pp.lookahead = Lookahead::Fixed(*v);
            }
        }
        c
    }

    /// The tuned ruleset at `x`, when peaks are tuned.
    ///
    /// # Errors
    /// A variable that is no longer a partition (it cannot happen for a loaded tuning).
    pub fn ruleset_at(&self, x: &[f64]) -> Result<Option<System>, String> {
        let Some((_, base)) = &self.ruleset else {
            return Ok(None);
        };
        let mut system = base.clone();
        let mut steps: Vec<(String, Vec<f64>)> = Vec::new();
        for (p, v) in self.params.iter().zip(x) {
            if let Target::Step { variable, .. } = &p.target {
                match steps.iter_mut().find(|(n, _)| n == variable) {
                    Some((_, s)) => s.push(*v),
                    None => steps.push((variable.clone(), vec![*v])),
                }
            }
        }
        for (variable, s) in &steps {
            set_steps(&mut system, variable, s)?;
        }
        Ok(Some(system))
    }

    /// The cases of a role.
    #[must_use]
    pub fn cases(&self, role: Role) -> &[Case] {
        match role {
            Role::Training => &self.training,
            Role::Validation => &self.validation,
        }
    }

    /// A point scaled to [0, 1] per parameter.
    fn scale(&self, x: &[f64]) -> Vec<f64> {
        self.params
            .iter()
            .zip(x)
            .map(|(p, v)| (v - p.bounds.min) / (p.bounds.max - p.bounds.min))
            .collect()
    }

    /// The point a scaled vector stands for (limited to the bounds), and its squared distance
    /// outside them.
    fn unscale(&self, z: &[f64]) -> (Vec<f64>, f64) {
        let mut outside = 0.0;
        let x = self
            .params
            .iter()
            .zip(z)
            .map(|(p, &u)| {
                let c = if u.is_finite() {
                    u.clamp(0.0, 1.0)
                } else {
                    0.5
                };
                outside += if u.is_finite() {
                    (u - c) * (u - c)
                } else {
                    1.0
                };
                p.bounds.min + c * (p.bounds.max - p.bounds.min)
            })
            .collect();
        (x, outside)
    }

    /// The cost of one run's figures.
    #[must_use]
    pub fn run_cost(&self, f: &RunFigures) -> f64 {
        if f.refused {
            return REFUSED_COST;
        }
        let w = &self.cost;
        let c = w.max_mid * f.mid_max_m
            + w.rms_mid * f.mid_rms_m
            + if f.left_road || f.stopped {
                w.left_road
            } else {
                0.0
            }
            + w.steer_change_rms * f.steer_change_rms_deg
            + w.max_front * f.front_max_m
            + w.max_rear * f.rear_max_m;
        if c.is_finite() {
            c.min(REFUSED_COST)
        } else {
            REFUSED_COST
        }
    }
}

enum Checked {
    At(Problem),
    Other(String),
}

/// What one run gives the cost.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RunFigures {
    /// The candidate's ruleset broke a promised property: not run.
    pub refused: bool,
    /// The midpoint's largest cross-track error, metres.
    pub mid_max_m: f64,
    /// The midpoint's RMS cross-track error, metres.
    pub mid_rms_m: f64,
    /// The vehicle left the road.
    pub left_road: bool,
    /// The loop stopped the vehicle (lane lost too long).
    pub stopped: bool,
    /// RMS of the frame-to-frame change of the steering command, degrees.
    pub steer_change_rms_deg: f64,
    /// The front axle's largest cross-track error, metres.
    pub front_max_m: f64,
    /// The rear axle's largest cross-track error, metres.
    pub rear_max_m: f64,
}

impl RunFigures {
    /// Checks a result read from a file: every figure a finite number, not negative (a run
    /// that could not be measured holds a large finite value).
    ///
    /// # Errors
    /// The first figure that is not, named.
    pub fn check(&self) -> Result<(), String> {
        for (name, v) in [
            ("mid_max_m", self.mid_max_m),
            ("mid_rms_m", self.mid_rms_m),
            ("steer_change_rms_deg", self.steer_change_rms_deg),
            ("front_max_m", self.front_max_m),
            ("rear_max_m", self.rear_max_m),
        ] {
            if !(v.is_finite() && v >= 0.0) {
                return Err(format!("{name} must be a number of at least 0 (got {v})"));
            }
        }
        Ok(())
    }
}

/// One run to make: a point on one scenario.
#[derive(Debug, Clone, PartialEq)]
pub struct RunSpec {
    /// Its key in the results (the role, the scenario's place and the point's exact bits).
    pub key: String,
    /// The point.
    pub x: Vec<f64>,
    /// Which list the scenario is in.
    pub role: Role,
    /// The scenario's place in it.
    pub case: usize,
}

/// The key of a run: the same point on the same case (its place and its
/// [`Case::fingerprint`]) is the same run.
#[must_use]
pub fn run_key(role: Role, case: usize, fingerprint: u64, x: &[f64]) -> String {
    let bits: Vec<String> = x.iter().map(|v| format!("{:016x}", v.to_bits())).collect();
    let r = match role {
        Role::Training => "training",
        Role::Validation => "validation",
    };
    format!("{r}[{case}] {fingerprint:016x} {}", bits.join(","))
}

/// One result line, as `runs.jsonl` and the shards hold it.
#[must_use]
pub fn result_line(key: &str, f: &RunFigures) -> serde_json::Value {
    serde_json::json!({"key": key, "figures": f})
}

/// Reads result lines (of `runs.jsonl`, of a merge, or of shard files) into a map by key.
///
/// # Errors
/// A line that is not a result, named by file and line.
pub fn read_results(
    name: &Path,
    text: &str,
    into: &mut HashMap<String, RunFigures>,
) -> Result<(), String> {
    for (i, line) in text.lines().enumerate() {
        if line.trim().is_empty() {
            continue;
        }
        let at = || format!("{}:{}", name.display(), i + 1);
        let v: serde_json::Value =
            serde_json::from_str(line).map_err(|e| format!("{}: not JSON: {e}", at()))?;
        if v.get("kind").is_some() {
            continue; // a shard file's header
        }
        let v = v.get("result").cloned().unwrap_or(v);
        let key = v
            .get("key")
            .and_then(|k| k.as_str())
            .ok_or_else(|| format!("{}: no 'key' (not a tuning result)", at()))?
            .to_string();
        let figures: RunFigures = serde_json::from_value(
            v.get("figures")
                .cloned()
                .ok_or_else(|| format!("{}: no 'figures'", at()))?,
        )
        .map_err(|e| {
            let old = ["front_max_m", "rear_max_m"]
                .iter()
                .any(|f| e.to_string().contains(&format!("missing field `{f}`")));
            let hint = if old {
                " (a result of a vpt from before the axles were recorded: run it again)"
            } else {
                ""
            };
            format!("{}: figures: {e}{hint}", at())
        })?;
        figures
            .check()
            .map_err(|e| format!("{}: figures: {e}", at()))?;
        into.insert(key, figures);
    }
    Ok(())
}

static CANDIDATE_FILES: AtomicU64 = AtomicU64::new(0);

/// Makes one run.
///
/// # Errors
/// A run that does not start or ends on a fault.
pub fn evaluate(t: &Tuning, run: &RunSpec) -> Result<RunFigures, String> {
    let case = t
        .cases(run.role)
        .get(run.case)
        .ok_or_else(|| format!("no scenario {} in {:?}", run.case, run.role))?;
    let mut controller = if case.tuned {
        t.controller_at(&run.x)
    } else {
        case.controller.clone()
    };
    let mut temp: Option<PathBuf> = None;
    if let (Some(system), Some((tuned_file, _))) = (t.ruleset_at(&run.x)?, &t.ruleset) {
        if !strict_violations(&system)?.is_empty() {
            return Ok(RunFigures {
                refused: true,
                mid_max_m: 0.0,
                mid_rms_m: 0.0,
                left_road: false,
                stopped: false,
                steer_change_rms_deg: 0.0,
                front_max_m: 0.0,
                rear_max_m: 0.0,
            });
        }
        if let ControllerConfig::FuzzyPid(f) = &mut controller {
            let own = relative(&case.controller_dir, &f.ruleset);
            if own.canonicalize().ok().as_ref() == Some(tuned_file) {
                let file = std::env::temp_dir().join(format!(
                    "vpt-tune-{}-{}.ron",
                    std::process::id(),
                    CANDIDATE_FILES.fetch_add(1, Ordering::Relaxed)
                ));
                let text = fuzzy_engine::formats::to_ron(&system).map_err(|e| e.to_string())?;
                std::fs::write(&file, text).map_err(|e| format!("{}: {e}", file.display()))?;
                f.ruleset = file.clone();
                temp = Some(file);
            }
        }
    }
    let result = sim::run(
        &case.scenario.name,
        &t.vehicle,
        case.scenario.clone(),
        &controller,
        &case.controller_dir,
        sim::RunOptions::default(),
    );
    if let Some(file) = temp {
        let _ = std::fs::remove_file(file);
    }
    let r = result?;
    let s = &r.summary;
    // JSON has no NaN: a figure that could not be measured is stored as a huge value, which
    // costs REFUSED_COST.
    let finite = |v: f64| if v.is_finite() { v } else { UNMEASURED };
    Ok(RunFigures {
        refused: false,
        mid_max_m: finite(s.mid_max_m),
        mid_rms_m: finite(s.mid_rms_m),
        left_road: s.left_road,
        stopped: r.stopped_at_s.is_some(),
        steer_change_rms_deg: finite(s.steer_change_rms_deg),
        front_max_m: finite(s.front_max_m),
        rear_max_m: finite(s.rear_max_m),
    })
}

/// A point's figures on every scenario of one role.
#[derive(Debug, Clone, PartialEq)]
pub struct PointFigures {
    /// The point.
    pub x: Vec<f64>,
    /// Per training scenario.
    pub training: Vec<RunFigures>,
    /// Per validation scenario.
    pub validation: Vec<RunFigures>,
}

/// What a finished tuning gives.
#[derive(Debug, Clone, PartialEq)]
pub struct Report {
    /// The start point.
    pub start: PointFigures,
    /// The best point found on the training scenarios (the start when nothing beat it).
    pub best: PointFigures,
    /// Per generation: its best cost and the best so far.
    pub generations: Vec<(f64, f64)>,
    /// Candidates evaluated.
    pub evaluations: usize,
}

/// Where a tuning stands.
#[derive(Debug, Clone, PartialEq)]
pub enum Step {
    /// Every run is done.
    Done(Report),
    /// These runs of this stage are missing (in a fixed order).
    Pending {
        /// `start`, `generation 3`, `validation of the best point`.
        stage: String,
        /// The runs, in order.
        runs: Vec<RunSpec>,
    },
}

impl Tuning {
    /// A candidate's cost on the training scenarios from the results, or the runs missing.
    fn training_cost(
        &self,
        x: &[f64],
        results: &HashMap<String, RunFigures>,
        missing: &mut Vec<RunSpec>,
    ) -> Option<f64> {
        let mut sum = 0.0;
        let mut weights = 0.0;
        let mut complete = true;
        for (k, c) in self.training.iter().enumerate() {
            let key = run_key(Role::Training, k, c.fingerprint, x);
            match results.get(&key) {
                Some(f) => {
                    sum += c.weight * self.run_cost(f);
                    weights += c.weight;
                }
                None => {
                    complete = false;
                    if !missing.iter().any(|m| m.key == key) {
                        missing.push(RunSpec {
                            key,
                            x: x.to_vec(),
                            role: Role::Training,
                            case: k,
                        });
                    }
                }
            }
        }
        complete.then(|| sum / weights)
    }

    fn figures(
        &self,
        x: &[f64],
        results: &HashMap<String, RunFigures>,
        missing: &mut Vec<RunSpec>,
        roles: &[Role],
    ) -> Option<PointFigures> {
        let mut out = PointFigures {
            x: x.to_vec(),
            training: Vec::new(),
            validation: Vec::new(),
        };
        for &role in roles {
            for (k, c) in self.cases(role).iter().enumerate() {
                let key = run_key(role, k, c.fingerprint, x);
                match results.get(&key) {
                    Some(f) => match role {
                        Role::Training => out.training.push(*f),
                        Role::Validation => out.validation.push(*f),
                    },
                    None => missing.push(RunSpec {
                        key,
                        x: x.to_vec(),
                        role,
                        case: k,
                    }),
                }
            }
        }
        missing.is_empty().then_some(out)
    }

    /// The training cost of a point's figures.
    #[must_use]
    pub fn cost_of(&self, training: &[RunFigures]) -> f64 {
        let (mut s, mut w) = (0.0, 0.0);
        for (c, f) in self.training.iter().zip(training) {
            s += c.weight * self.run_cost(f);
            w += c.weight;
        }
        s / w
    }
}

/// Replays the tuning over the results so far: the report when every run is done, else the
/// next stage's missing runs.
///
/// # Errors
/// The optimiser refusing its options.
pub fn drive(t: &Tuning, results: &HashMap<String, RunFigures>) -> Result<Step, String> {
    let mut missing = Vec::new();
    let all = [Role::Training, Role::Validation];
    let Some(start) = t.figures(&t.start, results, &mut missing, &all) else {
        return Ok(Step::Pending {
            stage: "start".into(),
            runs: missing,
        });
    };
    let start_cost = t.cost_of(&start.training);
    let Optimiser::Cmaes {
        population,
        sigma,
        generations,
    } = t.optimiser;
    let best: RefCell<(f64, Vec<f64>)> = RefCell::new((start_cost, t.start.clone()));
    let pending: RefCell<Vec<RunSpec>> = RefCell::new(Vec::new());
    let generation_best: RefCell<f64> = RefCell::new(f64::INFINITY);
    let evaluations = RefCell::new(0usize);
    let objective = |z: &cmaes::DVector<f64>| -> f64 {
        let (x, outside) = t.unscale(z.as_slice());
        let mut p = pending.borrow_mut();
        match t.training_cost(&x, results, &mut p) {
            Some(c) => {
                *evaluations.borrow_mut() += 1;
                let mut b = best.borrow_mut();
                if c < b.0 {
                    *b = (c, x);
                }
                let mut g = generation_best.borrow_mut();
                *g = g.min(c);
                c + OUTSIDE_COST * outside
            }
            None => 0.0,
        }
    };
    let mut state = cmaes::CMAESOptions::new(t.scale(&t.start), sigma)
        .population_size(population)
        .seed(t.seed)
        .max_generations(generations)
        .parallel_update(false)
        .build(objective)
        .map_err(|e| format!("{}: the optimiser's options: {e:?}", t.file.display()))?;
    let mut per_generation = Vec::new();
    for g in 1..=generations {
        *generation_best.borrow_mut() = f64::INFINITY;
        let done = state.next();
        if !pending.borrow().is_empty() {
            return Ok(Step::Pending {
                stage: format!("generation {g}"),
                runs: pending.take(),
            });
        }
        per_generation.push((*generation_best.borrow(), best.borrow().0));
        if done.is_some() {
            break;
        }
    }
    drop(state);
    let best_x = best.borrow().1.clone();
    let Some(best) = t.figures(&best_x, results, &mut missing, &all) else {
        return Ok(Step::Pending {
            stage: "validation of the best point".into(),
            runs: missing,
        });
    };
    Ok(Step::Done(Report {
        start,
        best,
        generations: per_generation,
        evaluations: evaluations.into_inner(),
    }))
}

/// Makes `runs` on `threads` threads; the results come back in the runs' order whatever the
/// threads' timing.
///
/// # Errors
/// The first run that failed, named.
pub fn evaluate_all(
    t: &Tuning,
    runs: &[RunSpec],
    threads: usize,
) -> Result<Vec<RunFigures>, String> {
    let next = std::sync::atomic::AtomicUsize::new(0);
    let out: std::sync::Mutex<Vec<Option<Result<RunFigures, String>>>> =
        std::sync::Mutex::new(vec![None; runs.len()]);
    std::thread::scope(|s| {
        for _ in 0..threads.clamp(1, runs.len().max(1)) {
            s.spawn(|| loop {
                let i = next.fetch_add(1, Ordering::Relaxed);
                let Some(run) = runs.get(i) else { break };
                let r = evaluate(t, run);
                if let Ok(mut all) = out.lock() {
                    all[i] = Some(r);
                }
            });
        }
    });
    let out = out
        .into_inner()
        .map_err(|_| "a simulation thread panicked".to_string())?;
    runs.iter()
        .zip(out)
        .map(|(run, r)| match r {
            Some(Ok(f)) => Ok(f),
            Some(Err(e)) => Err(format!("{}: {e}", run.key)),
            None => Err(format!("{}: did not run", run.key)),
        })
        .collect()
}
