//! `vpt run`'s loop: steering frames for a lane, the lost-lane hold and stop, deadline
//! counting, ruleset hot reload, and a candump log that can-utils read.

use std::path::{Path, PathBuf};
use std::sync::atomic::AtomicBool;
use std::time::Duration;

use controller::can::sink::MemorySink;
use controller::can::{CanFrame, FrameSpec};
use controller::run::{FrameSource, Loop, Pace, RulesetWatcher, RunSummary, VehicleConfig};
use controller::supervisor::Supervisor;
use lane_vision::image::Rgb;
use lane_vision::synthetic::draw_lines;
use lane_vision::Camera;

const CONFIG: &str = "configs/vehicle.ron";

fn camera() -> Camera {
    Camera::from_ron(
        &std::fs::read_to_string("../lane-vision/cameras/shuttle.ron").expect("camera"),
        "park.ron",
    )
    .expect("camera")
}

/// Frames from memory, in order.
struct Frames(Vec<Rgb>, usize);

impl FrameSource for Frames {
    fn next_frame(&mut self) -> Option<Result<Rgb, String>> {
        let f = self.0.get(self.1).cloned();
        self.1 += 1;
        f.map(Ok)
    }
}

fn run_with(
    frames: Vec<Rgb>,
    edit: impl FnOnce(&mut VehicleConfig),
    watcher: Option<RulesetWatcher>,
    between: Option<&dyn Fn(usize)>,
) -> (RunSummary, Vec<CanFrame>, FrameSpec, Vec<String>) {
    let text = std::fs::read_to_string(CONFIG).expect("vehicle config");
    let mut cfg = VehicleConfig::from_ron(&text, Path::new(CONFIG)).expect("parses");
    edit(&mut cfg);
    let parts = cfg.assemble(Path::new("configs")).expect("assembles");
    let mut sink = MemorySink::default();
    let mut messages = Vec::new();
    let mut log = |m: &str| messages.push(m.to_string());
    let limits = parts.config.steering;
    let frame = parts.frame.clone();
    let summary = {
        let mut lp = Loop {
            pipeline: parts.pipeline,
            controller: parts.controller,
            supervisor: Supervisor::new(limits, parts.config.loop_config.lost_hold_frames),
            frame: parts.frame,
            command: parts.config.can.clone(),
            sink: &mut sink,
            config: parts.config.loop_config,
            watcher,
            log: &mut log,
            pace: Pace::None,
        };
        match between {
            None => lp.run(&mut Frames(frames, 0), &AtomicBool::new(false)),
            Some(hook) => {
                // One frame at a time, so that a test can change the world between frames.
                let mut total = RunSummary::default();
                for (k, f) in frames.into_iter().enumerate() {
                    hook(k);
                    let s = lp.run(&mut Frames(vec![f], 0), &AtomicBool::new(false));
                    total.frames += s.frames;
                    total.reloads += s.reloads;
                    total.reload_errors += s.reload_errors;
                }
                total
            }
        }
    };
    (summary, sink.frames, frame, messages)
}

fn angle(spec: &FrameSpec, f: &CanFrame) -> (f64, f64) {
    let d = spec.decode(f).expect("decodes");
    assert_eq!(d.checksum_ok, Some(true));
    (
        d.get("STEER_ANGLE_CMD").expect("angle"),
        d.get("STOP_REQUEST").expect("stop"),
    )
}

#[test]
fn a_line_to_the_right_steers_right_and_the_run_ends_straight() {
    let img = draw_lines(&camera(), &|_| vec![0.3]);
    let (summary, frames, spec, _) = run_with(vec![img; 8], |_| {}, None, None);
    assert_eq!(summary.frames, 8);
    assert_eq!(
        frames.len(),
        9,
        "one frame per image and a final straight one"
    );
    let (a, stop) = angle(&spec, &frames[4]);
    assert!(a < 0.0 && stop == 0.0, "{a} {stop}");
    let (a, stop) = angle(&spec, &frames[8]);
    assert_eq!((a, stop), (0.0, 1.0));
    // The alive counter counts.
    let c: Vec<f64> = frames
        .iter()
        .map(|f| {
            spec.decode(f)
                .expect("decodes")
                .get("COUNTER")
                .expect("counter")
        })
        .collect();
    assert_eq!(&c[..4], &[0.0, 1.0, 2.0, 3.0]);
}

