//! `vpt frame` and `vpt frames` on frames drawn through the park camera.

use std::process::Command;

fn vpt(args: &[&str]) -> (Option<i32>, String, String) {
    let out = Command::new(env!("CARGO_BIN_EXE_vpt"))
        .current_dir("..")
        .args(args)
        .output()
        .expect("vpt runs");
    (
        out.status.code(),
        String::from_utf8_lossy(&out.stdout).into_owned(),
        String::from_utf8_lossy(&out.stderr).into_owned(),
    )
}

/// `vpt frames FRAMES --out OUT --lanes-out LANES` with `more` arguments.
fn frames_with_lanes(
    frames: &std::path::Path,
    out: &std::path::Path,
    lanes: &std::path::Path,
    more: &[&str],
) -> (Option<i32>, String, String) {
    let (f, o, l) = (
        frames.display().to_string(),
        out.display().to_string(),
        lanes.display().to_string(),
    );
    let mut args = vec!["frames", &f, "--out", &o, "--lanes-out", &l];
    args.extend_from_slice(more);
    vpt(&args)
}

#[test]
fn frame_writes_the_pictures_and_frames_the_csv_and_tusimple_lines() {
    let dir = std::env::temp_dir().join(format!("vpt-frames-{}", std::process::id()));
    let frames = dir.join("in");
    synth_park(&frames, 4, &["--offset-m", "0.4"]);
    let pics = dir.join("pics");
    let (code, out, err) = vpt(&[
        "frame",
        frames.join("00000.png").to_str().expect("utf-8"),
        "--out",
        pics.to_str().expect("utf-8"),
    ]);
    assert_eq!(code, Some(0), "{err}");
    let eod: f64 = out
        .split_whitespace()
        .nth(1)
        .and_then(|v| v.parse().ok())
        .expect("EOD value");
    assert!((eod - 0.4).abs() < 0.03, "{out}");
    for f in [
        "birdseye.png",
        "lab_b_clahe.png",
        "hsv_v_clahe.png",
        "hls_l_clahe.png",
        "votes.png",
        "overlay.png",
    ] {
        let bytes = std::fs::read(pics.join(f)).expect("picture");
        assert_eq!(&bytes[..4], b"\x89PNG", "{f}");
    }
    let lanes = dir.join("lanes.json");
    let (code, out, err) = vpt(&[
        "frames",
        frames.to_str().expect("utf-8"),
        "--out",
        dir.join("m").to_str().expect("utf-8"),
        "--repeat",
        "2",
        "--lanes-out",
        lanes.to_str().expect("utf-8"),
        "--h-samples",
        "150,180,220",
    ]);
    assert_eq!(code, Some(0), "{err}");
    assert!(
        out.starts_with("4 frames, each run 2 times for the timing;") && out.contains("total"),
        "{out}"
    );
    let csv = std::fs::read_to_string(dir.join("m/measurements.csv")).expect("csv");
    assert_eq!(
        csv.lines().count(),
        5,
        "a header and the first pass's 4 frames"
    );
    let text = std::fs::read_to_string(&lanes).expect("lanes");
    assert_eq!(text.lines().count(), 4);
    for line in text.lines() {
        let v: serde_json::Value = serde_json::from_str(line).expect("JSON");
        assert!(v["raw_file"].is_string() && v["run_time"].is_number());
        assert_eq!(v["h_samples"], serde_json::json!([150, 180, 220]));
        let lanes = v["lanes"].as_array().expect("lanes");
        assert!(!lanes.is_empty());
        // The centre line 0.4 m right of the camera is right of the image centre, on every row.
        assert!(
            lanes.iter().any(|l| l.as_array().is_some_and(|xs| xs
                .iter()
                .all(|x| x.as_f64().is_some_and(|x| x > 160.0 && x < 320.0)))),
            "{line}"
        );
    }
    let small = dir.join("small.png");
    lane_vision::image::Rgb::new(10, 10)
        .save_png(&small)
        .expect("png");
    let (code, _, err) = vpt(&[
        "frame",
        small.to_str().expect("utf-8"),
        "--out",
        pics.to_str().expect("utf-8"),
    ]);
    assert_eq!(code, Some(1));
    assert!(
        err.contains("frame of 10x10 pixels, the camera gives 320x240"),
        "{err}"
    );
}

