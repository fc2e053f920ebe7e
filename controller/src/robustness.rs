//! The robustness matrix (feature `sim`): every controller of Table 2 under conditions the
//! paper never tried (a dynamic bicycle, a slower steering actuator, a camera pitched other
//! than believed, vision latency, night), each on its own scenario, through the vehicle's own
//! loop ([`crate::sim::run`]). The matrix is data (`controller/experiments/robustness.ron`,
//! [`RobustnessFile`]): a condition is a set of changes to a row's scenario, so an engineer adds
//! one without recompiling. `vpt experiments --robustness` runs it and writes a table, CSV,
//! JSON and a heat map.

use std::io::Write;
use std::path::{Path, PathBuf};
use std::process::ExitCode;
use std::sync::atomic::{AtomicUsize, Ordering};
use std::sync::Mutex;

use fuzzy_engine::span::{Problem, Seg};
use park_sim::render::Night;
use park_sim::vehicle::{Model, VehicleParams};
use park_sim::{Appearance, Scenario};
use plotters::prelude::*;
use plotters::style::colors::colormaps::ViridisRGB;
use serde::{Deserialize, Serialize};

use crate::cli::SimRunArgs;
use crate::plugins::ControllerConfig;
use crate::sim::{self, RunOptions};
use crate::{Error, Result};

/// One row of the matrix: a controller on the scenario it was made for.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Row {
    /// Name shown in the table (`SET-V`).
    pub name: String,
    /// The controller (a `ControllerConfig` RON file).
    pub controller: PathBuf,
    /// The park-sim scenario every condition of this row changes.
    pub scenario: PathBuf,
}

/// One column of the matrix: what changes in each row's scenario. Absent fields keep the
/// scenario's own value, so `(name: "baseline")` is the scenario as written.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Condition {
    /// Name shown in the table (`lag 0.2 s`).
    pub name: String,
    /// The vehicle's equations of motion (`Kinematic`, or `Dynamic(..)` with its tyres).
    #[serde(default)]
    pub model: Option<Model>,
    /// The steering actuator's time constant, seconds.
    #[serde(default)]
    pub actuator_lag_s: Option<f64>,
    /// The rendering camera's pitch below the camera the pipeline believes, degrees, > 0
    /// further down ([`park_sim::vehicle::VehicleParams::camera_pitch_error_deg`]).
    #[serde(default)]
    pub camera_pitch_error_deg: Option<f64>,
    /// Vision latency, seconds ([`Scenario::vision_latency_s`]).
    #[serde(default)]
    pub vision_latency_s: Option<f64>,
    /// Night lighting (as `e-vn.ron`); tree shadows do not show at night, so a night
    /// condition also takes the scenario's shadows away.
    #[serde(default)]
    pub night: Option<Night>,
}

impl Condition {
    /// `scenario` under this condition.
    #[must_use]
    pub fn apply(&self, scenario: &Scenario) -> Scenario {
        let mut s = scenario.clone();
        if let Some(m) = self.model {
            s.vehicle.model = m;
        }
        if let Some(v) = self.actuator_lag_s {
            s.vehicle.actuator_lag_s = v;
        }
        if let Some(v) = self.camera_pitch_error_deg {
            s.vehicle.camera_pitch_error_deg = v;
        }
        if let Some(v) = self.vision_latency_s {
            s.vision_latency_s = v;
        }
        if let Some(n) = self.night {
            s.appearance.night = Some(n);
            s.appearance.shadows = None;
        }
        s
    }

    /// Checks the values with the simulator's own ranges (on the default shuttle for the
    /// model); paths are the condition's fields (`night.ambient`).
    fn check(&self) -> std::result::Result<(), Problem> {
        let vehicle = VehicleParams {
            model: self.model.unwrap_or(Model::Kinematic),
            actuator_lag_s: self.actuator_lag_s.unwrap_or(0.0),
            ..VehicleParams::default()
        };
        vehicle.check()?;
        park_sim::scenario::check_sensing_errors(
            self.camera_pitch_error_deg.unwrap_or(0.0),
            self.vision_latency_s.unwrap_or(0.0),
        )?;
        Appearance {
            night: self.night,
            ..Appearance::default()
        }
        .check()
    }
}

