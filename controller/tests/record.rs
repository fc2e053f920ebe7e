//! `vpt run --record`: a recorded run replays to the same commands, its MCAP file reads back
//! (with this crate's reader, and with the Python `mcap` package when it is installed), and
//! frame folders carry their camera.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::process::{Command, Output};

const CONFIG: &str = "configs/vehicle.ron";
const SHUTTLE: &str = "../lane-vision/cameras/shuttle.ron";
const PARK: &str = "../lane-vision/cameras/park.ron";

fn temp_dir(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("vpt-record-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).expect("temp dir");
    dir
}

fn vpt(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_vpt"))
        .args(args)
        .output()
        .expect("vpt runs")
}

fn s(p: &Path) -> &str {
    p.to_str().expect("utf-8")
}

fn synth(dir: &Path, camera: &str, count: usize, offset_m: f64) {
    let o = vpt(&[
        "synth",
        "--camera",
        camera,
        "--out",
        s(dir),
        "--count",
        &count.to_string(),
        &format!("--offset-m={offset_m}"),
    ]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
}

fn run(frames: &Path, log: &Path, record: Option<&Path>) -> Output {
    let mut args = vec![
        "run",
        "--config",
        CONFIG,
        "--frames",
        s(frames),
        "--log",
        s(log),
        "--fast",
    ];
    if let Some(r) = record {
        args.extend(["--record", s(r)]);
    }
    vpt(&args)
}

/// The frames of a candump log, without their times.
fn can_frames(log: &Path) -> Vec<String> {
    std::fs::read_to_string(log)
        .expect("log")
        .lines()
        .map(|l| l.split(' ').nth(2).expect("ID#DATA").to_string())
        .collect()
}

/// The columns of run.csv that say what the loop did, per frame.
fn commands(dir: &Path) -> Vec<String> {
    let text = std::fs::read_to_string(dir.join("run.csv")).expect("run.csv");
    let mut lines = text.lines();
    let header: Vec<&str> = lines.next().expect("header").split(',').collect();
    let col = |name: &str| header.iter().position(|h| *h == name).expect(name);
    let pick = [
        col("lost"),
        col("eod_m"),
        col("eoa_deg"),
        col("cte"),
        col("command_deg"),
        col("stopping"),
        col("can"),
    ];
    lines
        .map(|l| {
            let cells: Vec<&str> = l.split(',').collect();
            pick.iter().map(|&k| cells[k]).collect::<Vec<_>>().join(",")
        })
        .collect()
}

#[test]
fn a_recorded_run_replays_to_the_same_commands() {
    let base = temp_dir("replay");
    // The line steps sideways halfway, so the command changes over the run.
    let frames = base.join("frames");
    synth(&frames, SHUTTLE, 8, 0.3);
    let second = base.join("second");
    synth(&second, SHUTTLE, 8, -0.4);
    for k in 0..8 {
        std::fs::rename(
            second.join(format!("{k:05}.png")),
            frames.join(format!("{:05}.png", k + 8)),
        )
        .expect("move");
    }
    let (first_rec, first_log) = (base.join("first"), base.join("first.log"));
    let o = run(&frames, &first_log, Some(&first_rec));
    let stdout = String::from_utf8_lossy(&o.stdout);
    assert!(o.status.success(), "{stdout}");
    assert!(
        stdout.contains(&format!(
            "recorded 16 frames to {} (dropped 0, write errors 0)",
            first_rec.display()
        )),
        "{stdout}"
    );
    for name in [
        "camera.ron",
        "run.csv",
        "run.mcap",
        "00000.png",
        "00015.png",
    ] {
        assert!(first_rec.join(name).is_file(), "{name}");
    }
    // Replaying the recording (its frames and camera) gives the same commands, frame by frame.
    let (replay_rec, replay_log) = (base.join("replay"), base.join("replay.log"));
    let o = run(&first_rec, &replay_log, Some(&replay_rec));
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stdout));
    let (a, b) = (commands(&first_rec), commands(&replay_rec));
    assert_eq!(a.len(), 16);
    assert_eq!(a, b, "the replay's commands");
    assert_eq!(
        can_frames(&first_log),
        can_frames(&replay_log),
        "the CAN frames"
    );
    // Not a trivial equality: the command changed over the run (rate-limited to 1.5 deg a
    // frame).
    let angles: Vec<f64> = a
        .iter()
        .map(|r| {
            r.split(',')
                .nth(4)
                .expect("command")
                .parse()
                .expect("number")
        })
        .collect();
    let (lo, hi) = angles
        .iter()
        .fold((f64::MAX, f64::MIN), |(l, h), &x| (l.min(x), h.max(x)));
    assert!(hi - lo > 3.0, "{angles:?}");
}

