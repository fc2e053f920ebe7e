//! `vpt tune` (a controller tuned on training scenarios, checked on validation ones) and
//! `vpt merge` (the slices of sharded runs put back together).

use std::collections::HashMap;
use std::io::Write;
use std::path::{Component, Path, PathBuf};
use std::process::ExitCode;

use crate::plugins::ControllerConfig;
use crate::shard::Shard;
use crate::tune::{self, Report, Role, RunFigures, Step, Tuning};
use crate::{Error, Result};

fn usage(m: impl Into<String>) -> Error {
    Error::Usage(m.into())
}

fn io(path: &Path) -> impl Fn(std::io::Error) -> Error + '_ {
    move |source| Error::Io {
        path: path.to_path_buf(),
        source,
    }
}

fn say(out: &mut dyn Write, text: &str) -> Result<()> {
    out.write_all(text.as_bytes()).map_err(Error::stdio)
}

/// How `vpt tune` runs.
#[derive(Debug, Clone, Default)]
pub struct TuneOptions {
    /// Where to write the tuned files and the report.
    pub out: Option<PathBuf>,
    /// Runs at the same time (default: the cores).
    pub jobs: Option<usize>,
    /// Run only this slice of the next stage's runs, into `json`.
    pub shard: Option<Shard>,
    /// A folder of result files (`*.jsonl`: merges, shard files, `runs.jsonl`) already made.
    pub cache: Option<PathBuf>,
    /// The shard's results file.
    pub json: Option<PathBuf>,
}

/// Result lines as the optimiser reads them: through JSON, so that a result made here and one
/// read from a shard file are the same number to the last bit.
fn through_json(f: &RunFigures) -> Result<RunFigures> {
    serde_json::to_string(f)
        .ok()
        .and_then(|s| serde_json::from_str(&s).ok())
        .ok_or_else(|| usage("a result did not survive JSON"))
}

fn read_cache(dir: &Path, into: &mut HashMap<String, RunFigures>) -> Result<usize> {
    let mut files: Vec<PathBuf> = std::fs::read_dir(dir)
        .map_err(io(dir))?
        .filter_map(|e| e.ok().map(|e| e.path()))
        .filter(|p| p.extension().is_some_and(|e| e == "jsonl"))
        .collect();
    files.sort();
    for f in &files {
        let text = ron_span::input::read_text(f).map_err(io(f))?;
        tune::read_results(f, &text, into).map_err(usage)?;
    }
    Ok(files.len())
}