/// The robustness matrix as `controller/experiments/robustness.ron` writes it; paths relative
/// to the file.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RobustnessFile {
    /// The vehicle configuration (camera, steering, CAN frame, loop).
    pub vehicle: PathBuf,
    /// The rows: controllers on their scenarios.
    pub controllers: Vec<Row>,
    /// The columns: conditions.
    pub conditions: Vec<Condition>,
}

/// A name for the table and the CSV: non-empty, at most 24 characters, no comma, quote or
/// control character.
fn check_name(n: &str) -> std::result::Result<(), String> {
    if n.trim().is_empty()
        || n.chars().count() > 24
        || n.chars().any(|c| c.is_control() || matches!(c, ',' | '"'))
    {
        return Err(format!(
            "'{n}' must be 1 to 24 characters without commas, quotes or control characters (it heads a table column and a CSV field)"
        ));
    }
    Ok(())
}

impl RobustnessFile {
    fn check(&self) -> std::result::Result<(), Problem> {
        let rows: Vec<&str> = self.controllers.iter().map(|r| r.name.as_str()).collect();
        let cols: Vec<&str> = self.conditions.iter().map(|c| c.name.as_str()).collect();
        for (list, names) in [("controllers", &rows), ("conditions", &cols)] {
            let at = |k: usize| vec![Seg::Field(list), Seg::Index(k), Seg::Field("name")];
            if names.is_empty() {
                return Err(Problem::new(
                    vec![Seg::Field(list)],
                    format!("{list} must not be empty"),
                ));
            }
            for (k, n) in names.iter().enumerate() {
                check_name(n).map_err(|m| Problem::new(at(k), m))?;
                if let Some(j) = names[..k].iter().position(|o| o.eq_ignore_ascii_case(n)) {
                    return Err(Problem::new(
                        at(k),
                        format!("'{n}' is already the name of {list}[{j}]"),
                    ));
                }
            }
        }
        for (k, c) in self.conditions.iter().enumerate() {
            c.check()
                .map_err(|p| p.under(&[Seg::Field("conditions"), Seg::Index(k)]))?;
        }
        Ok(())
    }

    /// Reads a robustness file, checks it and resolves its paths against its folder.
    ///
    /// # Errors
    /// An unreadable file, a RON error with its position, or a bad name or value with its
    /// file, line, column and field (`conditions[2].actuator_lag_s`).
    pub fn load(path: &Path) -> std::result::Result<Self, String> {
        let text =
            ron_span::input::read_text(path).map_err(|e| format!("{}: {e}", path.display()))?;
        Self::from_ron(&text, path)
    }

    /// [`RobustnessFile::load`] on text already read; `path` names it and anchors its paths.
    ///
    /// # Errors
    /// As [`RobustnessFile::load`].
    pub fn from_ron(text: &str, path: &Path) -> std::result::Result<Self, String> {
        let mut f: Self = crate::run::parse_ron(text, path)?;
        f.check()
            .map_err(|p| p.locate(text, &path.display().to_string()).to_string())?;
        let base = path.parent().unwrap_or(Path::new("."));
        let rel = |p: &Path| {
            if p.is_absolute() {
                p.to_path_buf()
            } else {
                base.join(p)
            }
        };
        f.vehicle = rel(&f.vehicle);
        for r in &mut f.controllers {
            r.controller = rel(&r.controller);
            r.scenario = rel(&r.scenario);
        }
        Ok(f)
    }
}

