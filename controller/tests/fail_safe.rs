//! The vehicle loop fails safe: each fault of issue 14 that the controller crate owns, as a
//! test that failed before the supervisor, the validation and the signal handling existed.

use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};
use std::sync::atomic::AtomicBool;
use std::sync::Arc;
use std::time::{Duration, Instant};

use controller::can::sink::MemorySink;
use controller::can::{CanFrame, FrameSpec};
use controller::plugins::fuzzy_pid::{vehicle_check, FuzzyPid};
use controller::plugins::Plugin;
use controller::run::{FrameSource, Loop, Pace, RunSummary, VehicleConfig};
use controller::supervisor::Supervisor;
use lane_vision::image::Rgb;
use lane_vision::synthetic::draw_lines;
use lane_vision::Camera;

const CONFIG: &str = "configs/vehicle.ron";

fn camera() -> Camera {
    Camera::from_ron(
        &std::fs::read_to_string("../lane-vision/cameras/shuttle.ron").expect("camera"),
        "shuttle.ron",
    )
    .expect("camera")
}

fn temp_dir(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("vpt-failsafe-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).expect("temp dir");
    dir
}

fn vehicle_text() -> String {
    std::fs::read_to_string(CONFIG).expect("vehicle.ron")
}

fn park() -> String {
    std::fs::read_to_string("../rulesets/park.ron").expect("park.ron")
}

/// park.ron with every cell of its table empty but one (EOA PB and EOD PB): no rule fires
/// near the centre of the universe.
fn park_with_one_rule() -> String {
    let text = park();
    let start = text.find("            cells: [").expect("cells");
    let end = start + text[start..].find("            ],").expect("end of cells");
    let mut cells = String::from("            cells: [\n");
    for row in ["NB", "NM", "NS", "ZO", "PS", "PM", "PB"] {
        let last = if row == "PB" { "\"PBX\"" } else { "\"-\"" };
        cells.push_str(&format!(
            "                (\"{row}\", [\"-\", \"-\", \"-\", \"-\", \"-\", \"-\", {last}]),\n"
        ));
    }
    format!("{}{cells}{}", &text[..start], &text[end..])
}

/// Frames from memory, each read taking `read` (a camera's transfer and decode).
struct Frames {
    frames: Vec<Rgb>,
    next: usize,
    read: Duration,
}

impl FrameSource for Frames {
    fn next_frame(&mut self) -> Option<Result<Rgb, String>> {
        std::thread::sleep(self.read);
        let f = self.frames.get(self.next).cloned();
        self.next += 1;
        f.map(Ok)
    }
}

fn run_loop(
    frames: Vec<Rgb>,
    read: Duration,
    pace: Pace,
    edit: impl FnOnce(&mut VehicleConfig),
    controller: Option<Box<dyn controller::plugins::LateralController>>,
) -> (RunSummary, Vec<CanFrame>, FrameSpec) {
    let mut cfg = VehicleConfig::from_ron(&vehicle_text(), Path::new(CONFIG)).expect("parses");
    edit(&mut cfg);
    let parts = cfg.assemble(Path::new("configs")).expect("assembles");
    let mut sink = MemorySink::default();
    let mut log = |_: &str| {};
    let limits = parts.config.steering;
    let spec = parts.frame.clone();
    let summary = Loop {
        pipeline: parts.pipeline,
        controller: controller.unwrap_or(parts.controller),
        supervisor: Supervisor::new(limits, parts.config.loop_config.lost_hold_frames),
        frame: parts.frame,
        command: parts.config.can.clone(),
        sink: &mut sink,
        config: parts.config.loop_config,
        watcher: None,
        log: &mut log,
        pace,
    }
    .run(
        &mut Frames {
            frames,
            next: 0,
            read,
        },
        &AtomicBool::new(false),
    );
    (summary, sink.frames, spec)
}

fn angle_and_stop(spec: &FrameSpec, f: &CanFrame) -> (f64, f64) {
    let d = spec.decode(f).expect("decodes");
    (
        d.get("STEER_ANGLE_CMD").expect("angle"),
        d.get("STOP_REQUEST").expect("stop"),
    )
}

// Case 4: a ruleset under which no rule fires for the current inputs.

#[test]
fn a_ruleset_with_uncovered_inputs_is_refused_for_the_vehicle() {
    let dir = temp_dir("coverage");
    let file = dir.join("one-rule.ron");
    std::fs::write(&file, park_with_one_rule()).expect("writes");
    let loaded = fuzzy_engine::load_path(&file).expect("loads: it is a valid fuzzy system");
    let e = vehicle_check(&loaded).expect_err("not for the vehicle");
    assert!(
        e.contains("no rule fires at") && e.contains("CTE has no default"),
        "{e}"
    );
    assert!(e.starts_with(&file.display().to_string()), "{e}");
    let config = controller::plugins::fuzzy_pid::FuzzyPidConfig {
        ruleset: file.clone(),
        pid: controller::pid::PidConfig {
            kp: 10.0,
            ki: 14.0,
            kd: 1.0,
            form: controller::pid::PidForm::Literal,
            max_deg: 35.0,
            max_rate_deg_s: None,
        },
        feed_forward: false,
        wheelbase_m: 2.0,
    };
    assert!(FuzzyPid::from_config(&config, Path::new(".")).is_err());
    // The shipped ruleset covers its universe.
    let park = fuzzy_engine::load_path(Path::new("../rulesets/park.ron")).expect("park.ron");
    vehicle_check(&park).expect("park.ron is fit for the vehicle");
}

#[test]
fn a_controller_that_keeps_failing_ends_in_straight_wheels_with_the_stop_request() {
    // Built around the vehicle check, as a plugin of someone else's might be: every frame's
    // evaluation fails ("no rule fired"); the old loop held the last angle for ever.
    let dir = temp_dir("norule");
    let file = dir.join("one-rule.ron");
    std::fs::write(&file, park_with_one_rule()).expect("writes");
    let engine = fuzzy_engine::load_path(&file).expect("loads").engine;
    let pid = controller::pid::PidConfig {
        kp: 10.0,
        ki: 14.0,
        kd: 1.0,
        form: controller::pid::PidForm::Literal,
        max_deg: 35.0,
        max_rate_deg_s: None,
    };
    let failing = Box::new(FuzzyPid::new(engine, pid, false, 2.0).expect("controller"));
    let img = draw_lines(&camera(), &|_| vec![0.3]);
    let (summary, sent, spec) = run_loop(
        vec![img; 12],
        Duration::ZERO,
        Pace::None,
        |c| c.loop_config.lost_hold_frames = 3,
        Some(failing),
    );
    assert_eq!(summary.faults.controller, 12);
    for (k, f) in sent.iter().enumerate().take(3) {
        assert_eq!(angle_and_stop(&spec, f).1, 0.0, "frame {k} holds");
    }
    for (k, f) in sent.iter().enumerate().skip(3) {
        assert_eq!(angle_and_stop(&spec, f).1, 1.0, "frame {k} stops");
    }
    assert_eq!(summary.stop_frames(), 9);
    assert_eq!(
        angle_and_stop(&spec, sent.last().expect("final")),
        (0.0, 1.0)
    );
}

// Case 5: a ruleset with two outputs, or another output than CTE.

#[test]
fn a_ruleset_must_have_exactly_the_output_cte() {
    let dir = temp_dir("outputs");
    let renamed = park()
        .replacen("name: \"CTE\"", "name: \"X\"", 1)
        .replace("output: \"CTE\"", "output: \"X\"");
    let text = park();
    let start = text.find("    outputs: [\n").expect("outputs") + "    outputs: [\n".len();
    let end = start + text[start..].find("\n    ],\n").expect("end of outputs");
    let second = text[start..end].replacen("name: \"CTE\"", "name: \"X\"", 1);
    let two = format!("{}{second}\n{}", &text[..start], &text[start..]);
    // The second output concluded by a copy of the table, so that the system is valid.
    let table = two.find("        Table(").expect("table");
    let table_end =
        table + two[table..].find("\n        ),\n").expect("end") + "\n        ),\n".len();
    let copy = two[table..table_end].replace("output: \"CTE\"", "output: \"X\"");
    let two = format!("{}{copy}{}", &two[..table], &two[table..]);
    for (name, body, expect) in [
        ("renamed.ron", renamed, "(it has: X)"),
        ("two.ron", two, "(it has: X, CTE)"),
    ] {
        let file = dir.join(name);
        std::fs::write(&file, body).expect("writes");
        let loaded = fuzzy_engine::load_path(&file)
            .unwrap_or_else(|e| panic!("{name} should load as a fuzzy system: {e}"));
        let e = vehicle_check(&loaded).expect_err("refused");
        assert!(
            e.contains("must have exactly one output, CTE") && e.contains(expect),
            "{name}: {e}"
        );
    }
}

// Case 6: vehicle.ron values.

#[test]
fn vehicle_values_are_validated_with_their_position() {
    let good = vehicle_text();
    VehicleConfig::from_ron(&good, Path::new(CONFIG)).expect("the shipped file is valid");
    for (from, to, field) in [
        ("rate_hz: 20.0", "rate_hz: 0.0", "loop.rate_hz"),
        ("rate_hz: 20.0", "rate_hz: 1e-300", "loop.rate_hz"),
        ("rate_hz: 20.0", "rate_hz: -5.0", "loop.rate_hz"),
        ("speed_mps: 2.78", "speed_mps: NaN", "loop.speed_mps"),
        (
            "speed_mps: 2.78",
            "speed_mps: 2.78, min_confidence: 1.5",
            "loop.min_confidence",
        ),
        (
            "speed_mps: 2.78",
            "speed_mps: 2.78, min_confidence: NaN",
            "loop.min_confidence",
        ),
        (
            "max_road_wheel_deg: 35.0",
            "max_road_wheel_deg: -35.0",
            "steering.max_road_wheel_deg",
        ),
        (
            "max_road_wheel_deg: 35.0",
            "max_road_wheel_deg: NaN",
            "steering.max_road_wheel_deg",
        ),
        (
            "max_rate_deg_s: 30.0",
            "max_rate_deg_s: 0.0",
            "steering.max_rate_deg_s",
        ),
        (
            "steering_ratio: 16.0",
            "steering_ratio: -16.0",
            "steering.steering_ratio",
        ),
        (
            "steering_ratio: 16.0",
            "steering_ratio: NaN",
            "steering.steering_ratio",
        ),
        (
            "steering_ratio: 16.0",
            "steering_ratio: 0.0",
            "steering.steering_ratio",
        ),
        (
            "angle: SteeringWheel,",
            "angle: SteeringWheel, degrees_per_unit: -1.0,",
            "can.degrees_per_unit",
        ),
        (
            "(\"STOP_REQUEST\", 0.0, 1.0)",
            "(\"STOP_REQUEST\", 1.0, 1.0)",
            "can.stop_signal",
        ),
        ("kp: 4.22", "kp: inf", "controller.pid"),
    ] {
        let bad = good.replacen(from, to, 1);
        assert_ne!(bad, good, "{from}");
        let e = VehicleConfig::from_ron(&bad, Path::new(CONFIG)).expect_err(to);
        let key = field.rsplit('.').next().expect("key");
        let line = bad
            .lines()
            .position(|l| l.contains(&format!("{key}:")))
            .expect("line")
            + 1;
        assert!(
            e.starts_with(&format!("{CONFIG}:{line}:")) && e.contains(field),
            "{to}: {e} (expected line {line})"
        );
    }
}

// Case 7: a frame description whose signals overlap.

#[test]
fn overlapping_signals_are_refused() {
    let text = std::fs::read_to_string("frames/park_steering.ron").expect("frame");
    FrameSpec::from_ron(&text).expect("the shipped frame is valid");
    let bad = text.replace(
        "(name: \"STOP_REQUEST\", start_bit: 17,",
        "(name: \"STOP_REQUEST\", start_bit: 15,",
    );
    let e = FrameSpec::from_ron(&bad).expect_err("overlap");
    assert!(
        e.to_string()
            .contains("signals STEER_ANGLE_CMD and STOP_REQUEST overlap at bit 15"),
        "{e}"
    );
    let twice = text.replace("(name: \"STEER_REQUEST\",", "(name: \"STOP_REQUEST\",");
    let e = FrameSpec::from_ron(&twice).expect_err("twice");
    assert!(e.to_string().contains("described twice"), "{e}");
}

// Case 10: the loop holds its rate with the read inside the period.

#[test]
fn a_slow_read_stays_inside_the_period() {
    let img = draw_lines(&camera(), &|_| vec![0.2]);
    // 20 ms to read a frame at 20 Hz: the old loop slept a whole period after the read
    // (70 ms a frame, 14 Hz) and counted no deadline miss.
    let (summary, sent, _) = run_loop(
        vec![img; 30],
        Duration::from_millis(20),
        Pace::Rate,
        |_| {},
        None,
    );
    assert_eq!(sent.len(), 31);
    let hz = summary.rate_hz();
    assert!((hz - 20.0).abs() < 0.6, "{hz} Hz");
    assert_eq!(summary.timings.start_error_s.len(), 31, "every start timed");
    assert!(
        summary.report().contains("pace: rate"),
        "{}",
        summary.report()
    );
}

#[test]
fn an_overrun_is_a_deadline_miss() {
    let img = draw_lines(&camera(), &|_| vec![0.2]);
    let (summary, _, _) = run_loop(
        vec![img; 6],
        Duration::from_millis(60),
        Pace::Rate,
        |_| {},
        None,
    );
    assert_eq!(
        summary.deadline_misses, 6,
        "a 60 ms read overruns a 50 ms period"
    );
    // Frames start late instead of bursting: by the fifth, a whole slot has gone by unused.
    assert!(summary.skipped_slots >= 1, "{}", summary.skipped_slots);
    let (_, _, max) = controller::run::stats(&summary.timings.start_error_s);
    assert!(
        max < 0.05,
        "each frame starts within its slot: {max} s late"
    );
}

// Cases 2, 3 and 8 through the `vpt` binary.

fn frames_dir(name: &str, count: usize) -> PathBuf {
    let dir = temp_dir(name);
    let frames = dir.join("frames");
    std::fs::create_dir_all(&frames).expect("dir");
    let img = draw_lines(&camera(), &|_| vec![0.3]);
    for k in 0..count {
        img.save_png(&frames.join(format!("{k:04}.png")))
            .expect("png");
    }
    frames
}

fn vpt_run(frames: &Path, log: &Path, extra: &[&str]) -> Command {
    let mut c = Command::new(env!("CARGO_BIN_EXE_vpt"));
    c.args([
        "run",
        "--config",
        CONFIG,
        "--frames",
        frames.to_str().expect("utf-8"),
        "--log",
        log.to_str().expect("utf-8"),
    ])
    .args(extra);
    c
}

fn last_frame(log: &Path) -> (usize, CanFrame) {
    let text = std::fs::read_to_string(log).expect("log");
    let lines: Vec<&str> = text.lines().collect();
    for l in &lines {
        assert_eq!(l.split(' ').count(), 3, "a whole candump line: {l:?}");
    }
    let last = lines
        .last()
        .expect("a frame")
        .split(' ')
        .nth(2)
        .expect("frame");
    (lines.len(), last.parse().expect("ID#DATA"))
}

fn spec() -> FrameSpec {
    FrameSpec::from_ron(&std::fs::read_to_string("frames/park_steering.ron").expect("frame"))
        .expect("frame")
}

#[test]
fn every_stop_signal_ends_with_the_safe_frame() {
    let frames = frames_dir("signals", 4);
    for signal in ["TERM", "HUP", "QUIT", "INT"] {
        let log = frames.with_file_name(format!("{signal}.log"));
        let child = vpt_run(&frames, &log, &["--repeat", "1000"])
            .stdout(Stdio::piped())
            .stderr(Stdio::null())
            .spawn()
            .expect("vpt starts");
        // Until the loop runs: frames in the log, steering right (not yet the final frame).
        let started = Instant::now();
        while std::fs::read_to_string(&log).map_or(0, |t| t.lines().count()) < 5 {
            assert!(started.elapsed() < Duration::from_secs(60), "no frames");
            std::thread::sleep(Duration::from_millis(20));
        }
        let status = Command::new("kill")
            .args(["-s", signal, &child.id().to_string()])
            .status()
            .expect("kill");
        assert!(status.success());
        let out = child.wait_with_output().expect("vpt ends");
        let stdout = String::from_utf8_lossy(&out.stdout);
        assert!(
            out.status.success(),
            "SIG{signal}: {:?} {stdout}",
            out.status
        );
        assert!(
            stdout.contains(&format!("stopped by SIG{signal}")),
            "{stdout}"
        );
        let (count, last) = last_frame(&log);
        assert!(count < 4000, "stopped early: {count} frames");
        let (angle, stop) = angle_and_stop(&spec(), &last);
        assert_eq!(
            (angle, stop),
            (0.0, 1.0),
            "SIG{signal}: the last frame is the safe one"
        );
    }
}

#[test]
fn a_closed_stderr_is_counted_not_a_panic() {
    let frames = frames_dir("stderr", 30);
    let log = frames.with_file_name("steer.log");
    // Status lines come once a second: 30 frames at 20 Hz write one or two.
    let mut child = vpt_run(&frames, &log, &[])
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .expect("vpt starts");
    drop(child.stderr.take());
    let out = child.wait_with_output().expect("vpt ends");
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert!(out.status.success(), "{:?} {stdout}", out.status);
    assert!(stdout.contains("status lines not written"), "{stdout}");
    let (count, last) = last_frame(&log);
    assert_eq!(count, 31);
    assert_eq!(angle_and_stop(&spec(), &last), (0.0, 1.0));
}

#[test]
fn a_log_that_cannot_be_written_is_reported_and_fails_the_run() {
    if !Path::new("/dev/full").exists() {
        eprintln!("no /dev/full here; skipped");
        return;
    }
    let frames = frames_dir("full", 5);
    let out = vpt_run(&frames, Path::new("/dev/full"), &["--pace", "none"])
        .output()
        .expect("vpt runs");
    let stdout = String::from_utf8_lossy(&out.stdout);
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(1), "{stdout} {stderr}");
    assert!(stdout.contains("CAN sent 0 retried 0 failed 6"), "{stdout}");
    assert!(stderr.contains("vpt: 6 frames failed to send"), "{stderr}");
}