/// `vpt tune`: the whole tuning here (its stages' runs on `jobs` threads), or with `--shard`
/// one slice of the next stage's runs.
///
/// # Errors
/// A tuning file that does not load, a run that fails, outputs that cannot be written, a tuned
/// ruleset that breaks its promises.
pub fn tune(file: &Path, o: &TuneOptions, out: &mut dyn Write) -> Result<ExitCode> {
    let t = Tuning::load(file).map_err(usage)?;
    let mut results: HashMap<String, RunFigures> = HashMap::new();
    if let Some(dir) = &o.cache {
        let n = read_cache(dir, &mut results)?;
        say(
            out,
            &format!(
                "cache: {} results from {n} files in {}\n",
                results.len(),
                dir.display()
            ),
        )?;
    }
    let threads = o
        .jobs
        .unwrap_or_else(|| std::thread::available_parallelism().map_or(1, |n| n.get()));
    if let Some(shard) = o.shard {
        let Some(json) = &o.json else {
            return Err(usage(
                "--shard writes its slice's results to --json FILE.jsonl: name the file",
            ));
        };
        return match tune::drive(&t, &results).map_err(usage)? {
            Step::Done(_) => {
                say(
                    out,
                    "shard: nothing left to run: the tuning is complete (run it without --shard for the report)\n",
                )?;
                Ok(ExitCode::SUCCESS)
            }
            Step::Pending { stage, runs } => {
                let total = runs.len();
                let mine = shard.select(runs);
                let specs: Vec<_> = mine.iter().map(|(_, r)| r.clone()).collect();
                let figures = tune::evaluate_all(&t, &specs, threads).map_err(usage)?;
                let lines: Vec<(usize, serde_json::Value)> = mine
                    .iter()
                    .zip(&figures)
                    .map(|((i, r), f)| (*i, tune::result_line(&r.key, f)))
                    .collect();
                crate::outputs::write_replacing(json, shard.file("tune", total, &lines))
                    .map_err(io(json))?;
                say(
                    out,
                    &format!(
                        "shard {shard}: {stage}: ran {} of its {total} runs into {}\n",
                        lines.len(),
                        json.display()
                    ),
                )?;
                Ok(ExitCode::SUCCESS)
            }
        };
    }
    let started = std::time::Instant::now();
    let report = loop {
        match tune::drive(&t, &results).map_err(usage)? {
            Step::Done(r) => break r,
            Step::Pending { stage, runs } => {
                let figures = tune::evaluate_all(&t, &runs, threads).map_err(usage)?;
                // The lowest cost of each role the stage ran (a validation stage has no
                // training runs, so one minimum over training alone would print `inf`).
                let mut best = [f64::INFINITY; 2];
                for (r, f) in runs.iter().zip(&figures) {
                    let i = usize::from(r.role != Role::Training);
                    best[i] = best[i].min(t.run_cost(f));
                    results.insert(r.key.clone(), through_json(f)?);
                }
                let lowest: Vec<String> = ["training", "validation"]
                    .iter()
                    .zip(best)
                    .filter(|(_, b)| b.is_finite())
                    .map(|(role, b)| format!("lowest {role} run cost {b:.4}"))
                    .collect();
                let lowest = if lowest.is_empty() {
                    "no run with a finite cost".to_string()
                } else {
                    lowest.join(", ")
                };
                say(
                    out,
                    &format!(
                        "{stage}: {} runs, {lowest} ({:.0} s)\n",
                        runs.len(),
                        started.elapsed().as_secs_f64()
                    ),
                )?;
            }
        }
    };
    let dir = o
        .out
        .clone()
        .unwrap_or_else(|| PathBuf::from("out/tune").join(file.file_stem().unwrap_or_default()));
    std::fs::create_dir_all(&dir).map_err(io(&dir))?;
    let text = report_text(&t, &report);
    say(out, &text)?;
    let report_file = dir.join("report.txt");
    crate::outputs::write_replacing(&report_file, &text).map_err(io(&report_file))?;
    let mut keys: Vec<&String> = results.keys().collect();
    keys.sort();
    let mut lines = String::new();
    for k in keys {
        lines.push_str(&tune::result_line(k, &results[k]).to_string());
        lines.push('\n');
    }
    let runs_file = dir.join("runs.jsonl");
    crate::outputs::write_replacing(&runs_file, lines).map_err(io(&runs_file))?;
    write_tuned(&t, &report, &dir, out)?;
    Ok(ExitCode::SUCCESS)
}

/// `to` relative to the folder `from` (both made absolute).
fn relative_path(to: &Path, from: &Path) -> PathBuf {
    let (Ok(to), Ok(from)) = (to.canonicalize(), from.canonicalize()) else {
        return to.to_path_buf();
    };
    let a: Vec<Component> = to.components().collect();
    let b: Vec<Component> = from.components().collect();
    let common = a.iter().zip(&b).take_while(|(x, y)| x == y).count();
    let mut p = PathBuf::new();
    for _ in common..b.len() {
        p.push("..");
    }
    for c in &a[common..] {
        p.push(c);
    }
    p
}