#[test]
fn the_mcap_file_reads_back() {
    let base = temp_dir("mcap");
    let frames = base.join("frames");
    synth(&frames, SHUTTLE, 5, 0.3);
    let rec = base.join("rec");
    let o = run(&frames, &base.join("rec.log"), Some(&rec));
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stdout));
    let bytes = std::fs::read(rec.join("run.mcap")).expect("run.mcap");
    let mut counts: BTreeMap<String, usize> = BTreeMap::new();
    let mut schemas: BTreeMap<String, String> = BTreeMap::new();
    let mut last_can = String::new();
    for m in mcap::MessageStream::new(&bytes).expect("an MCAP file") {
        let m = m.expect("a message");
        *counts.entry(m.channel.topic.clone()).or_default() += 1;
        if let Some(schema) = &m.channel.schema {
            schemas.insert(m.channel.topic.clone(), schema.name.clone());
        }
        let value: serde_json::Value = serde_json::from_slice(&m.data).expect("JSON");
        if m.channel.topic == "/can" {
            last_can = value["text"].as_str().expect("text").to_string();
        }
        if m.channel.topic == "/camera/image" {
            assert_eq!(value["format"], "png");
        }
    }
    let want: BTreeMap<String, usize> = [
        ("/camera/image", 5),
        ("/lane", 5),
        ("/control", 5),
        ("/can", 6),
    ]
    .into_iter()
    .map(|(k, v)| (k.to_string(), v))
    .collect();
    assert_eq!(
        counts, want,
        "messages per channel (the final safe frame on /can)"
    );
    assert_eq!(schemas["/camera/image"], "foxglove.CompressedImage");
    // The last CAN message is the safe frame: straight with the stop request.
    let spec = controller::can::FrameSpec::from_ron(
        &std::fs::read_to_string("frames/park_steering.ron").expect("frame"),
    )
    .expect("frame");
    let d = spec
        .decode(&last_can.parse().expect("ID#DATA"))
        .expect("decodes");
    assert_eq!(d.get("STEER_ANGLE_CMD"), Some(0.0));
    assert_eq!(d.get("STOP_REQUEST"), Some(1.0));

    // An independent reader: the Python mcap package (installed by .ci/run).
    let have = Command::new("python3")
        .args(["-c", "import mcap"])
        .output()
        .is_ok_and(|o| o.status.success());
    if !have {
        eprintln!("note: the Python mcap package is not installed; its check is skipped");
        return;
    }
    let o = Command::new("python3")
        .arg("tests/mcap_check.py")
        .arg(rec.join("run.mcap"))
        .output()
        .expect("python3");
    let out = String::from_utf8_lossy(&o.stdout);
    assert!(
        o.status.success(),
        "{out} {}",
        String::from_utf8_lossy(&o.stderr)
    );
    assert_eq!(
        out.trim(),
        "/camera/image foxglove.CompressedImage 5\n/can vpt.CanFrame 6\n/control vpt.Control 5\n/lane vpt.LaneMeasurement 5\nimages 5 png 320x240",
    );
}

#[test]
fn a_recording_needs_a_new_or_empty_folder() {
    let base = temp_dir("nonempty");
    let frames = base.join("frames");
    synth(&frames, SHUTTLE, 2, 0.3);
    // The frames' own folder is not empty: recording into it would mix two runs.
    let o = run(&frames, &base.join("x.log"), Some(&frames));
    assert_eq!(o.status.code(), Some(1));
    let stderr = String::from_utf8_lossy(&o.stderr);
    assert!(stderr.contains("the folder is not empty"), "{stderr}");
}