#[test]
fn a_fifo_among_the_frames_is_skipped() {
    let frames = frames_dir("fifo", 2);
    let fifo = frames.join("0001b.png");
    let made = Command::new("mkfifo").arg(&fifo).status();
    if !made.is_ok_and(|s| s.success()) {
        eprintln!("no mkfifo here; skipped");
        return;
    }
    let log = frames.with_file_name("steer.log");
    let mut child = vpt_run(&frames, &log, &["--pace", "none"])
        .stdout(Stdio::piped())
        .stderr(Stdio::null())
        .spawn()
        .expect("vpt starts");
    let started = Instant::now();
    let status = loop {
        if let Some(s) = child.try_wait().expect("wait") {
            break s;
        }
        if started.elapsed() > Duration::from_secs(30) {
            let _ = child.kill();
            panic!("vpt blocked on the FIFO");
        }
        std::thread::sleep(Duration::from_millis(20));
    };
    assert!(status.success());
    assert_eq!(last_frame(&log).0, 3);
}

#[test]
fn the_stop_flag_set_before_the_run_still_sends_the_safe_frame() {
    let mut cfg = VehicleConfig::from_ron(&vehicle_text(), Path::new(CONFIG)).expect("parses");
    cfg.loop_config.lost_hold_frames = 2;
    let parts = cfg.assemble(Path::new("configs")).expect("assembles");
    let mut sink = MemorySink::default();
    let mut log = |_: &str| {};
    let limits = parts.config.steering;
    let stop = Arc::new(AtomicBool::new(true));
    let summary = Loop {
        pipeline: parts.pipeline,
        controller: parts.controller,
        supervisor: Supervisor::new(limits, 2),
        frame: parts.frame.clone(),
        command: parts.config.can.clone(),
        sink: &mut sink,
        config: parts.config.loop_config,
        watcher: None,
        log: &mut log,
        pace: Pace::Rate,
    }
    .run(
        &mut Frames {
            frames: vec![Rgb::new(320, 240)],
            next: 0,
            read: Duration::ZERO,
        },
        &stop,
    );
    assert_eq!(summary.frames, 0);
    assert_eq!(sink.frames.len(), 1);
    assert_eq!(angle_and_stop(&parts.frame, &sink.frames[0]), (0.0, 1.0));
}

