//! No command writes over a file it reads, and streams are read within bounds: `vpt run
//! --log`, `vpt rules import/export -o`, `vpt sim --json`, `vpt merge -o`, `vpt can decode
//! --log` (found by a helper trying the commands as a tired engineer).

use std::path::Path;
use std::process::Command;

fn vpt(args: &[&str]) -> (Option<i32>, String) {
    let out = Command::new(env!("CARGO_BIN_EXE_vpt"))
        .args(args)
        .output()
        .expect("vpt runs");
    (
        out.status.code(),
        String::from_utf8_lossy(&out.stderr).into_owned(),
    )
}

fn s(p: &Path) -> &str {
    p.to_str().expect("utf-8")
}

/// A scratch folder of this test's own.
fn scratch(name: &str) -> std::path::PathBuf {
    let dir = std::env::temp_dir().join(format!("vpt-outputs-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).expect("dir");
    dir
}

#[test]
fn vpt_run_log_never_lands_on_an_input_and_a_refused_run_leaves_it_alone() {
    let dir = scratch("run");
    // A copy of the shipped vehicle files, so that a failure harms nothing shipped.
    let cfg = dir.join("cfg");
    std::fs::create_dir_all(&cfg).expect("dir");
    std::fs::copy("configs/vehicle.ron", cfg.join("vehicle.ron")).expect("copies");
    let vehicle = std::fs::read_to_string(cfg.join("vehicle.ron")).expect("vehicle");
    // Its relative paths, rewritten to the repository's files.
    let here = std::env::current_dir().expect("cwd");
    let vehicle = vehicle
        .replace(
            "\"../../lane-vision",
            &format!("\"{}/../lane-vision", here.display()),
        )
        .replace("\"../frames", &format!("\"{}/frames", here.display()))
        .replace(
            "\"../../rulesets",
            &format!("\"{}/../rulesets", here.display()),
        );
    std::fs::write(cfg.join("vehicle.ron"), &vehicle).expect("writes");
    let frames = dir.join("frames");
    let (code, err) = vpt(&[
        "synth",
        "--camera",
        "../lane-vision/cameras/shuttle.ron",
        "--out",
        s(&frames),
        "--count",
        "3",
    ]);
    assert_eq!(code, Some(0), "{err}");
    let config = cfg.join("vehicle.ron");
    let run = |log: &Path, more: &[&str]| {
        let mut args = vec![
            "run",
            "--config",
            s(&config),
            "--frames",
            s(&frames),
            "--fast",
            "--log",
            s(log),
        ];
        args.extend_from_slice(more);
        vpt(&args)
    };
    let (code, err) = run(&dir.join("ok.log"), &[]);
    assert_eq!(code, Some(0), "the copied configuration runs: {err}");
    let frame = frames.join("00001.png");
    let link = dir.join("link.log");
    std::os::unix::fs::symlink(&config, &link).expect("link");
    for (log, says) in [
        (config.clone(), "the vehicle file"),
        (frame.clone(), "a file of the frames' folder"),
        (frames.join("camera.ron"), "a file of the frames' folder"),
        (link.clone(), "the vehicle file"),
    ] {
        let before = std::fs::read(&log).expect("input");
        let (code, err) = run(&log, &[]);
        assert_eq!(code, Some(1), "{}: {err}", log.display());
        assert!(err.contains(says) && err.contains("overwritten"), "{err}");
        assert_eq!(
            std::fs::read(&log).expect("input"),
            before,
            "{}",
            log.display()
        );
    }
    // A run refused for its recording folder leaves the log as it was (it was emptied).
    let keep = dir.join("keep.log");
    std::fs::write(&keep, "precious").expect("writes");
    let (code, err) = run(&keep, &["--record", s(&frames)]);
    assert_eq!(code, Some(1), "{err}");
    assert!(err.contains("not empty"), "{err}");
    assert_eq!(std::fs::read_to_string(&keep).expect("log"), "precious");
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn conversions_simulations_and_merges_never_write_over_what_they_read() {
    let dir = scratch("convert");
    let fis = dir.join("tipper.fis");
    std::fs::copy("../testdata/fuzzylite/engines/tipper.fis", &fis).expect("copies");
    // A RON ruleset FLL can say: the tipper imported.
    let ron = dir.join("tipper.ron");
    let (code, err) = vpt(&["rules", "import", s(&fis), "-o", s(&ron)]);
    assert_eq!(code, Some(0), "{err}");
    let scenario = dir.join("tiny.ron");
    std::fs::write(&scenario, "(name: \"tiny\")").expect("writes");
    let shard = dir.join("x.jsonl");
    std::fs::write(&shard, "{}\n").expect("writes");
    for (args, file, says) in [
        (
            vec!["rules", "import", s(&fis), "-o", s(&fis)],
            &fis,
            "the ruleset read",
        ),
        (
            vec!["rules", "export", s(&ron), "--to", "fll", "-o", s(&ron)],
            &ron,
            "the ruleset read",
        ),
        (
            vec![
                "sim",
                "--scenario",
                s(&scenario),
                "--controller",
                "configs/set-v.ron",
                "--out",
                s(&dir.join("simout")),
                "--json",
                s(&scenario),
            ],
            &scenario,
            "the scenario",
        ),
        (
            vec!["merge", s(&shard), "-o", s(&shard)],
            &shard,
            "a shard file",
        ),
    ] {
        let before = std::fs::read(file).expect("input");
        let (code, err) = vpt(&args);
        assert_eq!(code, Some(1), "{args:?}: {err}");
        assert!(
            err.contains(says) && err.contains("overwritten"),
            "{args:?}: {err}"
        );
        assert_eq!(std::fs::read(file).expect("input"), before, "{args:?}");
    }
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn can_decode_reads_logs_within_bounds() {
    let dir = scratch("decode");
    let dbc = "frames/park_steering.dbc";
    // A device is refused before reading (it read 8 GB in 8 s).
    let (code, err) = vpt(&["can", "decode", "--dbc", dbc, "--log", "/dev/zero"]);
    assert_eq!(code, Some(1), "{err}");
    assert!(err.contains("not a file or a FIFO"), "{err}");
    // A line of 1 MB is one bad line, not 1 MB held; the line after it is read.
    let log = dir.join("long.log");
    let mut text = "A".repeat(1 << 20);
    text.push_str("\n(1.0) can0 120#0000000000000000\n");
    std::fs::write(&log, text).expect("writes");
    let out = Command::new(env!("CARGO_BIN_EXE_vpt"))
        .args(["can", "decode", "--dbc", dbc, "--log", s(&log)])
        .output()
        .expect("vpt runs");
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(
        err.contains(":1: over 4096 bytes: not a candump line"),
        "{err}"
    );
    assert!(!err.contains(":2:"), "the next line decodes: {err}");
    let _ = std::fs::remove_dir_all(&dir);
}
