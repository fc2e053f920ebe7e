//! `vpt experiments` and `vpt sim`: the virtual park scene through the vehicle's own loop, with
//! a table, a JSON file, per-frame CSVs and pictures.

use std::io::Write;
use std::path::{Path, PathBuf};
use std::process::ExitCode;
use std::sync::atomic::{AtomicUsize, Ordering};
use std::sync::Mutex;

use indicatif::{MultiProgress, ProgressBar, ProgressStyle};
use park_sim::track::Element;
use park_sim::Scenario;
use plotters::prelude::*;

use super::SimRunArgs;
use crate::plugins::ControllerConfig;
use crate::sim::{self, ExperimentFile, PaperFigures, RunOptions, SimRun};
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

fn plot(path: &Path) -> impl Fn(String) -> Error + '_ {
    move |message| Error::Plot {
        path: path.to_path_buf(),
        message,
    }
}

/// One run to make.
struct Job {
    name: String,
    scenario: Scenario,
    controller: ControllerConfig,
    controller_dir: PathBuf,
    paper: Option<PaperFigures>,
}

/// Frames kept as pictures: a few spread over the run.
const KEEP: [u64; 6] = [20, 100, 180, 260, 1200, 2400];

fn run_all(
    vehicle: &Path,
    jobs: Vec<Job>,
    threads: usize,
    ideal: bool,
    record: Option<&Path>,
    online: Option<lane_vision::online::OnlineConfig>,
    full_frames: bool,
) -> Result<Vec<(SimRun, Option<PaperFigures>)>> {
    let multi = MultiProgress::new();
    let style = ProgressStyle::with_template("{prefix:>10} [{bar:40}] {percent:>3}% {elapsed}")
        .map_err(|e| usage(e.to_string()))?
        .progress_chars("=> ");
    let bars: Vec<ProgressBar> = jobs
        .iter()
        .map(|j| {
            let b = multi.add(ProgressBar::new(1000));
            b.set_style(style.clone());
            b.set_prefix(j.name.clone());
            b
        })
        .collect();
    let next = AtomicUsize::new(0);
    let results: Mutex<Vec<Option<std::result::Result<SimRun, String>>>> =
        Mutex::new((0..jobs.len()).map(|_| None).collect());
    std::thread::scope(|s| {
        for _ in 0..threads.clamp(1, jobs.len().max(1)) {
            s.spawn(|| loop {
                let i = next.fetch_add(1, Ordering::Relaxed);
                let Some(job) = jobs.get(i) else { break };
                let bar = bars[i].clone();
                let progress = Box::new(move |f: f64| bar.set_position((f * 1000.0) as u64));
                let r = sim::run(
                    &job.name,
                    vehicle,
                    job.scenario.clone(),
                    &job.controller,
                    &job.controller_dir,
                    RunOptions {
                        pose_rate_hz: None,
                        keep_frames: KEEP.to_vec(),
                        progress: Some(progress),
                        ideal_perception: ideal,
                        record: record.map(|d| d.join(&job.name)),
                        online_calibration: online,
                        full_frames,
                    },
                );
                bars[i].finish();
                if let Ok(mut all) = results.lock() {
                    all[i] = Some(r);
                }
            });
        }
    });
    let _ = multi.clear();
    let results = results
        .into_inner()
        .map_err(|_| usage("a simulation thread panicked"))?;
    jobs.into_iter()
        .zip(results)
        .map(|(j, r)| match r {
            Some(Ok(run)) => Ok((run, j.paper)),
            Some(Err(e)) => Err(usage(format!("{}: {e}", j.name))),
            None => Err(usage(format!("{}: did not run", j.name))),
        })
        .collect()
}