/// Writes the tuned controller and ruleset into `dir`, checks the ruleset and shows its
/// difference from the original.
fn write_tuned(t: &Tuning, r: &Report, dir: &Path, out: &mut dyn Write) -> Result<()> {
    let x = &r.best.x;
    let mut controller = t.controller_at(x);
    let cost = (t.cost_of(&r.start.training), t.cost_of(&r.best.training));
    let header = format!(
        "// Tuned by `vpt tune {}` (seed {}): training cost {:.4} -> {:.4}.\n",
        t.file.display(),
        t.seed,
        cost.0,
        cost.1
    );
    if let Some(system) = t.ruleset_at(x).map_err(usage)? {
        let (original, _) = t
            .ruleset
            .as_ref()
            .ok_or_else(|| usage("a tuned ruleset without its original"))?;
        let violations = tune::strict_violations(&system).map_err(usage)?;
        if !violations.is_empty() {
            return Err(usage(format!(
                "refusing to write the tuned ruleset: it breaks its promises ({})",
                violations.join("; ")
            )));
        }
        let name = original
            .file_name()
            .map_or_else(|| PathBuf::from("ruleset.ron"), PathBuf::from);
        let file = dir.join(&name);
        let text = fuzzy_engine::formats::to_ron(&system).map_err(|e| usage(e.to_string()))?;
        crate::outputs::write_replacing(&file, format!("{header}{text}\n")).map_err(io(&file))?;
        say(
            out,
            &format!(
                "\ntuned ruleset: {} (vpt rules check --strict: ok)\n",
                file.display()
            ),
        )?;
        if let ControllerConfig::FuzzyPid(f) = &mut controller {
            f.ruleset = name;
        }
        say(
            out,
            &format!(
                "vpt rules diff {} {}:\n",
                original.display(),
                file.display()
            ),
        )?;
        super::rules::run(
            super::RulesCommand::Diff {
                a: original.clone(),
                b: file,
                n: 21,
                tolerance: 1e-9,
                format: super::TableFormat::Text,
                png: None,
            },
            &mut std::io::empty(),
            out,
        )?;
    } else if let ControllerConfig::FuzzyPid(f) = &mut controller {
        let dir_of = t.controller_file.parent().unwrap_or(Path::new("."));
        f.ruleset = relative_path(&dir_of.join(&f.ruleset), dir);
    }
    let name = t
        .controller_file
        .file_name()
        .map_or_else(|| PathBuf::from("controller.ron"), PathBuf::from);
    let file = dir.join(name);
    let text = fuzzy_engine::ron_options()
        .to_string_pretty(&controller, ron::ser::PrettyConfig::new())
        .map_err(|e| usage(e.to_string()))?;
    // What is written must read back as a controller.
    ControllerConfig::from_ron(&text, &file.display().to_string())
        .map_err(|e| usage(format!("the tuned controller would not read back: {e}")))?;
    crate::outputs::write_replacing(&file, format!("{header}{text}\n")).map_err(io(&file))?;
    say(out, &format!("tuned controller: {}\n", file.display()))
}

fn mean(v: impl Iterator<Item = f64>) -> f64 {
    let (s, n) = v.fold((0.0, 0usize), |(s, n), x| (s + x, n + 1));
    if n == 0 {
        f64::NAN
    } else {
        s / n as f64
    }
}