/// One cell: a controller under a condition.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Cell {
    /// The row's name.
    pub controller: String,
    /// The plugin's name (`FuzzyPid`).
    pub plugin: String,
    /// The row's scenario's name.
    pub scenario: String,
    /// The column's name.
    pub condition: String,
    /// Largest cross-track error at the midpoint between the axles, metres.
    pub mid_max_m: f64,
    /// RMS cross-track error at the midpoint, metres.
    pub mid_rms_m: f64,
    /// Whether a body corner left the road.
    pub left_road: bool,
    /// When the loop stopped the shuttle (lane lost too long), seconds.
    pub stopped_at_s: Option<f64>,
    /// Frames in which the lane was lost.
    pub lost_frames: u64,
    /// Frames run.
    pub frames: usize,
}

/// What the matrix gave, row-major (every condition of the first controller, then the next).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Matrix {
    /// Row names, in order.
    pub controllers: Vec<String>,
    /// Each row's scenario name.
    pub scenarios: Vec<String>,
    /// Column names, in order.
    pub conditions: Vec<String>,
    /// `controllers.len() x conditions.len()` cells.
    pub cells: Vec<Cell>,
}

/// Runs every controller under every condition, `threads` runs at a time; `done` is called
/// after each run with its cell, the runs done and the runs in all. The result does not depend
/// on `threads` (each run is seeded by its scenario).
///
/// # Errors
/// A scenario or controller that does not load, a condition that makes no scenario for a
/// row, or a run that fails.
pub fn run(
    file: &RobustnessFile,
    threads: usize,
    ideal_perception: bool,
    done: &(dyn Fn(&Cell, usize, usize) + Sync),
) -> std::result::Result<Matrix, String> {
    struct Job {
        row: usize,
        scenario: Scenario,
        condition: usize,
    }
    let mut bases = Vec::new();
    let mut controllers: Vec<(ControllerConfig, PathBuf)> = Vec::new();
    for r in &file.controllers {
        bases.push(Scenario::load(&r.scenario).map_err(|e| e.to_string())?);
        controllers.push((
            sim::load_controller(&r.controller)?,
            r.controller
                .parent()
                .unwrap_or(Path::new("."))
                .to_path_buf(),
        ));
    }
    let mut jobs = Vec::new();
    for (row, base) in bases.iter().enumerate() {
        for (condition, c) in file.conditions.iter().enumerate() {
            let scenario = c.apply(base);
            scenario.validate().map_err(|e| {
                format!(
                    "condition '{}' on {} ({}): {e}",
                    c.name,
                    file.controllers[row].name,
                    file.controllers[row].scenario.display()
                )
            })?;
            jobs.push(Job {
                row,
                scenario,
                condition,
            });
        }
    }
    let total = jobs.len();
    let next = AtomicUsize::new(0);
    let finished = AtomicUsize::new(0);
    let results: Mutex<Vec<Option<std::result::Result<Cell, String>>>> =
        Mutex::new((0..total).map(|_| None).collect());
    std::thread::scope(|s| {
        for _ in 0..threads.clamp(1, total.max(1)) {
            s.spawn(|| loop {
                let i = next.fetch_add(1, Ordering::Relaxed);
                let Some(job) = jobs.get(i) else { break };
                let row = &file.controllers[job.row];
                let condition = &file.conditions[job.condition];
                let name = format!("{} / {}", row.name, condition.name);
                let (config, dir) = &controllers[job.row];
                let cell = sim::run(
                    &name,
                    &file.vehicle,
                    job.scenario.clone(),
                    config,
                    dir,
                    RunOptions {
                        ideal_perception,
                        ..RunOptions::default()
                    },
                )
                .map(|r| Cell {
                    controller: row.name.clone(),
                    plugin: r.controller.clone(),
                    scenario: job.scenario.name.clone(),
                    condition: condition.name.clone(),
                    mid_max_m: r.summary.mid_max_m,
                    mid_rms_m: r.summary.mid_rms_m,
                    left_road: r.summary.left_road,
                    stopped_at_s: r.stopped_at_s,
                    lost_frames: r.lost_frames,
                    frames: r.summary.frames,
                });
                let n = finished.fetch_add(1, Ordering::Relaxed) + 1;
                if let Ok(c) = &cell {
                    done(c, n, total);
                }
                if let Ok(mut all) = results.lock() {
                    all[i] = Some(cell);
                }
            });
        }
    });
    let results = results
        .into_inner()
        .map_err(|_| "a simulation thread panicked".to_string())?;
    let mut cells = Vec::with_capacity(total);
    for (job, r) in jobs.iter().zip(results) {
        let name = || {
            format!(
                "{} / {}",
                file.controllers[job.row].name, file.conditions[job.condition].name
            )
        };
        match r {
            Some(Ok(c)) => cells.push(c),
            Some(Err(e)) => return Err(format!("{}: {e}", name())),
            None => return Err(format!("{}: did not run", name())),
        }
    }
    Ok(Matrix {
        controllers: file.controllers.iter().map(|r| r.name.clone()).collect(),
        scenarios: bases.iter().map(|s| s.name.clone()).collect(),
        conditions: file.conditions.iter().map(|c| c.name.clone()).collect(),
        cells,
    })
}