fn write_outputs(
    runs: &[(SimRun, Option<PaperFigures>)],
    groups: &[Vec<usize>],
    dir: &Path,
    json: Option<&Path>,
    fluctuation: bool,
    out: &mut dyn Write,
) -> Result<()> {
    std::fs::create_dir_all(dir).map_err(io(dir))?;
    for (r, _) in runs {
        let sub = dir.join(&r.name);
        std::fs::create_dir_all(&sub).map_err(io(&sub))?;
        let csv = sub.join("frames.csv");
        crate::outputs::write_replacing(&csv, r.csv()).map_err(io(&csv))?;
        trajectory_png(&[r], &sub.join("trajectory.png"))?;
        for (k, img) in &r.kept {
            camera_png(r, *k, img, &sub.join(format!("camera_{k:05}.png")))?;
        }
        if let Some((k, _, img)) = &r.worst {
            camera_png(r, *k, img, &sub.join(format!("camera_worst_{k:05}.png")))?;
        }
    }
    for g in groups {
        let members: Vec<&SimRun> = g.iter().map(|&i| &runs[i].0).collect();
        let names: Vec<&str> = members.iter().map(|r| r.name.as_str()).collect();
        let stem = names.join("_vs_");
        trajectory_png(&members, &dir.join(format!("trajectory_{stem}.png")))?;
        steering_png(&members, &dir.join(format!("steering_{stem}.png")))?;
    }
    let table = sim::table(runs);
    writeln!(out, "{table}").map_err(io(Path::new("stdout")))?;
    for (r, _) in runs.iter().filter(|(r, _)| r.decode_errors > 0) {
        writeln!(
            out,
            "warning: {}: {} steering frames did not decode at the simulated actuator",
            r.name, r.decode_errors
        )
        .map_err(io(Path::new("stdout")))?;
    }
    let table_file = dir.join("table.txt");
    crate::outputs::write_replacing(&table_file, &table).map_err(io(&table_file))?;
    if fluctuation {
        let table = sim::fluctuation_table(runs);
        writeln!(
            out,
            "steering fluctuation (the paper's first claim):\n{table}"
        )
        .map_err(io(Path::new("stdout")))?;
        let file = dir.join("fluctuation.txt");
        crate::outputs::write_replacing(&file, &table).map_err(io(&file))?;
    }
    if let Some(path) = json {
        let mut text = String::new();
        for (r, p) in runs {
            text.push_str(&r.json(p.as_ref()).to_string());
            text.push('\n');
        }
        crate::outputs::write_replacing(path, text).map_err(io(path))?;
    }
    writeln!(out, "per-frame CSVs and pictures in {}", dir.display())
        .map_err(io(Path::new("stdout")))?;
    Ok(())
}

/// Runs the jobs and writes what they give.
fn finish(
    vehicle: &Path,
    jobs: Vec<Job>,
    groups: &[Vec<usize>],
    args: &SimRunArgs,
    default_dir: &str,
    fluctuation: bool,
    out: &mut dyn Write,
) -> Result<ExitCode> {
    let dir = args
        .out
        .clone()
        .unwrap_or_else(|| PathBuf::from(default_dir));
    let threads = args
        .jobs
        .unwrap_or_else(|| std::thread::available_parallelism().map_or(1, |n| n.get()));
    // A shard runs its slice and writes it for `vpt merge` (crate::shard).
    let total = jobs.len();
    let (indices, jobs): (Vec<usize>, Vec<Job>) = match args.shard {
        Some(s) => s.select(jobs).into_iter().unzip(),
        None => ((0..total).collect(), jobs),
    };
    if args.shard.is_some() && args.json.is_none() {
        return Err(usage(
            "--shard writes its runs' results to --json FILE: name it",
        ));
    }
    let mut jobs = jobs;
    if let Some(error_deg) = args.camera_pitch_error_deg {
        for j in &mut jobs {
            j.scenario.vehicle.camera_pitch_error_deg = error_deg;
            j.scenario
                .validate()
                .map_err(|e| usage(format!("--camera-pitch-error-deg: {e}")))?;
        }
    }
    let runs = run_all(
        vehicle,
        jobs,
        threads,
        args.ideal_perception,
        args.record.as_deref(),
        args.online_calibration
            .then(lane_vision::online::OnlineConfig::default),
        args.full_frames,
    )?;
    if let (Some(shard), Some(json)) = (args.shard, &args.json) {
        write_outputs(&runs, &[], &dir, None, fluctuation, out)?;
        let lines: Vec<(usize, serde_json::Value)> = indices
            .iter()
            .zip(&runs)
            .map(|(i, (r, p))| (*i, r.json(p.as_ref())))
            .collect();
        crate::outputs::write_replacing(json, shard.file("sweep", total, &lines))
            .map_err(io(json))?;
        writeln!(
            out,
            "shard {shard}: {} of {total} runs into {}",
            lines.len(),
            json.display()
        )
        .map_err(Error::stdio)?;
        return Ok(ExitCode::SUCCESS);
    }
    write_outputs(&runs, groups, &dir, args.json.as_deref(), fluctuation, out)?;
    for (r, _) in &runs {
        if let Some(est) = &r.online {
            writeln!(out, "{}: {}", r.name, est.summary()).map_err(Error::stdio)?;
        }
        if let Some(line) = &r.recorded {
            writeln!(out, "{}: {line}", r.name).map_err(Error::stdio)?;
        }
    }
    Ok(ExitCode::SUCCESS)
}