/// A plugin that panics on every third frame and asks for 1e300 degrees on the others.
struct Unruly(u32);

impl controller::plugins::LateralController for Unruly {
    fn name(&self) -> &'static str {
        "Unruly"
    }

    fn update(
        &mut self,
        _: &controller::plugins::Observation<'_>,
        _: f64,
    ) -> Result<f64, controller::plugins::ControlError> {
        self.0 += 1;
        assert!(self.0 % 3 != 0, "a bug in a plugin");
        Ok(1e300)
    }
}

#[test]
fn a_panicking_plugin_is_caught_and_its_frames_are_faults() {
    let img = draw_lines(&camera(), &|_| vec![0.2]);
    let (summary, sent, spec) = run_loop(
        vec![img; 9],
        Duration::ZERO,
        Pace::None,
        |_| {},
        Some(Box::new(Unruly(0))),
    );
    assert_eq!(summary.frames, 9);
    assert_eq!(summary.faults.panic, 3);
    assert_eq!(sent.len(), 10, "every frame and the final one were sent");
    for f in &sent {
        let (angle, _) = angle_and_stop(&spec, f);
        assert!(angle.abs() <= 35.0 * 16.0, "within the limits: {angle}");
    }
    assert_eq!(
        angle_and_stop(&spec, sent.last().expect("final")),
        (0.0, 1.0)
    );
}