#[test]
fn a_lost_lane_holds_then_stops_straight() {
    let cam = camera();
    let good = draw_lines(&cam, &|_| vec![0.3]);
    let black = Rgb::new(320, 240);
    let mut frames = vec![good.clone(); 4];
    frames.extend(vec![black; 8]);
    frames.push(good);
    let (summary, sent, spec, _) =
        run_with(frames, |c| c.loop_config.lost_hold_frames = 3, None, None);
    let (held, _) = angle(&spec, &sent[3]);
    for (k, f) in sent.iter().enumerate().take(7).skip(4) {
        let (a, stop) = angle(&spec, f);
        assert_eq!((a, stop), (held, 0.0), "frame {k} holds the last command");
    }
    // Then straight wheels (within the rate limit) with the stop request set.
    let (_, stop) = angle(&spec, &sent[7]);
    assert_eq!(stop, 1.0);
    let (a, stop) = angle(&spec, &sent[11]);
    assert_eq!(stop, 1.0);
    assert!(a.abs() < held.abs(), "{a} vs {held}");
    let (_, stop) = angle(&spec, &sent[12]);
    assert_eq!(stop, 0.0, "the lane is back");
    assert_eq!(summary.lost_frames(), 8);
    assert_eq!(summary.stop_frames(), 5);
}

#[test]
fn frames_over_the_period_are_counted() {
    let img = draw_lines(&camera(), &|_| vec![0.0]);
    let (summary, _, _, _) = run_with(
        vec![img.clone(); 3],
        |c| c.loop_config.rate_hz = 1e6,
        None,
        None,
    );
    assert_eq!(
        summary.deadline_misses, 3,
        "a microsecond period is always missed"
    );
    let (summary, _, _, _) = run_with(vec![img; 3], |c| c.loop_config.rate_hz = 0.5, None, None);
    assert_eq!(summary.deadline_misses, 0);
}