/// `vpt experiments`: the experiments of an experiments file (Table 2 by default).
///
/// # Errors
/// A file that does not load, a run that fails, outputs that cannot be written.
pub fn experiments(
    file: &Path,
    only: Option<&str>,
    args: &SimRunArgs,
    out: &mut dyn Write,
) -> Result<ExitCode> {
    let f = ExperimentFile::load(file).map_err(usage)?;
    let names: Vec<&str> = f.experiments.iter().map(|e| e.name.as_str()).collect();
    let wanted = sim::pick_names(only, &names, "experiment", file).map_err(usage)?;
    let mut list = Vec::new();
    for e in &f.experiments {
        if wanted
            .as_ref()
            .is_some_and(|w| !w.contains(&e.name.as_str()))
        {
            continue;
        }
        list.push(Job {
            name: e.name.clone(),
            scenario: Scenario::load(&e.scenario).map_err(|x| usage(x.to_string()))?,
            controller: sim::load_controller(&e.controller).map_err(usage)?,
            controller_dir: e
                .controller
                .parent()
                .unwrap_or(Path::new("."))
                .to_path_buf(),
            paper: e.paper,
        });
    }
    // Pictures compare runs on the same scenario, as the paper's figures do.
    let mut groups: Vec<Vec<usize>> = Vec::new();
    for (i, j) in list.iter().enumerate() {
        match groups
            .iter_mut()
            .find(|g| list[g[0]].scenario.track == j.scenario.track)
        {
            Some(g) => g.push(i),
            None => groups.push(vec![i]),
        }
    }
    groups.retain(|g| g.len() > 1);
    finish(
        &f.vehicle,
        list,
        &groups,
        args,
        "out/experiments",
        f.fluctuation_table,
        out,
    )
}

/// `vpt sim`: one scenario with one controller, or a sweep of one parameter.
///
/// # Errors
/// A file that does not load, a bad sweep, a run that fails, unwritable outputs.
pub fn sim(
    scenario: &Path,
    controller: &Path,
    vehicle: &Path,
    sweep: Option<&str>,
    args: &SimRunArgs,
    out: &mut dyn Write,
) -> Result<ExitCode> {
    // Outputs never land on the files the run reads (`--json` naming the scenario replaced it).
    if let Some(json) = &args.json {
        crate::outputs::refuse_inputs(
            json,
            "--json",
            &[
                (scenario, "the scenario"),
                (controller, "the controller file"),
                (vehicle, "the vehicle file"),
            ],
        )
        .map_err(usage)?;
    }
    let base = Scenario::load(scenario).map_err(|e| usage(e.to_string()))?;
    let config = sim::load_controller(controller).map_err(usage)?;
    let controller_dir = controller.parent().unwrap_or(Path::new(".")).to_path_buf();
    let mut list = Vec::new();
    match sweep {
        None => list.push(Job {
            name: base.name.clone(),
            scenario: base,
            controller: config,
            controller_dir,
            paper: None,
        }),
        Some(spec) => {
            let (param, values) = spec.split_once('=').ok_or_else(|| {
                usage("--sweep wants PARAM=V1,V2,... (kp, ki, kd, speed, radius, lookahead)")
            })?;
            for v in values.split(',') {
                let value: f64 = v
                    .trim()
                    .parse()
                    .map_err(|_| usage(format!("--sweep: {v:?} is not a number")))?;
                let (s, c) = with_parameter(&base, &config, param.trim(), value)?;
                list.push(Job {
                    name: format!("{}={value}", param.trim()),
                    scenario: s,
                    controller: c,
                    controller_dir: controller_dir.clone(),
                    paper: None,
                });
            }
        }
    }
    let groups = if list.len() > 1 {
        vec![(0..list.len()).collect()]
    } else {
        Vec::new()
    };
    finish(vehicle, list, &groups, args, "out/sim", false, out)
}