#[cfg(feature = "sim")]
#[test]
fn experiment_names_that_would_overwrite_outputs_are_refused() {
    let file = Path::new("experiments/table2.ron");
    let text = std::fs::read_to_string(file).expect("table2.ron");
    controller::sim::ExperimentFile::load(file).expect("the shipped file is valid");
    let dir = temp_dir("experiments");
    for (from, to, expect) in [
        (
            "name: \"SE-NFC\"",
            "name: \"se-fc\"",
            "already the name of experiments[0]",
        ),
        (
            "name: \"SE-NFC\"",
            "name: \"../x\"",
            "it names output files",
        ),
        ("name: \"SE-NFC\"", "name: \"\"", "it names output files"),
    ] {
        let bad = text.replacen(from, to, 1);
        assert_ne!(bad, text);
        let line = bad.lines().position(|l| l.contains(to)).expect("line") + 1;
        let path = dir.join("table2.ron");
        std::fs::write(&path, &bad).expect("writes");
        let e = controller::sim::ExperimentFile::load(&path).expect_err(to);
        assert!(
            e.starts_with(&format!("{}:{line}:", path.display())) && e.contains(expect),
            "{to}: {e}"
        );
    }
}

/// The claims file (issue 17 item 2) loads, asks for the fluctuation table, runs SE-FC and every
/// SE-NFC reading on the SE scenario, and each SE-NFC reading is a crisp PID with SE-FC's gains.
#[cfg(feature = "sim")]
#[test]
fn the_claims_experiments_file_loads_with_each_se_nfc_reading() {
    use controller::plugins::ControllerConfig;
    let f = controller::sim::ExperimentFile::load(Path::new("experiments/claims.ron"))
        .expect("claims.ron is valid");
    assert!(f.fluctuation_table);
    let table2 = controller::sim::ExperimentFile::load(Path::new("experiments/table2.ron"))
        .expect("table2.ron");
    assert!(!table2.fluctuation_table);
    let names: Vec<&str> = f.experiments.iter().map(|e| e.name.as_str()).collect();
    assert_eq!(
        names,
        [
            "SE-FC",
            "SE-NFC-lin",
            "SE-NFC-eod",
            "SE-NFC-sum",
            "SE-NFC-sumrad"
        ]
    );
    let fc = match controller::sim::load_controller(&f.experiments[0].controller).expect("fc") {
        ControllerConfig::FuzzyPid(c) => c.pid,
        other => panic!("SE-FC is {other:?}"),
    };
    let mut weights = Vec::new();
    for e in &f.experiments {
        assert!(
            e.scenario.ends_with("park-sim/scenarios/se.ron"),
            "{}",
            e.name
        );
        if e.name == "SE-FC" {
            continue;
        }
        match controller::sim::load_controller(&e.controller).expect(&e.name) {
            ControllerConfig::Pid(c) => {
                assert_eq!(c.pid, fc, "{}: the PID of SE-FC", e.name);
                weights.push((c.eod_weight_per_m, c.eoa_weight_per_deg));
            }
            other => panic!("{} is {other:?}", e.name),
        }
    }
    let rad = 1f64.to_radians();
    assert_eq!(
        weights,
        [(0.5 / 0.35, 0.5 / 20.0), (1.0, 0.0), (1.0, 1.0), (1.0, rad)]
    );
}