#[test]
fn frames_carry_their_camera() {
    let base = temp_dir("sidecar");
    let frames = base.join("park");
    synth(&frames, PARK, 2, 0.3);
    let sidecar = std::fs::read_to_string(frames.join("camera.ron")).expect("camera.ron");
    assert!(
        sidecar.contains(&std::fs::read_to_string(PARK).expect("park.ron")),
        "the description, verbatim"
    );
    // The vehicle's camera is the shuttle's: frames taken with the park camera are refused.
    let o = run(&frames, &base.join("x.log"), None);
    assert_eq!(o.status.code(), Some(1));
    let stderr = String::from_utf8_lossy(&o.stderr);
    assert!(
        stderr.contains("these frames were taken with another camera than")
            && stderr.contains("shuttle.ron")
            && stderr.contains("pitch_deg"),
        "{stderr}"
    );
    // vpt frames measures them through their own camera when none is given, and refuses
    // another one.
    let out = base.join("out");
    let o = vpt(&["frames", s(&frames), "--out", s(&out)]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let o = vpt(&["frames", s(&frames), "--camera", SHUTTLE, "--out", s(&out)]);
    assert_eq!(o.status.code(), Some(1));
    assert!(String::from_utf8_lossy(&o.stderr).contains("another camera"));
    let o = vpt(&[
        "frame",
        s(&frames.join("00000.png")),
        "--camera",
        PARK,
        "--out",
        s(&out),
    ]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
}

#[cfg(feature = "sim")]
#[test]
fn a_simulated_run_records_and_its_frames_replay_on_the_vehicle_loop() {
    let base = temp_dir("sim");
    std::fs::write(
        base.join("short.ron"),
        "(name: \"short\", start: (x_m: 0.0, y_m: 0.0, yaw_deg: 0.0), \
         elements: [Straight(length_m: 40.0)])",
    )
    .expect("track");
    std::fs::write(
        base.join("short-scenario.ron"),
        "(name: \"SHORT\", track: \"short.ron\", speed_kmh: 20.0)",
    )
    .expect("scenario");
    let rec = base.join("rec");
    let o = vpt(&[
        "sim",
        "--scenario",
        s(&base.join("short-scenario.ron")),
        "--controller",
        "configs/se-fc.ron",
        "--vehicle",
        CONFIG,
        "--out",
        s(&base.join("out")),
        "--record",
        s(&rec),
    ]);
    let stdout = String::from_utf8_lossy(&o.stdout);
    assert!(
        o.status.success(),
        "{stdout} {}",
        String::from_utf8_lossy(&o.stderr)
    );
    let line = stdout
        .lines()
        .find(|l| l.starts_with("SHORT: recorded "))
        .unwrap_or_else(|| panic!("no recording line in {stdout}"));
    let frames: usize = line["SHORT: recorded ".len()..]
        .split(' ')
        .next()
        .and_then(|n| n.parse().ok())
        .expect("a count");
    assert!(frames > 20, "{line}");
    assert!(line.ends_with("(dropped 0, write errors 0)"), "{line}");
    let sim_dir = rec.join("SHORT");
    assert_eq!(commands(&sim_dir).len(), frames);
    // Recorded frames are whole: the simulator draws only the pixels the pipeline reads
    // (black elsewhere) unless it is recorded. The park scene has no black pixel.
    for name in ["00000.png", "00010.png"] {
        let img = lane_vision::image::Rgb::load(&sim_dir.join(name)).expect("a recorded frame");
        let black = img.data.chunks_exact(3).filter(|p| p == &[0, 0, 0]).count();
        assert!(
            black * 100 < img.data.len() / 3,
            "{name}: {black} black pixels"
        );
    }
    // The simulator's camera is the vehicle's: its frames replay through `vpt run` (the
    // commands need not match, since the simulator's loop gets the scenario's speed).
    let o = run(&sim_dir, &base.join("replay.log"), None);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    assert_eq!(can_frames(&base.join("replay.log")).len(), frames + 1);
}

#[test]
fn a_broken_camera_sidecar_is_a_located_error_not_a_guess() {
    let base = temp_dir("bad-sidecar");
    let frames = base.join("frames");
    synth(&frames, SHUTTLE, 2, 0.3);
    let sidecar = frames.join("camera.ron");
    let text = std::fs::read_to_string(&sidecar).expect("camera.ron");
    std::fs::write(&sidecar, text.replace("pitch_deg: 30.0", "pitch_deg: NaN")).expect("writes");
    for args in [
        vec!["frames", s(&frames), "--out", s(&base.join("out"))],
        vec![
            "run",
            "--config",
            CONFIG,
            "--frames",
            s(&frames),
            "--log",
            s(&base.join("x.log")),
            "--fast",
        ],
    ] {
        let o = vpt(&args);
        assert_eq!(o.status.code(), Some(1), "{args:?}");
        let e = String::from_utf8_lossy(&o.stderr);
        assert!(
            e.contains(&format!("{}:", sidecar.display())) && e.contains("pitch_deg"),
            "{args:?}: {e}"
        );
    }
}