impl Cell {
    /// The cell as the table writes it: the midpoint's max error in metres, `OFF` when the
    /// shuttle left the road, `stop` when the loop stopped it.
    #[must_use]
    pub fn text(&self) -> String {
        let mut s = format!("{:.3}", self.mid_max_m);
        if self.left_road {
            s.push_str(" OFF");
        }
        if self.stopped_at_s.is_some() {
            s.push_str(" stop");
        }
        s
    }
}

impl Matrix {
    /// The cell of row `r`, column `c`.
    #[must_use]
    pub fn cell(&self, r: usize, c: usize) -> Option<&Cell> {
        self.cells.get(r * self.conditions.len() + c)
    }

    /// The table: a row per controller (with its scenario), a column per condition, each
    /// cell the midpoint's max cross-track error in metres, `OFF` when a body corner left the
    /// road, `stop` when the loop stopped the shuttle.
    #[must_use]
    pub fn table(&self) -> String {
        let w0 = self
            .controllers
            .iter()
            .map(|n| n.chars().count())
            .chain([10])
            .max()
            .unwrap_or(10);
        let w1 = self
            .scenarios
            .iter()
            .map(|n| n.chars().count())
            .chain([8])
            .max()
            .unwrap_or(8);
        let widths: Vec<usize> = self
            .conditions
            .iter()
            .map(|n| n.chars().count().max(10))
            .collect();
        let mut s = format!(
            "max CTE at the midpoint (m); OFF: left the road, stop: the loop stopped the shuttle\n{:<w0$} {:<w1$} |",
            "controller", "scenario"
        );
        for (c, w) in self.conditions.iter().zip(&widths) {
            s.push_str(&format!(" {c:>w$}"));
        }
        s.push('\n');
        for (r, name) in self.controllers.iter().enumerate() {
            s.push_str(&format!("{name:<w0$} {:<w1$} |", self.scenarios[r]));
            for (c, w) in widths.iter().enumerate() {
                let t = self.cell(r, c).map_or_else(|| "-".into(), Cell::text);
                s.push_str(&format!(" {t:>w$}"));
            }
            s.push('\n');
        }
        s
    }

    /// One line per cell: controller, plugin, scenario, condition, the midpoint's max and RMS
    /// error (m), left the road (0/1), stopped at (s, empty if not), lost frames, frames.
    #[must_use]
    pub fn csv(&self) -> String {
        let mut s = String::from(
            "controller,plugin,scenario,condition,mid_max_m,mid_rms_m,left_road,stopped_at_s,lost_frames,frames\n",
        );
        for c in &self.cells {
            s.push_str(&format!(
                "{},{},{},{},{:.4},{:.4},{},{},{},{}\n",
                c.controller,
                c.plugin,
                c.scenario,
                c.condition,
                c.mid_max_m,
                c.mid_rms_m,
                u8::from(c.left_road),
                c.stopped_at_s
                    .map_or_else(String::new, |t| format!("{t:.2}")),
                c.lost_frames,
                c.frames
            ));
        }
        s
    }