#[test]
fn frames_reports_a_bad_frame_and_goes_on() {
    let dir = std::env::temp_dir().join(format!("vpt-frames-bad-{}", std::process::id()));
    let frames = dir.join("in");
    synth_park(&frames, 3, &[]);
    // A truncated PNG between the good ones.
    let good = std::fs::read(frames.join("00000.png")).expect("png");
    std::fs::write(frames.join("00001.png"), &good[..good.len() / 2]).expect("writes");
    let (code, out, err) = vpt(&[
        "frames",
        frames.to_str().expect("utf-8"),
        "--out",
        dir.join("m").to_str().expect("utf-8"),
    ]);
    assert_eq!(code, Some(1), "a bad frame fails the run: {out} {err}");
    assert!(out.starts_with("3 frames (1 bad, left empty)"), "{out}");
    assert!(
        err.contains("bad frame") && err.contains("00001.png"),
        "{err}"
    );
    let csv = std::fs::read_to_string(dir.join("m/measurements.csv")).expect("csv");
    let rows: Vec<&str> = csv.lines().collect();
    assert_eq!(rows.len(), 4, "{csv}");
    assert!(rows[2].ends_with("00001.png,,,,,,,,,,"), "{}", rows[2]);
    let eod: f64 = rows[3]
        .split(',')
        .nth(2)
        .and_then(|v| v.parse().ok())
        .expect("the frame after it is measured");
    assert!((eod - 0.3).abs() < 0.05, "{}", rows[3]);
    // In the TuSimple lines the bad frame has no lane, on the run's rows like every other
    // frame (a scorer reading its rows skipped a frame with none).
    let lanes = dir.join("lanes.json");
    let (code, _, err) =
        frames_with_lanes(&frames, &dir.join("m"), &lanes, &["--h-samples", "150,200"]);
    assert_eq!(code, Some(1), "{err}");
    let text = std::fs::read_to_string(&lanes).expect("lanes");
    let bad = text
        .lines()
        .find(|l| l.contains("00001.png"))
        .expect("the bad frame's line");
    assert!(
        bad.contains("\"lanes\": [], \"h_samples\": [150, 200]"),
        "{bad}"
    );
}

#[test]
fn a_lost_line_is_written_empty_not_as_zeros() {
    let dir = std::env::temp_dir().join(format!("vpt-frames-lost-{}", std::process::id()));
    let frames = dir.join("in");
    synth_park(&frames, 2, &[]);
    // A black frame: nothing to see, the line is lost (the filters only predict).
    lane_vision::image::Rgb::new(320, 240)
        .save_png(&frames.join("00000.png"))
        .expect("png");
    let (code, _, err) = vpt(&[
        "frames",
        frames.to_str().expect("utf-8"),
        "--out",
        dir.join("m").to_str().expect("utf-8"),
    ]);
    assert_eq!(code, Some(0), "{err}");
    let csv = std::fs::read_to_string(dir.join("m/measurements.csv")).expect("csv");
    let rows: Vec<Vec<&str>> = csv.lines().map(|l| l.split(',').collect()).collect();
    assert_eq!(
        rows[0],
        [
            "frame",
            "file",
            "eod_m",
            "eoa_deg",
            "curvature_per_m",
            "windows_seen",
            "confidence",
            "residual_m",
            "lost",
            "crossing_m",
            "red_light",
            "time_ms"
        ]
    );
    assert_eq!(rows[1][8], "true", "{csv}");
    assert_eq!(
        &rows[1][2..5],
        ["", "", ""],
        "no EOD, EOA or curvature: {csv}"
    );
    assert_eq!(rows[1][6], "0", "no evidence");
    assert_eq!(rows[2][8], "false");
    assert!(rows[2][2].parse::<f64>().is_ok(), "{csv}");
    assert_eq!(rows[2][10], "", "no red light gate in this pipeline: {csv}");
}

#[test]
fn frames_says_where_red_light_was_painted_over() {
    // Two real CULane frames: 00030 has no red in view, 01620 the stationary scene's red,
    // white and blue bus beside the ego lane (its view's red pixels counted in
    // docs/lane-vision.md).
    let dir = std::env::temp_dir().join(format!("vpt-frames-red-{}", std::process::id()));
    let frames = dir.join("in");
    std::fs::create_dir_all(&frames).expect("folder");
    for f in ["00030.jpg", "01620.jpg"] {
        std::fs::copy(format!("../testdata/lanes/culane-seq/{f}"), frames.join(f)).expect("copy");
    }
    let run = || {
        vpt(&[
            "frames",
            frames.to_str().expect("utf-8"),
            "--camera",
            "lane-vision/cameras/culane.ron",
            "--pipeline",
            "lane-vision/cameras/culane-pipeline.ron",
            "--out",
            dir.join("m").to_str().expect("utf-8"),
        ])
    };
    let (code, out, err) = run();
    assert_eq!(code, Some(0), "{err}");
    assert!(out.contains("painted over in 1 of 2 frames"), "{out}");
    let csv = std::fs::read_to_string(dir.join("m/measurements.csv")).expect("csv");
    let column: Vec<&str> = csv
        .lines()
        .skip(1)
        .map(|l| l.split(',').nth(10).expect("red_light"))
        .collect();
    assert_eq!(column, ["false", "true"], "{csv}");
    // A bad frame is not counted among the frames looked at.
    std::fs::write(frames.join("01621.jpg"), b"not a JPEG").expect("bad frame");
    let (code, out, _) = run();
    assert_eq!(code, Some(1));
    assert!(out.contains("painted over in 1 of 2 frames"), "{out}");
    let _ = std::fs::remove_dir_all(&dir);
}