#[test]
fn a_reload_without_coverage_is_refused_by_the_watcher() {
    let dir = temp_dir("reload-coverage");
    let file = dir.join("park.ron");
    std::fs::write(&file, park()).expect("writes");
    let mut watcher = controller::run::RulesetWatcher::start_checked(
        file.clone(),
        Duration::from_millis(20),
        vehicle_check,
    );
    std::thread::sleep(Duration::from_millis(100));
    assert!(watcher.take().is_none(), "nothing changed yet");
    // Saved as editors save: a whole new file renamed over the old one, so the watcher never
    // reads a half-written file (std::fs::write truncates first; under load the watcher read
    // the empty file and refused it, which is right but not what this test is about).
    let save = |text: String| {
        let tmp = dir.join("park.ron.tmp");
        std::fs::write(&tmp, text).expect("writes");
        std::fs::rename(&tmp, &file).expect("renames");
    };
    save(park_with_one_rule());
    let started = Instant::now();
    let update = loop {
        if let Some(u) = watcher.take() {
            break u;
        }
        assert!(started.elapsed() < Duration::from_secs(10), "no update");
        std::thread::sleep(Duration::from_millis(20));
    };
    let e = update.expect_err("refused before it reaches the controller");
    assert!(e.contains("no rule fires at"), "{e}");
    // The watcher goes on: a valid edit afterwards arrives as an engine.
    save(park().replacen("Fuzzy stage", "Fuzzy stage (edited)", 1));
    let started = Instant::now();
    loop {
        if let Some(u) = watcher.take() {
            u.expect("a valid ruleset");
            break;
        }
        assert!(started.elapsed() < Duration::from_secs(10), "no update");
        std::thread::sleep(Duration::from_millis(20));
    }
}