    /// The machine-readable matrix.
    #[must_use]
    pub fn json(&self) -> serde_json::Value {
        serde_json::to_value(self).unwrap_or(serde_json::Value::Null)
    }

    /// A heat map of the matrix: a row per controller, a column per condition, each cell
    /// coloured by the midpoint's max error (the colour bar beside, metres) with its value
    /// written in it, a red frame where the shuttle left the road.
    ///
    /// # Errors
    /// A picture that cannot be written.
    pub fn heat_map(&self, path: &Path) -> Result<()> {
        crate::plot::register_font();
        let err = |message: String| Error::Plot {
            path: path.to_path_buf(),
            message,
        };
        let (rows, cols) = (self.controllers.len() as i32, self.conditions.len() as i32);
        let (cw, ch) = (118i32, 46i32);
        let (left, top) = (230i32, 110i32);
        let bar_x = left + cols * cw + 40;
        let width = (bar_x + 140).max(760) as u32;
        let height = (top + rows * ch + 90) as u32;
        let root = BitMapBackend::new(path, (width, height)).into_drawing_area();
        root.fill(&WHITE).map_err(|e| err(e.to_string()))?;
        let vmax = self
            .cells
            .iter()
            .map(|c| c.mid_max_m)
            .filter(|v| v.is_finite())
            .fold(0.1, f64::max);
        let colour = |v: f64| ViridisRGB::get_color((v / vmax).clamp(0.0, 1.0));
        let text = |s: String, x: i32, y: i32, size: u32, c: &RGBColor| {
            root.draw(&Text::new(
                s,
                (x, y),
                ("sans-serif", size).into_font().color(c),
            ))
            .map_err(|e| err(e.to_string()))
        };
        text(
            "Robustness: max cross-track error at the midpoint (m) per controller and condition"
                .into(),
            16,
            12,
            19,
            &BLACK,
        )?;
        text(
            "each row on its own scenario; red frame: left the road; \"stop\": the loop stopped the shuttle"
                .into(),
            16,
            40,
            14,
            &RGBColor(80, 80, 80),
        )?;
        for (c, name) in self.conditions.iter().enumerate() {
            text(name.clone(), left + c as i32 * cw + 6, top - 26, 14, &BLACK)?;
        }
        for (r, name) in self.controllers.iter().enumerate() {
            let y = top + r as i32 * ch;
            text(name.clone(), 16, y + 8, 15, &BLACK)?;
            text(
                self.scenarios[r].clone(),
                16,
                y + 26,
                12,
                &RGBColor(90, 90, 90),
            )?;
            for c in 0..cols {
                let Some(cell) = self.cell(r, c as usize) else {
                    continue;
                };
                let x = left + c * cw;
                let fill = colour(cell.mid_max_m);
                root.draw(&Rectangle::new(
                    [(x + 2, y + 2), (x + cw - 2, y + ch - 2)],
                    fill.filled(),
                ))
                .map_err(|e| err(e.to_string()))?;
                if cell.left_road {
                    root.draw(&Rectangle::new(
                        [(x + 2, y + 2), (x + cw - 2, y + ch - 2)],
                        RGBColor(220, 20, 20).stroke_width(4),
                    ))
                    .map_err(|e| err(e.to_string()))?;
                }
                // Dark text on the light (yellow) end of the colour map, white on the dark.
                let ink = if cell.mid_max_m / vmax > 0.6 {
                    BLACK
                } else {
                    WHITE
                };
                text(cell.text(), x + 12, y + 14, 15, &ink)?;
            }
        }
        // The colour bar, metres.
        let (b0, b1) = (top, top + rows * ch);
        let n = 100;
        for i in 0..n {
            let ya = b1 - (b1 - b0) * i / n;
            let yb = b1 - (b1 - b0) * (i + 1) / n;
            root.draw(&Rectangle::new(
                [(bar_x, yb), (bar_x + 22, ya)],
                colour(vmax * f64::from(i) / f64::from(n)).filled(),
            ))
            .map_err(|e| err(e.to_string()))?;
        }
        for k in 0..=4 {
            let v = vmax * f64::from(k) / 4.0;
            let y = b1 - (b1 - b0) * k / 4;
            text(format!("{v:.2}"), bar_x + 28, y - 7, 13, &BLACK)?;
        }
        text("max CTE (m)".into(), bar_x - 10, b0 - 26, 13, &BLACK)?;
        root.present().map_err(|e| err(e.to_string()))
    }
}