/// The report: parameters from start to best, each scenario's figures at both points, the
/// training and validation summaries and their ratio.
#[must_use]
pub fn report_text(t: &Tuning, r: &Report) -> String {
    let mut s = format!(
        "\n{} (seed {}): {} candidates in {} generations\n\n",
        t.file.display(),
        t.seed,
        r.evaluations,
        r.generations.len()
    );
    s.push_str(&format!(
        "{:<14} {:>9} {:>9} | {:>9} {:>9}\n",
        "parameter", "min", "max", "start", "best"
    ));
    for (k, p) in t.params.iter().enumerate() {
        s.push_str(&format!(
            "{:<14} {:>9.4} {:>9.4} | {:>9.4} {:>9.4}\n",
            p.name, p.bounds.min, p.bounds.max, r.start.x[k], r.best.x[k]
        ));
    }
    s.push_str(&format!(
        "\n{:<10} {:<12} | {:>8} {:>8} {:>5} {:>7} {:>6} {:>6} {:>8} | {:>8} {:>8} {:>5} {:>7} {:>6} {:>6} {:>8}\n",
        "", "", "start", "", "", "", "", "", "", "best", "", "", "", "", "", ""
    ));
    let heads = format!(
        "{:>8} {:>8} {:>5} {:>7} {:>6} {:>6} {:>8}",
        "mid max", "mid RMS", "left", "RMS dc", "front", "rear", "cost"
    );
    s.push_str(&format!(
        "{:<10} {:<12} | {heads} | {heads}\n",
        "role", "scenario"
    ));
    let cell = |f: &RunFigures| {
        if f.refused {
            return format!(
                "{:>8} {:>8} {:>5} {:>7} {:>6} {:>6} {:>8.4}",
                "refused",
                "",
                "",
                "",
                "",
                "",
                t.run_cost(f)
            );
        }
        format!(
            "{:>8.3} {:>8.3} {:>5} {:>7.3} {:>6.3} {:>6.3} {:>8.4}",
            f.mid_max_m,
            f.mid_rms_m,
            if f.stopped {
                "stop"
            } else if f.left_road {
                "yes"
            } else {
                "no"
            },
            f.steer_change_rms_deg,
            f.front_max_m,
            f.rear_max_m,
            t.run_cost(f)
        )
    };
    for (role, a, b) in [
        (Role::Training, &r.start.training, &r.best.training),
        (Role::Validation, &r.start.validation, &r.best.validation),
    ] {
        for (k, c) in t.cases(role).iter().enumerate() {
            s.push_str(&format!(
                "{:<10} {:<12} | {} | {}\n",
                match role {
                    Role::Training => "training",
                    Role::Validation => "validation",
                },
                c.scenario.name,
                cell(&a[k]),
                cell(&b[k])
            ));
        }
    }
    let m = |v: &[RunFigures], f: fn(&RunFigures) -> f64| mean(v.iter().map(f));
    let max = |f: &RunFigures| f.mid_max_m;
    let rms = |f: &RunFigures| f.mid_rms_m;
    s.push_str(&format!(
        "\ntraining cost: {:.4} -> {:.4}\n",
        t.cost_of(&r.start.training),
        t.cost_of(&r.best.training)
    ));
    s.push_str(&format!(
        "mean midpoint max / RMS error, training:   {:.3} / {:.3} m -> {:.3} / {:.3} m\n",
        m(&r.start.training, max),
        m(&r.start.training, rms),
        m(&r.best.training, max),
        m(&r.best.training, rms)
    ));
    if !t.validation.is_empty() {
        s.push_str(&format!(
            "mean midpoint max / RMS error, validation: {:.3} / {:.3} m -> {:.3} / {:.3} m\n",
            m(&r.start.validation, max),
            m(&r.start.validation, rms),
            m(&r.best.validation, max),
            m(&r.best.validation, rms)
        ));
        s.push_str(&format!(
            "validation / training at the best point: max {:.2}, RMS {:.2} (within 20%: {})\n",
            m(&r.best.validation, max) / m(&r.best.training, max),
            m(&r.best.validation, rms) / m(&r.best.training, rms),
            if (m(&r.best.validation, max) / m(&r.best.training, max) - 1.0).abs() <= 0.2 {
                "yes"
            } else {
                "no"
            }
        ));
    }
    s.push_str("\ngeneration  best cost  best so far\n");
    for (g, (b, so_far)) in r.generations.iter().enumerate() {
        s.push_str(&format!("{:>10}  {b:>9.4}  {so_far:>11.4}\n", g + 1));
    }
    s
}

/// `vpt merge`: shard files back into the lines the unsharded run writes (to `output`, or
/// stdout).
///
/// # Errors
/// Unreadable files, or shards that do not make one whole list (see [`crate::shard::merge`]).
pub fn merge(files: &[PathBuf], output: Option<&Path>, out: &mut dyn Write) -> Result<ExitCode> {
    if let Some(p) = output {
        let inputs: Vec<(&Path, &str)> = files
            .iter()
            .map(|f| (f.as_path(), "a shard file"))
            .collect();
        crate::outputs::refuse_inputs(p, "-o", &inputs).map_err(usage)?;
    }
    let mut texts = Vec::new();
    for f in files {
        texts.push((f.clone(), ron_span::input::read_text(f).map_err(io(f))?));
    }
    let merged = crate::shard::merge(&texts).map_err(usage)?;
    let lines = merged.lines();
    match output {
        Some(p) => {
            crate::outputs::write_replacing(p, &lines).map_err(io(p))?;
            say(
                out,
                &format!(
                    "{} {} runs from {} shards into {}\n",
                    merged.results.len(),
                    merged.kind,
                    files.len(),
                    p.display()
                ),
            )?;
        }
        None => say(out, &lines)?,
    }
    Ok(ExitCode::SUCCESS)
}