#[test]
fn a_steering_limit_the_frame_cannot_carry_is_refused_on_load() {
    // 35 deg x 16 = 560 deg fits PARK_STEERING's +-720; 50 deg x 16 = 800 does not, and would
    // only have shown on the road as failed sends at full lock.
    let text = vehicle_text().replace("max_road_wheel_deg: 35.0", "max_road_wheel_deg: 50.0");
    let cfg = VehicleConfig::from_ron(&text, Path::new(CONFIG)).expect("parses");
    let e = cfg
        .assemble(Path::new("configs"))
        .err()
        .expect("the limit is refused");
    assert!(
        e.contains("park_steering.ron: the command 50 deg road-wheel (ratio 16) does not encode")
            && e.contains("800 is outside the signal's range [-720, 720]"),
        "{e}"
    );
}

#[test]
fn a_log_whose_reader_leaves_is_reported_not_a_sigpipe_death() {
    let frames = frames_dir("fifo", 4);
    let fifo = frames.with_file_name("log.fifo");
    let _ = std::fs::remove_file(&fifo);
    let made = Command::new("mkfifo").arg(&fifo).status().expect("mkfifo");
    assert!(made.success());
    // The reader takes 300 bytes (a few candump lines) and leaves.
    let reader = Command::new("head")
        .args(["-c", "300"])
        .arg(&fifo)
        .stdout(Stdio::null())
        .spawn()
        .expect("head");
    let child = vpt_run(&frames, &fifo, &["--repeat", "1000"])
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .expect("vpt starts");
    let mut reader = reader;
    assert!(reader.wait().expect("head ends").success());
    std::thread::sleep(Duration::from_millis(500));
    let status = Command::new("kill")
        .args(["-s", "TERM", &child.id().to_string()])
        .status()
        .expect("kill");
    assert!(status.success());
    let out = child.wait_with_output().expect("vpt ends");
    let (stdout, stderr) = (
        String::from_utf8_lossy(&out.stdout),
        String::from_utf8_lossy(&out.stderr),
    );
    // 141 would be a death by SIGPIPE: no summary, no count.
    assert_eq!(out.status.code(), Some(1), "{stdout} {stderr}");
    assert!(stderr.contains("CAN send failed"), "{stderr}");
    assert!(
        stdout.contains("stopped by SIGTERM") && !stdout.contains("failed 0"),
        "{stdout}"
    );
}