/// `--lanes-out` writes every line the pipeline fitted, however few windows saw it: the lines
/// the real-image scoring draws (lane-vision's `tests/common`, which does not round them to
/// whole pixels). Measured against the pipeline itself, run on the same frames in order
/// through the camera `vpt calibrate` fitted.
#[test]
fn frames_writes_every_fitted_line_as_the_pipeline_fits_it() {
    let dir = std::env::temp_dir().join(format!("vpt-frames-every-{}", std::process::id()));
    let frames = dir.join("in");
    std::fs::create_dir_all(&frames).expect("folder");
    let names = ["00210.jpg", "00240.jpg", "00270.jpg"];
    for f in names {
        std::fs::copy(format!("../testdata/lanes/culane-seq/{f}"), frames.join(f)).expect("copy");
    }
    let (camera, settings) = (
        "lane-vision/cameras/culane-calibrated.ron",
        "lane-vision/cameras/culane-pipeline.ron",
    );
    let lanes = dir.join("lanes.json");
    let (code, _, err) = vpt(&[
        "frames",
        frames.to_str().expect("utf-8"),
        "--camera",
        camera,
        "--pipeline",
        settings,
        "--out",
        dir.join("m").to_str().expect("utf-8"),
        "--lanes-out",
        lanes.to_str().expect("utf-8"),
        "--h-samples",
        "330,380,430,480,590",
    ]);
    assert_eq!(code, Some(0), "{err}");
    let written = std::fs::read_to_string(&lanes).expect("lanes");
    let read = |f: &str| std::fs::read_to_string(format!("../{f}")).expect("file");
    let cam = lane_vision::Camera::from_ron(&read(camera), camera).expect("camera");
    let cfg = lane_vision::PipelineConfig::from_ron(&read(settings), settings).expect("pipeline");
    let mut p = lane_vision::LanePipeline::new(cam, cfg).expect("pipeline");
    // Up to the bottom edge, row 590 of 590, as CULane's labels give it.
    let rows = [330.0, 380.0, 430.0, 480.0, 590.0];
    let mut at_bottom = 0;
    let mut fewest = usize::MAX;
    assert_eq!(written.lines().count(), names.len(), "{written}");
    for (name, line) in names.iter().zip(written.lines()) {
        assert!(
            line.contains(&format!("\"raw_file\": \"{name}\"")),
            "{name}: {line}"
        );
        let img = lane_vision::image::Rgb::load(&frames.join(name)).expect("frame");
        p.process(&img).expect("frame");
        let expected: Vec<String> = p
            .fits()
            .iter()
            .flatten()
            .map(|f| {
                fewest = fewest.min(f.windows_seen);
                let drawn = p.line_in_image(f, &rows, 100.0);
                at_bottom += usize::from(drawn[4].is_some());
                let xs: Vec<String> = drawn
                    .iter()
                    .map(|x| format!("{}", x.map_or(-2.0, f64::round)))
                    .collect();
                format!("[{}]", xs.join(", "))
            })
            .collect();
        let want = format!("\"lanes\": [{}]", expected.join(", "));
        assert!(
            line.contains(&want),
            "{name}: wrote {line}, the pipeline has {want}"
        );
    }
    assert!(at_bottom > 0, "no line drawn to the bottom edge: {written}");
    // A line fitted from 2 windows (here the right line, a dashed one with one dash in view)
    // is written too: these frames hold one.
    assert!(
        fewest < 3,
        "no line from fewer than 3 windows in these frames"
    );
    let _ = std::fs::remove_dir_all(&dir);
}