#[test]
fn ruleset_hot_reload_keeps_the_old_one_on_errors() {
    let dir = std::env::temp_dir().join(format!("vpt-reload-{}", std::process::id()));
    std::fs::create_dir_all(&dir).expect("dir");
    let ruleset = dir.join("park.ron");
    let good = std::fs::read_to_string("../rulesets/park.ron").expect("park.ron");
    std::fs::write(&ruleset, &good).expect("writes");
    let row = r#"("ZO", [ "NM", "NMS",  "NS",  "ZO",  "PS", "PMS",  "PM"]),"#;
    let edited = good.replacen(row, &row.replacen(r#"  "PS","#, r#"  "PB","#, 1), 1);
    let img = draw_lines(&camera(), &|_| vec![0.3]);
    let path = ruleset.clone();
    let watcher = RulesetWatcher::start(path.clone(), Duration::from_millis(20));
    let wait = || std::thread::sleep(Duration::from_millis(150));
    // Saved as editors save (a new file renamed over the old), so that the watcher never
    // reads a half-written one and counts an extra refusal.
    let save = |text: &str| {
        let tmp = path.with_extension("ron.tmp");
        std::fs::write(&tmp, text).expect("writes");
        std::fs::rename(&tmp, &path).expect("renames");
    };
    let hook = |k: usize| match k {
        2 => {
            save("(name: broken");
            wait();
        }
        4 => {
            save(&edited);
            wait();
        }
        _ => {}
    };
    let r = ruleset.clone();
    let (summary, _, _, messages) = run_with(
        vec![img; 6],
        move |c| {
            if let controller::plugins::ControllerConfig::FuzzyPid(f) = &mut c.controller {
                f.ruleset = r;
            }
        },
        Some(watcher),
        Some(&hook),
    );
    assert_eq!(summary.reload_errors, 1, "{messages:?}");
    assert_eq!(summary.reloads, 1, "{messages:?}");
    assert!(
        messages
            .iter()
            .any(|m| m.starts_with("ruleset refused, the old one stays:")),
        "{messages:?}"
    );
}

#[test]
fn vpt_run_writes_a_candump_log_that_can_utils_read() {
    let dir = std::env::temp_dir().join(format!("vpt-run-{}", std::process::id()));
    let frames = dir.join("frames");
    std::fs::create_dir_all(&frames).expect("dir");
    let img = draw_lines(&camera(), &|y| vec![0.2 + 0.01 * y]);
    for k in 0..5 {
        img.save_png(&frames.join(format!("{k:04}.png")))
            .expect("png");
    }
    let log: PathBuf = dir.join("steer.log");
    let out = std::process::Command::new(env!("CARGO_BIN_EXE_vpt"))
        .args([
            "run",
            "--config",
            CONFIG,
            "--frames",
            frames.to_str().expect("utf-8"),
            "--log",
            log.to_str().expect("utf-8"),
            "--fast",
        ])
        .output()
        .expect("vpt runs");
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let summary = String::from_utf8_lossy(&out.stdout);
    assert!(
        summary.starts_with("frames 5 (bad 0, lost 0, stop 0)"),
        "{summary}"
    );
    assert!(
        summary.contains("vision") && summary.contains("median ms"),
        "{summary}"
    );
    let text = std::fs::read_to_string(&log).expect("log");
    let lines: Vec<&str> = text.lines().collect();
    assert_eq!(lines.len(), 6);
    for l in &lines {
        let parts: Vec<&str> = l.split(' ').collect();
        assert_eq!(parts.len(), 3, "{l}");
        assert!(parts[0].starts_with('(') && parts[0].ends_with(')'));
        assert_eq!(parts[1], "can0");
        let f: CanFrame = parts[2].parse().expect("ID#DATA");
        assert_eq!(f.id, 0x120);
    }
    // can-utils' own reader, where it is installed (the CAN VM script installs it).
    if let Ok(o) = std::process::Command::new("log2asc")
        .args(["-I", log.to_str().expect("utf-8"), "can0"])
        .output()
    {
        assert!(
            o.status.success(),
            "log2asc: {}",
            String::from_utf8_lossy(&o.stderr)
        );
    }
}

#[test]
fn ctrl_c_ends_with_a_straight_frame_the_summary_and_a_flushed_log() {
    let dir = std::env::temp_dir().join(format!("vpt-sigint-{}", std::process::id()));
    let frames = dir.join("frames");
    std::fs::create_dir_all(&frames).expect("dir");
    draw_lines(&camera(), &|_| vec![0.3])
        .save_png(&frames.join("0000.png"))
        .expect("png");
    let log = dir.join("steer.log");
    // 1000 plays at 20 Hz would take 50 s: the interrupt must end it.
    let child = std::process::Command::new(env!("CARGO_BIN_EXE_vpt"))
        .args([
            "run",
            "--config",
            CONFIG,
            "--frames",
            frames.to_str().expect("utf-8"),
            "--repeat",
            "1000",
            "--log",
            log.to_str().expect("utf-8"),
        ])
        .stdout(std::process::Stdio::piped())
        .stderr(std::process::Stdio::piped())
        .spawn()
        .expect("vpt starts");
    std::thread::sleep(Duration::from_millis(1500));
    let status = std::process::Command::new("kill")
        .args(["-INT", &child.id().to_string()])
        .status()
        .expect("kill");
    assert!(status.success());
    let out = child.wait_with_output().expect("vpt ends");
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let summary = String::from_utf8_lossy(&out.stdout);
    let frames_run: u64 = summary
        .split_whitespace()
        .nth(1)
        .and_then(|n| n.parse().ok())
        .expect("frame count");
    assert!(frames_run > 5 && frames_run < 1000, "{summary}");
    let text = std::fs::read_to_string(&log).expect("log");
    assert_eq!(
        text.lines().count() as u64,
        frames_run + 1,
        "every frame and the final one are in the flushed log"
    );
    let last: CanFrame = text
        .lines()
        .last()
        .and_then(|l| l.split(' ').nth(2))
        .expect("last line")
        .parse()
        .expect("frame");
    let spec =
        FrameSpec::from_ron(&std::fs::read_to_string("frames/park_steering.ron").expect("frame"))
            .expect("spec");
    assert_eq!(
        angle(&spec, &last),
        (0.0, 1.0),
        "straight wheels with the stop request"
    );
}

#[test]
fn a_lane_on_too_little_evidence_is_a_fault_below_min_confidence() {
    let cam = camera();
    let good = draw_lines(&cam, &|_| vec![0.3]);
    // The same line with the far third of the image blacked out: fewer windows see it.
    let mut partial = good.clone();
    for y in 0..70 {
        for x in 0..320 {
            let k = 3 * (y * 320 + x);
            partial.data[k..k + 3].copy_from_slice(&[0, 0, 0]);
        }
    }
    let vehicle = VehicleConfig::from_ron(
        &std::fs::read_to_string(CONFIG).expect("vehicle config"),
        Path::new(CONFIG),
    )
    .expect("parses");
    let parts = vehicle.assemble(Path::new("configs")).expect("assembles");
    // As in the run: the line is found on good frames, then seen in fewer windows.
    let mut p = parts.pipeline;
    for _ in 0..3 {
        assert_eq!(p.process(&good).expect("frame").measurement.confidence, 1.0);
    }
    let m = p.process(&partial).expect("frame").measurement;
    assert!(!m.lost && m.confidence < 1.0, "{m:?}");
    let threshold = 0.5 * (m.confidence + 1.0);

    let mut frames = vec![good.clone(); 3];
    frames.extend(vec![partial; 8]);
    frames.push(good);
    let (summary, sent, spec, _) = run_with(
        frames,
        |c| {
            c.loop_config.lost_hold_frames = 3;
            c.loop_config.min_confidence = threshold;
        },
        None,
        None,
    );
    assert_eq!(summary.faults.low_confidence, 8, "{}", summary.report());
    assert_eq!(summary.faults.lane_lost, 0);
    // Held for 3 frames, then straight with the stop request, until the good frame.
    assert_eq!(angle(&spec, &sent[5]).1, 0.0);
    assert_eq!(angle(&spec, &sent[6]).1, 1.0);
    assert_eq!(angle(&spec, &sent[10]).1, 1.0);
    assert_eq!(angle(&spec, &sent[11]).1, 0.0, "enough evidence again");
    assert!(summary.report().contains("low confidence 8"));
}