/// The scenario and controller with one parameter set.
fn with_parameter(
    scenario: &Scenario,
    controller: &ControllerConfig,
    param: &str,
    value: f64,
) -> Result<(Scenario, ControllerConfig)> {
    let mut s = scenario.clone();
    let mut c = controller.clone();
    let pid = match &mut c {
        ControllerConfig::FuzzyPid(f) => Some(&mut f.pid),
        ControllerConfig::Pid(p) => Some(&mut p.pid),
        _ => None,
    };
    match (param, pid) {
        ("kp", Some(p)) => p.kp = value,
        ("ki", Some(p)) => p.ki = value,
        ("kd", Some(p)) => p.kd = value,
        ("kp" | "ki" | "kd", None) => {
            return Err(usage(format!("--sweep {param}: the controller has no PID")))
        }
        ("speed", _) => s.speed_kmh = value,
        ("lookahead", _) => match &mut c {
            ControllerConfig::PurePursuit(pp) => {
                pp.lookahead = crate::plugins::pure_pursuit::Lookahead::Fixed(value);
            }
            _ => {
                return Err(usage(
                    "--sweep lookahead: the controller is not PurePursuit",
                ))
            }
        },
        ("radius", _) => {
            let mut track = park_sim::Track::load(&s.track)
                .map_err(|e| usage(e.to_string()))?
                .config()
                .clone();
            if track.closed {
                return Err(usage(
                    "--sweep radius: only open tracks (a loop would no longer close)",
                ));
            }
            for e in &mut track.elements {
                if let Element::Arc { radius_m, .. } = e {
                    *radius_m = value;
                }
            }
            let text = ron::ser::to_string_pretty(&track, ron::ser::PrettyConfig::default())
                .map_err(|e| usage(e.to_string()))?;
            let file = std::env::temp_dir().join(format!(
                "vpt-sweep-radius-{}-{value}.ron",
                std::process::id()
            ));
            crate::outputs::write_replacing(&file, text).map_err(io(&file))?;
            s.track = file;
        }
        (other, _) => {
            return Err(usage(format!(
                "--sweep {other}: not a parameter (kp, ki, kd, speed, radius, lookahead)"
            )))
        }
    }
    s.validate().map_err(usage)?;
    Ok((s, c))
}

const RUN_COLOURS: [RGBColor; 4] = [
    RGBColor(27, 158, 119),
    RGBColor(55, 90, 200),
    RGBColor(217, 95, 2),
    RGBColor(150, 50, 150),
];

/// A legend beside a plot (never over its data): a line of each entry's colour and its name.
fn side_legend<DB: DrawingBackend>(
    area: &DrawingArea<DB, plotters::coord::Shift>,
    entries: &[(String, RGBColor)],
    err: &dyn Fn(String) -> Error,
) -> Result<()> {
    for (k, (name, colour)) in entries.iter().enumerate() {
        let y = 20 + 26 * k as i32;
        area.draw(&PathElement::new(
            vec![(8, y), (36, y)],
            colour.stroke_width(6),
        ))
        .map_err(|e| err(e.to_string()))?;
        area.draw(&Text::new(name.clone(), (44, y - 8), ("sans-serif", 15)))
            .map_err(|e| err(e.to_string()))?;
    }
    Ok(())
}

/// Each run's midpoint path (front axle + 1 m along the heading) with its error, metres.
fn midpoint_path(r: &SimRun) -> Vec<(f64, f64, f64)> {
    r.samples
        .iter()
        .map(|s| {
            let (sy, cy) = s.yaw_deg.to_radians().sin_cos();
            (s.x_m + cy, s.y_m + sy, s.mid_m)
        })
        .collect()
}