#[test]
fn an_emptied_ruleset_is_waited_out_not_loaded() {
    // An editor that truncates the file and writes it a while later (here 400 ms: four polls
    // see the empty file, so it is stable for them). No ruleset is empty: the watcher waits,
    // and the first update is the written file, not a refusal of the empty one.
    let dir = temp_dir("emptied");
    let file = dir.join("park.ron");
    std::fs::write(&file, park()).expect("writes");
    let mut watcher = controller::run::RulesetWatcher::start_checked(
        file.clone(),
        Duration::from_millis(100),
        vehicle_check,
    );
    std::thread::sleep(Duration::from_millis(250));
    std::fs::write(&file, "").expect("truncates");
    std::thread::sleep(Duration::from_millis(400));
    assert!(
        watcher.take().is_none(),
        "the empty file reached the controller"
    );
    let edited = park().replacen("Fuzzy stage", "Fuzzy stage (edited)", 1);
    std::fs::write(&file, &edited).expect("writes");
    let started = Instant::now();
    let update = loop {
        if let Some(u) = watcher.take() {
            break u;
        }
        assert!(started.elapsed() < Duration::from_secs(10), "no update");
        std::thread::sleep(Duration::from_millis(20));
    };
    update.expect("the written file, with no refusal of the empty one before it");
}