/// A folder of folders of frames (CULane's driver / video / frames) is run as sequences, each
/// afresh as if alone and through its own folder's camera, in name order, its frames named by
/// their path below the folder (valid JSON and CSV whatever the name); a link to a folder above
/// is not followed; a folder with no frames anywhere is refused by name.
#[test]
fn frames_runs_a_tree_of_sequences_each_afresh() {
    let dir = std::env::temp_dir().join(format!("vpt-frames-tree-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    let tree = dir.join("in");
    synth_park(&tree.join("drive-a"), 3, &["--offset-m", "0.4"]);
    // A name with a comma and a combining accent (as macOS writes an accented letter).
    let b = tree.join("drive-b").join("video, cafe\u{301}");
    synth_park(&b, 3, &["--offset-m=-0.3"]);
    std::os::unix::fs::symlink(&tree, tree.join("drive-b").join("loop")).expect("link");
    // Another camera's frames, with their own camera.ron.
    let c = tree.join("drive-c");
    let (code, _, err) = vpt(&[
        "synth",
        "--camera",
        "lane-vision/cameras/shuttle.ron",
        "--out",
        c.to_str().expect("utf-8"),
        "--count",
        "2",
    ]);
    assert_eq!(code, Some(0), "{err}");
    let lanes = dir.join("lanes.json");
    let run = |folder: &std::path::Path, out: &str| {
        vpt(&[
            "frames",
            folder.to_str().expect("utf-8"),
            "--out",
            dir.join(out).to_str().expect("utf-8"),
            "--lanes-out",
            lanes.to_str().expect("utf-8"),
        ])
    };
    let (code, out, err) = run(&tree, "tree");
    assert_eq!(code, Some(0), "{err}");
    assert!(out.contains("8 frames in 3 sequences"), "{out}");
    let written = std::fs::read_to_string(&lanes).expect("lanes");
    let raw: Vec<String> = written
        .lines()
        .map(|l| {
            let v: serde_json::Value = serde_json::from_str(l).expect("a JSON line");
            v["raw_file"].as_str().expect("raw_file").to_string()
        })
        .collect();
    let b_name = "drive-b/video, cafe\u{301}";
    assert_eq!(
        raw,
        [
            "drive-a/00000.png".to_string(),
            "drive-a/00001.png".to_string(),
            "drive-a/00002.png".to_string(),
            format!("{b_name}/00000.png"),
            format!("{b_name}/00001.png"),
            format!("{b_name}/00002.png"),
            "drive-c/00000.png".to_string(),
            "drive-c/00001.png".to_string(),
        ]
    );
    // Each sequence measures as it does alone: nothing carried over, its own camera.
    let values = |out: &str| -> Vec<String> {
        let csv = std::fs::read_to_string(dir.join(out).join("measurements.csv")).expect("csv");
        csv.lines()
            .skip(1)
            .map(|l| {
                // Every column but the index, the file (quoted where it holds a comma) and the
                // time.
                let c: Vec<&str> = l.rsplitn(11, ',').collect();
                assert_eq!(c.len(), 11, "{l}");
                c[1..10].join(",")
            })
            .collect()
    };
    let tree_values = values("tree");
    assert_eq!(tree_values.len(), 8);
    let csv = std::fs::read_to_string(dir.join("tree").join("measurements.csv")).expect("csv");
    assert!(
        csv.contains(&format!("\"{}/00000.png\"", b.display())),
        "{csv}"
    );
    for (folder, from) in [(b.as_path(), 3), (c.as_path(), 6)] {
        let (code, _, err) = run(folder, "alone");
        assert_eq!(code, Some(0), "{err}");
        let alone = values("alone");
        assert_eq!(
            tree_values[from..from + alone.len()],
            alone[..],
            "{}",
            folder.display()
        );
    }
    assert_ne!(tree_values[0], tree_values[3], "the drives differ");
    // A tree of one sequence: through that sequence's own camera, as when run alone (it was
    // measured through the tree's camera, the default park one: silently wrong).
    let only = dir.join("only");
    let (code, _, err) = vpt(&[
        "synth",
        "--camera",
        "lane-vision/cameras/shuttle.ron",
        "--out",
        only.join("drive").join("seq").to_str().expect("utf-8"),
        "--count",
        "2",
    ]);
    assert_eq!(code, Some(0), "{err}");
    let (code, _, err) = run(&only, "only");
    assert_eq!(code, Some(0), "{err}");
    let tree_of_one = values("only");
    let (code, _, err) = run(&only.join("drive").join("seq"), "alone");
    assert_eq!(code, Some(0), "{err}");
    assert_eq!(tree_of_one, values("alone"));
    // A stray picture at the tree's top: only it is run, and the command says what it left.
    std::fs::copy(tree.join("drive-a/00000.png"), tree.join("thumb.png")).expect("copies");
    let (code, out, err) = run(&tree, "top");
    assert_eq!(code, Some(0), "{err}");
    assert!(out.starts_with("1 frames;"), "{out}");
    assert!(
        err.contains("only they are run, not its 2 folder(s) of frames")
            && err.contains("drive-a")
            && err.contains("drive-c"),
        "{err}"
    );
    std::fs::remove_file(tree.join("thumb.png")).expect("removes");
    // --lanes-out onto the run's own CSV, a frame or a camera file is refused, nothing written.
    let frame = tree.join("drive-a/00001.png");
    let before = std::fs::read(&frame).expect("frame");
    for (target, says) in [
        (dir.join("tree/measurements.csv"), "the measurements CSV"),
        (
            dir.join("tree/../tree/measurements.csv"),
            "the measurements CSV",
        ),
        (frame.clone(), "a frame"),
        (c.join("camera.ron"), "a folder's camera file"),
    ] {
        let (code, _, err) = vpt(&[
            "frames",
            tree.to_str().expect("utf-8"),
            "--out",
            dir.join("tree").to_str().expect("utf-8"),
            "--lanes-out",
            target.to_str().expect("utf-8"),
        ]);
        assert_eq!(code, Some(1), "{}: {err}", target.display());
        assert!(err.contains(says) && err.contains("overwritten"), "{err}");
    }
    assert_eq!(std::fs::read(&frame).expect("frame"), before);
    // A sequence whose camera.ron is not a camera is reported and passed by; the rest run.
    let broken = tree.join("drive-d");
    std::fs::create_dir_all(&broken).expect("dir");
    std::fs::copy(tree.join("drive-a/00000.png"), broken.join("00000.png")).expect("copies");
    std::fs::write(broken.join("camera.ron"), "Homography(width_px: NaN)").expect("writes");
    let (code, out, err) = run(&tree, "broken");
    assert_eq!(code, Some(1), "{err}");
    assert!(
        err.contains("sequence") && err.contains("drive-d passed by") && err.contains("camera.ron"),
        "{err}"
    );
    assert!(
        out.contains("8 frames in 4 sequences") && out.contains("1 sequence(s) passed by"),
        "{out}"
    );
    std::fs::remove_dir_all(&broken).expect("removes");
    // An unreadable folder is reported and passed by; the rest run; the status says so. Root
    // reads every folder, so as root the command runs without that power (`setpriv`).
    let locked = tree.join("drive-0-locked");
    std::fs::create_dir_all(locked.join("video")).expect("folders");
    use std::os::unix::fs::{MetadataExt, PermissionsExt};
    std::fs::set_permissions(&locked, std::fs::Permissions::from_mode(0o000)).expect("chmod");
    let root = std::fs::metadata("/proc/self").is_ok_and(|m| m.uid() == 0);
    let setpriv = Command::new("setpriv").arg("--help").output().is_ok();
    if root && !setpriv {
        // Root reads every folder; without setpriv there is no folder it cannot read.
        println!("setpriv (util-linux) not found: the unreadable folder is not tried as root");
        std::fs::set_permissions(&locked, std::fs::Permissions::from_mode(0o755)).expect("chmod");
        std::fs::remove_dir_all(&locked).expect("removes");
        let _ = std::fs::remove_dir_all(&dir);
        return;
    }
    let mut cmd = if root {
        let mut c = Command::new("setpriv");
        c.arg("--bounding-set=-dac_override,-dac_read_search")
            .arg(env!("CARGO_BIN_EXE_vpt"));
        c
    } else {
        Command::new(env!("CARGO_BIN_EXE_vpt"))
    };
    let ran = cmd
        .current_dir("..")
        .args(["frames", tree.to_str().expect("utf-8"), "--out"])
        .arg(dir.join("locked"))
        .output();
    std::fs::set_permissions(&locked, std::fs::Permissions::from_mode(0o755)).expect("chmod");
    let ran = ran
        .expect("vpt runs (as root: setpriv, of util-linux, drops the power to read any folder)");
    let (out, err) = (
        String::from_utf8_lossy(&ran.stdout),
        String::from_utf8_lossy(&ran.stderr),
    );
    assert_eq!(ran.status.code(), Some(1), "{err}");
    assert!(
        out.contains("8 frames in 3 sequences")
            && out.contains("1 folder(s) unreadable, passed by"),
        "{out}"
    );
    assert!(
        err.contains("unreadable folder, passed by") && err.contains("drive-0-locked"),
        "{err}"
    );
    std::fs::remove_dir_all(&locked).expect("removes");
    let empty = dir.join("empty");
    std::fs::create_dir_all(empty.join("nothing")).expect("folders");
    let (code, _, err) = run(&empty, "none");
    assert_eq!(code, Some(1), "{err}");
    assert!(err.contains("nor folders of them"), "{err}");
    let _ = std::fs::remove_dir_all(&dir);
}

/// `count` park frames drawn into `frames` (`vpt synth`, with `more` arguments).
fn synth_park(frames: &std::path::Path, count: usize, more: &[&str]) {
    let count = count.to_string();
    let mut args = vec![
        "synth",
        "--camera",
        "lane-vision/cameras/park.ron",
        "--out",
        frames.to_str().expect("utf-8"),
        "--count",
        &count,
    ];
    args.extend_from_slice(more);
    let (code, _, err) = vpt(&args);
    assert_eq!(code, Some(0), "{err}");
}

/// `--beyond-m` and `--h-samples` take what they can mean: a distance of [0, 10000] m, rows
/// of the camera's image; NaN, infinities and rows outside the image are refused by name (they
/// were taken, and wrote lines drawn to nowhere).
#[test]
fn frames_refuses_rows_and_distances_that_mean_nothing() {
    let dir = std::env::temp_dir().join(format!("vpt-frames-args-{}", std::process::id()));
    let frames = dir.join("in");
    synth_park(&frames, 1, &[]);
    let lanes = dir.join("lanes.json");
    for (arg, says) in [
        ("--beyond-m=NaN", "--beyond-m"),
        ("--beyond-m=inf", "--beyond-m"),
        ("--beyond-m=1e9", "--beyond-m"),
        ("--h-samples=-5,100", "'-5'"),
        ("--h-samples=100,NaN", "'NaN'"),
        ("--h-samples=100,240.5", "'240.5'"),
        // A typo in a long list (42 for 220): rows run one way, down the image or up it.
        ("--h-samples=150,180,42", "42 follows 180"),
        ("--h-samples=150,150", "row 150 repeated"),
        ("--h-samples=200,180,190", "190 follows 180"),
        // Played once whatever it said, before: a folder played no times is no run.
        ("--repeat=0", "--repeat"),
    ] {
        let (code, _, err) = frames_with_lanes(&frames, &dir.join("out"), &lanes, &[arg]);
        assert_ne!(code, Some(0), "{arg}: taken");
        assert_ne!(code, Some(101), "{arg}: {err}");
        assert!(err.contains(says), "{arg}: {err}");
    }
    let (code, _, err) = frames_with_lanes(
        &frames,
        &dir.join("out"),
        &lanes,
        &["--h-samples=0,239,240", "--beyond-m=0"],
    );
    assert_eq!(code, Some(0), "{err}");
    // Bottom-up, as CULane lists its rows: taken, and written in the order given.
    let (code, _, err) = frames_with_lanes(
        &frames,
        &dir.join("out"),
        &lanes,
        &["--h-samples=230,200,150"],
    );
    assert_eq!(code, Some(0), "{err}");
    let text = std::fs::read_to_string(&lanes).expect("lanes written");
    assert!(text.contains("\"h_samples\": [230, 200, 150]"), "{text}");
    // Rows without a file to write them to are a mistake, not a choice.
    let (code, _, err) = vpt(&[
        "frames",
        frames.to_str().expect("utf-8"),
        "--out",
        dir.join("out").to_str().expect("utf-8"),
        "--h-samples=150,200",
    ]);
    assert_eq!(code, Some(2), "{err}");
    assert!(err.contains("--lanes-out"), "{err}");
    let _ = std::fs::remove_dir_all(&dir);
}

/// A road camera's frames run without `--pipeline` go through the built-in settings, made for
/// the park shuttle's camera, and lose the lane in every frame: the run says so, naming the
/// settings that ran, and counts the lost frames (it said only "90 frames", exit 0).
#[test]
fn every_frame_lost_says_which_settings_ran() {
    let dir = std::env::temp_dir().join(format!("vpt-frames-all-lost-{}", std::process::id()));
    let culane =
        std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../testdata/lanes/culane-seq");
    let frames = dir.join("in");
    std::fs::create_dir_all(&frames).expect("dir");
    for name in ["00000.jpg", "00030.jpg", "00060.jpg"] {
        std::fs::copy(culane.join(name), frames.join(name)).expect("copy a frame");
    }
    let camera = "lane-vision/cameras/culane.ron";
    let args = |pipeline: Option<&'static str>| {
        let mut a = vec![
            "frames".to_string(),
            frames.display().to_string(),
            "--camera".to_string(),
            camera.to_string(),
            "--out".to_string(),
            dir.join("out").display().to_string(),
        ];
        if let Some(p) = pipeline {
            a.extend(["--pipeline".to_string(), p.to_string()]);
        }
        a
    };
    let run = |a: Vec<String>| {
        let refs: Vec<&str> = a.iter().map(String::as_str).collect();
        vpt(&refs)
    };
    let (code, out, err) = run(args(None));
    assert_eq!(code, Some(0), "{err}");
    assert!(out.contains("the lane lost in 3 of 3 frames"), "{out}");
    assert!(
        err.contains("lost in every frame") && err.contains("built-in settings"),
        "{err}"
    );
    let (code, out, err) = run(args(Some("lane-vision/cameras/culane-pipeline.ron")));
    assert_eq!(code, Some(0), "{err}");
    assert!(
        out.starts_with("3 frames;") && !out.contains("lane lost"),
        "{out}"
    );
    assert!(!err.contains("lost in every frame"), "{err}");
    let _ = std::fs::remove_dir_all(&dir);
}

/// A folder whose `camera.ron` is not a file (a folder by that name) is refused, not read
/// through the default camera without a word.
#[test]
fn a_camera_ron_that_is_not_a_file_is_refused() {
    let dir = std::env::temp_dir().join(format!("vpt-frames-sidecar-{}", std::process::id()));
    let frames = dir.join("in");
    synth_park(&frames, 1, &[]);
    let sidecar = frames.join("camera.ron");
    let _ = std::fs::remove_file(&sidecar);
    std::fs::create_dir_all(&sidecar).expect("a folder named camera.ron");
    let (code, _, err) = vpt(&[
        "frames",
        frames.to_str().expect("utf-8"),
        "--out",
        dir.join("out").to_str().expect("utf-8"),
    ]);
    assert_eq!(code, Some(1), "{err}");
    assert!(
        err.contains("camera.ron") && err.contains("not a file"),
        "{err}"
    );
    let _ = std::fs::remove_dir_all(&dir);
}

/// A camera the pipeline file's online calibration cannot hold (a homography straight down on
/// the ground, whose lines never meet, with no `vanishing_point_px`) is refused naming the
/// pipeline file and the field to give.
#[test]
fn a_camera_the_online_calibration_cannot_hold_is_refused_with_the_pipeline_file() {
    let dir = std::env::temp_dir().join(format!("vpt-frame-flat-{}", std::process::id()));
    std::fs::create_dir_all(&dir).expect("dir");
    let camera = dir.join("flat.ron");
    std::fs::write(
        &camera,
        "Homography(width_px: 1640, height_px: 590,\n    image_points: [(600.0, 500.0), (900.0, 500.0), (900.0, 300.0), (600.0, 300.0)],\n    ground_points: [(-1.5, 8.0), (1.5, 8.0), (1.5, 12.0), (-1.5, 12.0)],\n)\n",
    )
    .expect("writes");
    let (code, _, err) = vpt(&[
        "frame",
        "testdata/lanes/culane-seq/00000.jpg",
        "--camera",
        camera.to_str().expect("utf-8"),
        "--pipeline",
        "lane-vision/cameras/culane-pipeline.ron",
        "--out",
        dir.join("out").to_str().expect("utf-8"),
    ]);
    assert_ne!(code, Some(0), "{err}");
    assert!(
        err.contains("lane-vision/cameras/culane-pipeline.ron: online:")
            && err.contains("vanishing_point_px"),
        "{err}"
    );
    let _ = std::fs::remove_dir_all(&dir);
}

/// What `vpt frame`, `vpt frames` and `vpt synth` write never lands on what they read: a
/// picture named as the frame it was drawn from, a link to an input at an output's place
/// (replaced, not written through), a hard link to the pipeline file as `--lanes-out`, a
/// label file; a device as a frame or a camera is refused before it is read; `vpt synth`
/// wants a new or empty folder (found by a helper trying the commands).
#[test]
fn outputs_never_overwrite_inputs() {
    let dir = std::env::temp_dir().join(format!("vpt-frames-outputs-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    let frames = dir.join("in");
    synth_park(&frames, 2, &[]);
    let s = |p: &std::path::Path| p.to_str().expect("utf-8").to_string();
    // A frame named as a picture, its pictures asked for in its own folder.
    let own = frames.join("overlay.png");
    std::fs::copy(frames.join("00000.png"), &own).expect("copies");
    let before = std::fs::read(&own).expect("frame");
    let (code, _, err) = vpt(&["frame", &s(&own), "--out", &s(&frames)]);
    assert_eq!(code, Some(1), "{err}");
    assert!(err.contains("is the frame of this run"), "{err}");
    assert_eq!(std::fs::read(&own).expect("frame"), before);
    std::fs::remove_file(&own).expect("removes");
    // A link to the folder's camera.ron at an output's place: it is the camera, refused.
    let pics = dir.join("pics");
    std::fs::create_dir_all(&pics).expect("dir");
    let camera = frames.join("camera.ron");
    let camera_text = std::fs::read(&camera).expect("camera");
    std::os::unix::fs::symlink(&camera, pics.join("votes.png")).expect("link");
    let (code, _, err) = vpt(&["frame", &s(&frames.join("00000.png")), "--out", &s(&pics)]);
    assert_eq!(code, Some(1), "a link to an input is the input: {err}");
    assert!(err.contains("its camera file"), "{err}");
    std::fs::remove_file(pics.join("votes.png")).expect("removes");
    let other = dir.join("other.txt");
    std::fs::write(&other, "keep").expect("writes");
    std::os::unix::fs::symlink(&other, pics.join("votes.png")).expect("link");
    let m = dir.join("m");
    std::fs::create_dir_all(&m).expect("dir");
    std::os::unix::fs::symlink(&camera, m.join("measurements.csv")).expect("link");
    let (code, _, err) = vpt(&["frame", &s(&frames.join("00000.png")), "--out", &s(&pics)]);
    assert_eq!(code, Some(0), "{err}");
    assert_eq!(std::fs::read_to_string(&other).expect("other"), "keep");
    assert_eq!(
        &std::fs::read(pics.join("votes.png")).expect("votes")[..4],
        b"\x89PNG"
    );
    // vpt frames: its CSV's place linked to the camera; a hard link to the pipeline file
    // and a label file as --lanes-out.
    let (code, _, err) = vpt(&["frames", &s(&frames), "--out", &s(&m)]);
    assert_eq!(code, Some(0), "{err}");
    assert_eq!(std::fs::read(&camera).expect("camera"), camera_text);
    let pipeline = dir.join("pipeline.ron");
    // The default settings, as a file.
    std::fs::write(&pipeline, "()").expect("pipeline file");
    let hard = dir.join("lanes.json");
    std::fs::hard_link(&pipeline, &hard).expect("link");
    for (lanes, says) in [
        (hard.clone(), "is the pipeline file"),
        (frames.join("00001.lines.txt"), "a CULane label file"),
    ] {
        let (code, _, err) = vpt(&[
            "frames",
            &s(&frames),
            "--out",
            &s(&m),
            "--pipeline",
            &s(&pipeline),
            "--lanes-out",
            &s(&lanes),
        ]);
        assert_eq!(code, Some(1), "{err}");
        assert!(err.contains(says), "{err}");
    }
    // Named as frames but no files: reported and counted, the run's status 1.
    std::os::unix::fs::symlink(dir.join("gone.png"), frames.join("00005.png")).expect("link");
    std::fs::create_dir_all(frames.join("00006.jpg")).expect("a folder named as a frame");
    let (code, out, err) = vpt(&["frames", &s(&frames), "--out", &s(&m)]);
    assert_eq!(code, Some(1), "{err}");
    assert!(
        err.contains("not a frame, passed by") && err.contains("00005.png"),
        "{err}"
    );
    assert!(
        out.contains("2 frames; 2 named as frames but not files, passed by"),
        "{out}"
    );
    std::fs::remove_file(frames.join("00005.png")).expect("removes");
    std::fs::remove_dir(frames.join("00006.jpg")).expect("removes");
    // Hidden files are no frames (a write cut short leaves `.vpt-...-overlay.png`).
    std::fs::copy(
        frames.join("00000.png"),
        frames.join(".vpt-1-2-3-overlay.png"),
    )
    .expect("copies");
    let (code, out, err) = vpt(&["frames", &s(&frames), "--out", &s(&m)]);
    assert_eq!(code, Some(0), "{err}");
    assert!(out.starts_with("2 frames;"), "{out}");
    std::fs::remove_file(frames.join(".vpt-1-2-3-overlay.png")).expect("removes");
    // A stream as --lanes-out is written to, not replaced (renaming onto /dev/stdout would
    // replace the link itself, as root for the whole machine).
    let (code, out, err) = vpt(&[
        "frames",
        &s(&frames),
        "--out",
        &s(&m),
        "--lanes-out",
        "/dev/stdout",
    ]);
    assert_eq!(code, Some(0), "{err}");
    assert_eq!(out.matches("\"raw_file\"").count(), 2, "{out}");
    assert!(std::fs::symlink_metadata("/dev/stdout").is_ok_and(|m| !m.is_file()));
    // TuSimple's labels as --lanes-out: refused (they are what predictions are scored against).
    let labels = dir.join("label_data.json");
    std::fs::copy("../testdata/lanes/tusimple/label_data.json", &labels).expect("copies");
    let (code, _, err) = vpt(&[
        "frames",
        &s(&frames),
        "--out",
        &s(&m),
        "--lanes-out",
        &s(&labels),
    ]);
    assert_eq!(code, Some(1), "{err}");
    assert!(err.contains("it holds TuSimple labels"), "{err}");
    // A device as the frame or the camera: refused before reading (it read until memory ran
    // out).
    let (code, _, err) = vpt(&["frame", "/dev/zero", "--out", &s(&pics)]);
    assert_eq!(code, Some(1), "{err}");
    assert!(err.contains("not a regular file"), "{err}");
    let (code, _, err) = vpt(&[
        "frames",
        &s(&frames),
        "--camera",
        "/dev/zero",
        "--out",
        &s(&m),
    ]);
    assert_eq!(code, Some(1), "{err}");
    assert!(err.contains("not a regular file"), "{err}");
    // A frame of another camera's size names the frame and the camera assumed.
    let small = dir.join("small").join("f.png");
    std::fs::create_dir_all(small.parent().expect("folder")).expect("dir");
    lane_vision::image::Rgb::new(10, 10)
        .save_png(&small)
        .expect("png");
    let (code, _, err) = vpt(&[
        "frame",
        &s(&small),
        "--camera",
        "lane-vision/cameras/culane.ron",
        "--out",
        &s(&pics),
    ]);
    assert_eq!(code, Some(1), "{err}");
    assert!(
        err.contains("f.png") && err.contains("through lane-vision/cameras/culane.ron"),
        "{err}"
    );
    // vpt synth: a folder of frames is not written into; numbers that draw nothing refused.
    let (code, _, err) = vpt(&["synth", "--out", &s(&frames), "--count", "1"]);
    assert_eq!(code, Some(1), "{err}");
    assert!(err.contains("not empty"), "{err}");
    assert_eq!(std::fs::read(&camera).expect("camera"), camera_text);
    for (arg, says) in [("--offset-m=NaN", "--offset-m"), ("--count=0", "--count")] {
        let (code, _, err) = vpt(&["synth", "--out", &s(&dir.join("new")), arg]);
        assert_eq!(code, Some(1), "{arg}: {err}");
        assert!(err.contains(says), "{arg}: {err}");
    }
    let _ = std::fs::remove_dir_all(&dir);
}

/// A camera and settings from a shell's pipe (`--camera <(git show HEAD:...)`) are read: a
/// pipe is opened without waiting and read to its end, within the bound of a text file.
#[test]
fn a_camera_from_a_shells_pipe_is_read() {
    let dir = std::env::temp_dir().join(format!("vpt-frames-pipe-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    let frames = dir.join("in");
    synth_park(&frames, 2, &[]);
    let script = format!(
        "'{}' frames '{}' --camera <(cat lane-vision/cameras/park.ron) --pipeline <(echo '()') --out '{}'",
        env!("CARGO_BIN_EXE_vpt"),
        frames.display(),
        dir.join("out").display()
    );
    let Ok(out) = Command::new("bash")
        .current_dir("..")
        .args(["-c", &script])
        .output()
    else {
        println!("no bash here: the shell's pipe is not tried");
        return;
    };
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(0), "{err}");
    assert!(
        String::from_utf8_lossy(&out.stdout).starts_with("2 frames;"),
        "{err}"
    );
    let _ = std::fs::remove_dir_all(&dir);
}