/// `vpt experiments --robustness FILE`: runs the matrix and writes `robustness.txt`, `.csv`,
/// `.json` and `.png` into the output folder (`out/experiments` by default, beside Table 2's),
/// and the JSON also to `--json` when given. `only` keeps some rows (comma-separated names).
///
/// # Errors
/// A file that does not load, a run that fails, outputs that cannot be written.
pub fn experiments(
    file: &Path,
    only: Option<&str>,
    args: &SimRunArgs,
    out: &mut dyn Write,
) -> Result<ExitCode> {
    let usage = Error::Usage;
    if args.record.is_some() {
        return Err(usage(
            "--record is for Table 2's runs; the robustness matrix records none".into(),
        ));
    }
    let mut f = RobustnessFile::load(file).map_err(usage)?;
    let names: Vec<&str> = f.controllers.iter().map(|r| r.name.as_str()).collect();
    if let Some(wanted) = crate::sim::pick_names(only, &names, "controller", file).map_err(usage)? {
        f.controllers.retain(|r| wanted.contains(&r.name.as_str()));
    }
    let dir = args
        .out
        .clone()
        .unwrap_or_else(|| PathBuf::from("out/experiments"));
    let threads = args
        .jobs
        .unwrap_or_else(|| std::thread::available_parallelism().map_or(1, |n| n.get()));
    let io = |path: &Path| {
        let path = path.to_path_buf();
        move |source: std::io::Error| Error::Io { path, source }
    };
    let t0 = std::time::Instant::now();
    let progress = |c: &Cell, k: usize, n: usize| {
        // Progress only: a closed stderr must not stop the matrix (`eprintln!` would panic).
        let _ = writeln!(
            std::io::stderr(),
            "[{k}/{n}] {} / {}: {}",
            c.controller,
            c.condition,
            c.text()
        );
    };
    let m = run(&f, threads, args.ideal_perception, &progress).map_err(usage)?;
    let wall_s = t0.elapsed().as_secs_f64();
    std::fs::create_dir_all(&dir).map_err(io(&dir))?;
    let table = m.table();
    writeln!(out, "{table}").map_err(Error::stdio)?;
    for (name, text) in [
        ("robustness.txt", table),
        ("robustness.csv", m.csv()),
        ("robustness.json", m.json().to_string() + "\n"),
    ] {
        let p = dir.join(name);
        crate::outputs::write_replacing(&p, text).map_err(io(&p))?;
    }
    if let Some(p) = &args.json {
        crate::outputs::write_replacing(p, m.json().to_string() + "\n").map_err(io(p))?;
    }
    let png = dir.join("robustness.png");
    m.heat_map(&png)?;
    writeln!(
        out,
        "{} runs in {wall_s:.1} s wall ({threads} at a time); table, CSV, JSON and picture in {}",
        m.cells.len(),
        dir.display()
    )
    .map_err(Error::stdio)?;
    Ok(ExitCode::SUCCESS)
}