/// The trajectories over the track: each run's path in its own colour with its error along it
/// (a colour bar in metres), a zoom on the place of the largest error, and the legend beside.
fn trajectory_png(runs: &[&SimRun], path: &Path) -> Result<()> {
    crate::plot::register_font();
    let err = plot(path);
    let track = &runs[0].track_geometry;
    let centre = track.polyline(0.5);
    let half = track.config().road_width_m / 2.0;
    let edge = |side: f64| -> Vec<(f64, f64)> {
        (0..centre.len())
            .map(|i| {
                let (x, y, h) =
                    track.pose_at(track.length_m() * i as f64 / (centre.len() - 1) as f64);
                (x - side * h.sin(), y + side * h.cos())
            })
            .collect()
    };
    let edges = [edge(-half), edge(half)];
    let (mut x0, mut x1, mut y0, mut y1) = (f64::MAX, f64::MIN, f64::MAX, f64::MIN);
    for &(x, y) in &centre {
        x0 = x0.min(x);
        x1 = x1.max(x);
        y0 = y0.min(y);
        y1 = y1.max(y);
    }
    let m = 4.0;
    let (x0, x1, y0, y1) = (x0 - m, x1 + m, y0 - m, y1 + m);
    let plot_w = 900u32;
    let plot_h = ((f64::from(plot_w) * (y1 - y0) / (x1 - x0)) as u32).clamp(420, 1400);
    let side_w = 400u32;
    let root = BitMapBackend::new(path, (plot_w + 40 + side_w, plot_h + 60)).into_drawing_area();
    root.fill(&WHITE).map_err(|e| err(e.to_string()))?;
    let (main, side) = root.split_horizontally(plot_w + 40);
    let (zoom_area, lower) = side.split_vertically(side_w);
    let (legend_area, bar) = lower.split_horizontally(side_w - 130);
    let vmax = runs
        .iter()
        .map(|r| r.summary.mid_max_m)
        .fold(0.05, f64::max);
    let colour = |e: f64| {
        let t = (e.abs() / vmax).clamp(0.0, 1.0);
        ViridisRGB::get_color(t)
    };
    let paths: Vec<Vec<(f64, f64, f64)>> = runs.iter().map(|r| midpoint_path(r)).collect();
    // Draws the track and every run into a chart over the given ranges.
    let draw = |area: &DrawingArea<BitMapBackend, plotters::coord::Shift>,
                caption: String,
                (xa, xb, ya, yb): (f64, f64, f64, f64),
                with_error: bool|
     -> Result<()> {
        let mut chart = ChartBuilder::on(area)
            .caption(caption, ("sans-serif", 17))
            .margin(8)
            .x_label_area_size(34)
            .y_label_area_size(44)
            .build_cartesian_2d(xa..xb, ya..yb)
            .map_err(|e| err(e.to_string()))?;
        chart
            .configure_mesh()
            .x_desc("x (m)")
            .y_desc("y (m)")
            .light_line_style(WHITE)
            .draw()
            .map_err(|e| err(e.to_string()))?;
        for e in &edges {
            chart
                .draw_series(LineSeries::new(
                    e.clone(),
                    RGBColor(120, 120, 120).stroke_width(1),
                ))
                .map_err(|e| err(e.to_string()))?;
        }
        chart
            .draw_series(LineSeries::new(
                centre.clone(),
                RGBColor(190, 190, 190).stroke_width(1),
            ))
            .map_err(|e| err(e.to_string()))?;
        for (k, pts) in paths.iter().enumerate() {
            // The run's own colour edges its path, so that overlapping runs stay apart; the
            // error's colour runs along its middle.
            let own = RUN_COLOURS[k % 4];
            chart
                .draw_series(LineSeries::new(
                    pts.iter().map(|p| (p.0, p.1)),
                    own.stroke_width(if with_error { 7 } else { 3 }),
                ))
                .map_err(|e| err(e.to_string()))?;
            if with_error {
                chart
                    .draw_series(pts.windows(2).map(|w| {
                        PathElement::new(
                            vec![(w[0].0, w[0].1), (w[1].0, w[1].1)],
                            colour(w[1].2).stroke_width(3),
                        )
                    }))
                    .map_err(|e| err(e.to_string()))?;
            }
        }
        Ok(())
    };
    draw(
        &main,
        format!(
            "{}: midpoint paths, coloured by |cross-track error|",
            runs.iter()
                .map(|r| r.name.as_str())
                .collect::<Vec<_>>()
                .join(" vs ")
        ),
        (x0, x1, y0, y1),
        true,
    )?;
    // The zoom: 12 m around the largest error of any run.
    let worst = paths
        .iter()
        .flatten()
        .copied()
        .filter(|p| p.2.is_finite())
        .max_by(|a, b| a.2.abs().total_cmp(&b.2.abs()))
        .unwrap_or((0.0, 0.0, 0.0));
    let z = 6.0;
    draw(
        &zoom_area,
        format!(
            "zoom: 12 m around the largest error ({:.2} m)",
            worst.2.abs()
        ),
        (worst.0 - z, worst.0 + z, worst.1 - z, worst.1 + z),
        false,
    )?;
    let entries: Vec<(String, RGBColor)> = runs
        .iter()
        .enumerate()
        .map(|(k, r)| {
            (
                format!(
                    "{} ({}), max {:.2} m",
                    r.name, r.controller, r.summary.mid_max_m
                ),
                RUN_COLOURS[k % 4],
            )
        })
        .collect();
    side_legend(&legend_area.margin(20, 0, 0, 0), &entries, &err)?;
    let mut cb = ChartBuilder::on(&bar)
        .margin_top(20)
        .margin_bottom(40)
        .margin_right(30)
        .y_label_area_size(70)
        .build_cartesian_2d(0.0..1.0, 0.0..vmax)
        .map_err(|e| err(e.to_string()))?;
    cb.configure_mesh()
        .disable_x_mesh()
        .disable_x_axis()
        .y_label_style(("sans-serif", 14))
        .axis_desc_style(("sans-serif", 14))
        .y_desc("|error| (m)")
        .draw()
        .map_err(|e| err(e.to_string()))?;
    let n = 100;
    cb.draw_series((0..n).map(|i| {
        let a = vmax * f64::from(i) / f64::from(n);
        let b = vmax * f64::from(i + 1) / f64::from(n);
        Rectangle::new([(0.0, a), (1.0, b)], colour(a).filled())
    }))
    .map_err(|e| err(e.to_string()))?;
    root.present().map_err(|e| err(e.to_string()))
}