#[test]
fn a_ruleset_caught_half_written_is_not_loaded() {
    let dir = temp_dir("half-written");
    let file = dir.join("park.ron");
    std::fs::write(&file, park()).expect("writes");
    let mut watcher = controller::run::RulesetWatcher::start_checked(
        file.clone(),
        Duration::from_millis(100),
        vehicle_check,
    );
    std::thread::sleep(Duration::from_millis(250));
    // An editor that writes in place: first a piece of the file, 60 ms later all of it, within
    // one poll (100 ms). Only the whole file may reach the controller, with no refusal of the
    // piece before it (polls are at least 100 ms apart, so no two see the piece; without the
    // wait for stable contents a poll caught it about 60% of the time).
    let edited = park().replacen("Fuzzy stage", "Fuzzy stage (edited)", 1);
    std::fs::write(&file, &edited[..edited.len() / 3]).expect("writes");
    std::thread::sleep(Duration::from_millis(60));
    std::fs::write(&file, &edited).expect("writes");
    let started = Instant::now();
    let update = loop {
        if let Some(u) = watcher.take() {
            break u;
        }
        assert!(started.elapsed() < Duration::from_secs(10), "no update");
        std::thread::sleep(Duration::from_millis(20));
    };
    update.expect("the whole file, loaded without a refusal of the piece");
}