/// The commanded road-wheel angle over simulated time, seconds, for the runs compared (as the
/// paper's Figure 6), with the legend beside.
fn steering_png(runs: &[&SimRun], path: &Path) -> Result<()> {
    crate::plot::register_font();
    let err = plot(path);
    let root = BitMapBackend::new(path, (1240, 420)).into_drawing_area();
    root.fill(&WHITE).map_err(|e| err(e.to_string()))?;
    let (main, legend) = root.split_horizontally(1000);
    let series: Vec<Vec<(f64, f64)>> = runs
        .iter()
        .map(|r| {
            r.samples
                .iter()
                .zip(&r.records)
                .map(|(s, x)| (s.time_s, x.command_deg))
                .collect()
        })
        .collect();
    let t_end = series
        .iter()
        .filter_map(|s| s.last().map(|p| p.0))
        .fold(1.0, f64::max);
    let lim = series
        .iter()
        .flatten()
        .map(|p| p.1.abs())
        .fold(1.0, f64::max)
        * 1.1;
    let mut chart = ChartBuilder::on(&main)
        .caption("steering command", ("sans-serif", 18))
        .margin(10)
        .x_label_area_size(35)
        .y_label_area_size(50)
        .build_cartesian_2d(0.0..t_end, -lim..lim)
        .map_err(|e| err(e.to_string()))?;
    chart
        .configure_mesh()
        .x_desc("time (s)")
        .y_desc("road-wheel angle (deg, > 0 left)")
        .draw()
        .map_err(|e| err(e.to_string()))?;
    for (k, s) in series.iter().enumerate() {
        chart
            .draw_series(LineSeries::new(
                s.iter().copied(),
                RUN_COLOURS[k % 4].stroke_width(2),
            ))
            .map_err(|e| err(e.to_string()))?;
    }
    let entries: Vec<(String, RGBColor)> = runs
        .iter()
        .enumerate()
        .map(|(k, r)| {
            (
                format!(
                    "{} ({}), fluct. {:.3} deg",
                    r.name, r.controller, r.summary.steer_fluctuation_deg
                ),
                RUN_COLOURS[k % 4],
            )
        })
        .collect();
    side_legend(&legend.margin(40, 0, 0, 0), &entries, &err)?;
    root.present().map_err(|e| err(e.to_string()))
}

/// A camera frame at twice its size with the tracked line as measured (EOD, EOA and curvature
/// at the far point, extended over the bird's-eye view's range) drawn over it.
fn camera_png(run: &SimRun, k: u64, img: &lane_vision::image::Rgb, path: &Path) -> Result<()> {
    crate::plot::register_font();
    let err = plot(path);
    let scale = 2usize;
    let (w, h) = (img.width * scale, img.height * scale);
    let mut buf = vec![0u8; w * h * 3];
    for y in 0..h {
        for x in 0..w {
            let s = 3 * ((y / scale) * img.width + x / scale);
            buf[3 * (y * w + x)..3 * (y * w + x) + 3].copy_from_slice(&img.data[s..s + 3]);
        }
    }
    {
        let root = BitMapBackend::with_buffer(&mut buf, (w as u32, h as u32)).into_drawing_area();
        let m = run.records.get(k as usize).and_then(|r| r.measurement);
        let text = match m {
            Some(m) if !m.lost => {
                let yf = run.far_point_m;
                let (t, c) = (m.eoa_deg.to_radians().tan(), m.curvature_per_m);
                let pts: Vec<(i32, i32)> = (0..=50)
                    .filter_map(|i| {
                        let (near, far) = run.view_m;
                        let y = near + (far - near) * f64::from(i) / 50.0;
                        let dy = y - yf;
                        let x = m.eod_m + t * dy + 0.5 * c * dy * dy;
                        run.camera
                            .ground_to_pixel(x, y)
                            .map(|(u, v)| ((u * scale as f64) as i32, (v * scale as f64) as i32))
                    })
                    .collect();
                root.draw(&PathElement::new(pts, YELLOW.stroke_width(2)))
                    .map_err(|e| err(e.to_string()))?;
                // The far point, where EOD and EOA were read.
                if let Some((u, v)) = run.camera.ground_to_pixel(m.eod_m, yf) {
                    root.draw(&Circle::new(
                        ((u * scale as f64) as i32, (v * scale as f64) as i32),
                        7,
                        CYAN.stroke_width(2),
                    ))
                    .map_err(|e| err(e.to_string()))?;
                }
                format!(
                    "frame {k}  EOD {:+.3} m  EOA {:+.2} deg  confidence {:.2}",
                    m.eod_m, m.eoa_deg, m.confidence
                )
            }
            _ => format!("frame {k}  lane lost"),
        };
        let font = ("sans-serif", 16).into_font().color(&YELLOW);
        root.draw(&Text::new(text, (6, 6), font.clone()))
            .map_err(|e| err(e.to_string()))?;
        // A metre on the ground, across the view half way along it.
        let near = 0.5 * (run.view_m.0 + run.view_m.1);
        if let (Some(a), Some(b)) = (
            run.camera.ground_to_pixel(-0.5, near),
            run.camera.ground_to_pixel(0.5, near),
        ) {
            let at = |p: (f64, f64)| ((p.0 * scale as f64) as i32, (p.1 * scale as f64) as i32);
            let (a, b) = (at(a), at(b));
            root.draw(&PathElement::new(vec![a, b], WHITE.stroke_width(3)))
                .map_err(|e| err(e.to_string()))?;
            root.draw(&Text::new(
                format!("1 m at {near:.1} m"),
                (b.0 + 6, b.1 - 8),
                ("sans-serif", 15).into_font().color(&WHITE),
            ))
            .map_err(|e| err(e.to_string()))?;
        }
        for (i, (label, colour)) in [
            ("measured line (EOD, EOA, curvature)", YELLOW),
            ("far point", CYAN),
            ("1 m on the ground", WHITE),
        ]
        .into_iter()
        .enumerate()
        {
            let y = 30 + 18 * i as i32;
            root.draw(&Rectangle::new([(8, y + 4), (20, y + 12)], colour.filled()))
                .map_err(|e| err(e.to_string()))?;
            root.draw(&Text::new(
                label,
                (26, y),
                ("sans-serif", 15).into_font().color(&colour),
            ))
            .map_err(|e| err(e.to_string()))?;
        }
        root.present().map_err(|e| err(e.to_string()))?;
    }
    lane_vision::image::Rgb {
        width: w,
        height: h,
        data: buf,
    }
    .save_png(path)
    .map_err(|e| usage(e.to_string()))
}
