//! `vpt calibrate` on the CULane sequence's tuning frames (00000-01320), with residuals on
//! its validation frames (01350-02670), and its located errors.

use std::process::Command;

use lane_vision::camera::Camera;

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

/// The `spread X m` figure of the report line starting with `prefix`.
fn spread(report: &str, prefix: &str) -> f64 {
    let line = report
        .lines()
        .find(|l| l.trim_start().starts_with(prefix))
        .unwrap_or_else(|| panic!("no `{prefix}` line in\n{report}"));
    let after = line.split("spread").nth(1).expect("spread");
    after
        .split_whitespace()
        .next()
        .expect("number")
        .parse()
        .expect("a number")
}

/// `vpt calibrate` of the CULane sequence from `culane.ron`, fitted on its tuning part, with
/// `more` arguments.
fn calibrate_culane_tuning(more: &[&str]) -> (Option<i32>, String, String) {
    calibrate_culane_tuning_as("00000..01320", more)
}

#[test]
fn calibrate_fits_the_culane_tuning_frames_and_the_lane_keeps_its_width() {
    let dir = std::env::temp_dir().join(format!("vpt-calibrate-{}", std::process::id()));
    std::fs::create_dir_all(&dir).expect("temp dir");
    let ron = dir.join("culane-fitted.ron");
    let (code, out, err) = calibrate_culane_tuning(&[
        "--validate",
        "01350..02670",
        "--lane-width-m",
        "3.75",
        "--out",
        ron.to_str().expect("utf-8"),
    ]);
    assert_eq!(code, Some(0), "{out}{err}");
    let text = std::fs::read_to_string(&ron).expect("written");
    let cam = Camera::from_ron(&text, "culane-fitted.ron").expect("loads");
    assert!(cam.masked(800.0, 580.0), "the hood mask is kept");
    // Measured: the shipped camera's ego lane narrows 0.53 m (tune) / 0.57 m (validate)
    // between 10 and 30 m; the fitted one 0.04 m / 0.01 m.
    let before_tune = spread(&out, "tune, lane-vision/cameras/culane.ron");
    let after_tune = spread(&out, "tune, fitted");
    let before_val = spread(&out, "validate, lane-vision/cameras/culane.ron");
    let after_val = spread(&out, "validate, fitted");
    assert!(before_tune > 0.4 && before_val > 0.4, "{out}");
    assert!(after_tune < 0.1, "{out}");
    assert!(after_val < 0.1, "{out}");
    assert!(after_val < before_val / 4.0, "{out}");
    std::fs::remove_dir_all(&dir).ok();
}

/// Left out, the lane width is the one the shipped CULane pipeline's lines start on (3.75 m,
/// `lane_vision::calibrate::DEFAULT_LANE_WIDTH_M`): a camera fitted for 3.6 m read every lane
/// 4% narrower than the pipeline's settings were chosen for, and lost 3 lines on each part.
#[test]
fn calibrate_assumes_the_lane_the_shipped_pipeline_starts_on() {
    let (code, out, err) = calibrate_culane_tuning(&[]);
    assert_eq!(code, Some(0), "{out}{err}");
    assert!(out.contains("(lane width 3.75 m)"), "{out}");
    // The fitted lane reads that width over 10-30 m.
    let line = out
        .lines()
        .find(|l| l.trim_start().starts_with("tune, fitted"))
        .unwrap_or_else(|| panic!("no fitted line in\n{out}"));
    let widths: Vec<f64> = line
        .split_whitespace()
        .filter_map(|t| t.parse().ok())
        .take(5)
        .collect();
    assert_eq!(widths.len(), 5, "{line}");
    assert!(widths.iter().all(|w| (w - 3.75).abs() < 0.05), "{line}");
}

/// CULane's tree (driver / video / frames) is read as `vpt frames` reads it, frames named by
/// their path below the folder; `--tune` and `--validate` take frame names with their
/// extension; a fit on few frames, and validation frames that were fitted on, are warned
/// about (each was taken without a word: found by a helper trying the night protocol).
#[test]
fn calibrate_reads_a_culane_tree_and_says_what_its_sets_hold() {
    let dir = std::env::temp_dir().join(format!("vpt-calibrate-tree-{}", std::process::id()));
    let video = dir.join("driver_37_30frame/05181432_0203.MP4");
    std::fs::create_dir_all(&video).expect("tree");
    let seq = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../testdata/lanes/culane-seq");
    for e in std::fs::read_dir(&seq).expect("sequence") {
        let p = e.expect("entry").path();
        let name = p
            .file_name()
            .and_then(|n| n.to_str())
            .expect("name")
            .to_string();
        if name.ends_with(".lines.txt") {
            std::fs::copy(&p, video.join(&name)).expect("copy");
        }
    }
    // A link back up is not followed (every label was read again under a new name).
    std::os::unix::fs::symlink(".", video.join("loop")).expect("a link");
    let flat = calibrate_culane_tuning(&[]);
    assert_eq!(flat.0, Some(0), "{}{}", flat.1, flat.2);
    let first_line = |out: &str| out.lines().nth(1).unwrap_or_default().to_string();
    let tree = dir.display().to_string();
    let (code, out, err) = vpt(&[
        "calibrate",
        &tree,
        "--camera",
        "lane-vision/cameras/culane.ron",
        "--tune",
        "driver_37_30frame/05181432_0203.MP4/00000..driver_37_30frame/05181432_0203.MP4/01320",
    ]);
    assert_eq!(code, Some(0), "{out}{err}");
    assert!(
        out.starts_with("fitted on 45 frames (driver_37_30frame/05181432_0203.MP4/00000 .. "),
        "{out}"
    );
    // The same vanishing point as from the sequence's own folder.
    assert_eq!(first_line(&out), first_line(&flat.1), "{out}");
    // Names with their extension pick as the names do (00000 was left out).
    let (code, out, err) = calibrate_culane_tuning_as("00000.jpg..01320.jpg", &[]);
    assert_eq!(code, Some(0), "{out}{err}");
    assert!(
        out.starts_with("fitted on 45 frames (00000 .. 01320)"),
        "{out}"
    );
    assert!(!err.contains("warning"), "{err}");
    // A fit on 4 frames, and validation frames that were fitted on.
    let (code, out, err) = calibrate_culane_tuning_as("00000..00090", &["--validate", "00060.."]);
    assert_eq!(code, Some(0), "{out}{err}");
    assert!(
        err.contains("warning: 4 frame(s) gave a vanishing point"),
        "{err}"
    );
    assert!(err.contains("warning: 2 of the"), "{err}");
    let _ = std::fs::remove_dir_all(&dir);
}

/// `vpt calibrate` of the CULane sequence from `culane.ron`, fitted on `tune`, with `more`.
fn calibrate_culane_tuning_as(tune: &str, more: &[&str]) -> (Option<i32>, String, String) {
    let mut args = vec![
        "calibrate",
        "testdata/lanes/culane-seq",
        "--camera",
        "lane-vision/cameras/culane.ron",
        "--tune",
        tune,
    ];
    args.extend_from_slice(more);
    vpt(&args)
}

#[test]
fn calibrate_names_the_bad_label_by_file_line_and_column() {
    let dir = std::env::temp_dir().join(format!("vpt-calibrate-bad-{}", std::process::id()));
    std::fs::create_dir_all(&dir).expect("temp dir");
    std::fs::write(
        dir.join("00000.lines.txt"),
        "10 580 20 500 30 400\n10 580 2O 500\n",
    )
    .expect("write");
    let (code, out, err) = vpt(&[
        "calibrate",
        dir.to_str().expect("utf-8"),
        "--camera",
        "lane-vision/cameras/culane.ron",
    ]);
    assert_ne!(code, Some(0), "{out}");
    assert!(err.contains("00000.lines.txt:2:8:"), "{err}");
    assert!(err.contains("`2O`"), "{err}");
    let (code, _, err) = vpt(&[
        "calibrate",
        "testdata/lanes/culane-seq",
        "--camera",
        "lane-vision/cameras/culane.ron",
        "--tune",
        "99990..99999",
    ]);
    assert_ne!(code, Some(0));
    assert!(err.contains("no labelled frames"), "{err}");
    // One label file, or a folder without any, is named as such (it was read as JSON).
    let (code, _, err) = vpt(&[
        "calibrate",
        "testdata/lanes/culane-seq/00000.lines.txt",
        "--camera",
        "lane-vision/cameras/culane.ron",
    ]);
    assert_eq!(code, Some(1), "{err}");
    assert!(err.contains("one CULane label file"), "{err}");
    let (code, _, err) = vpt(&[
        "calibrate",
        "testdata/can",
        "--camera",
        "lane-vision/cameras/culane.ron",
    ]);
    assert_eq!(code, Some(1), "{err}");
    assert!(err.contains("no CULane label files"), "{err}");
    // --validate naming no frame is refused too (it printed infinities and NaN).
    let (code, _, err) = vpt(&[
        "calibrate",
        "testdata/lanes/culane-seq",
        "--camera",
        "lane-vision/cameras/culane.ron",
        "--validate",
        "nothing",
    ]);
    assert_eq!(code, Some(1), "{err}");
    assert!(
        err.contains("no labelled frames in --validate nothing"),
        "{err}"
    );
    // Labels of another camera's size: the image's size named.
    let (code, _, err) = vpt(&[
        "calibrate",
        "testdata/lanes/tusimple/label_data_fullres_1280x720.json",
        "--camera",
        "lane-vision/cameras/tusimple.ron",
    ]);
    assert_eq!(code, Some(1), "{err}");
    assert!(
        err.contains("outside the 512x288 image") && err.contains("this camera?"),
        "{err}"
    );
    std::fs::write(dir.join("00000.lines.txt"), "10 580 1e308 500\n").expect("write");
    let (code, _, err) = vpt(&[
        "calibrate",
        dir.to_str().expect("utf-8"),
        "--camera",
        "lane-vision/cameras/culane.ron",
    ]);
    assert_eq!(code, Some(1), "{err}");
    assert!(
        err.contains("frame 00000") && err.contains("1640x590"),
        "{err}"
    );
    std::fs::remove_dir_all(&dir).ok();
}

/// `--out` never overwrites an input: the starting camera (also through a link), the labels,
/// or a frame or label beside them (a camera is written as a `.ron` file); a link at `--out`
/// is replaced, not written through.
#[test]
fn calibrate_never_writes_over_its_inputs() {
    let dir = std::env::temp_dir().join(format!("vpt-calibrate-out-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).expect("temp dir");
    let cam = dir.join("cam.ron");
    std::fs::copy("../lane-vision/cameras/culane.ron", &cam).expect("copies");
    let labels = dir.join("labels");
    std::fs::create_dir_all(&labels).expect("dir");
    for f in ["00000", "00030", "00060", "00090"] {
        for ext in ["jpg", "lines.txt"] {
            std::fs::copy(
                format!("../testdata/lanes/culane-seq/{f}.{ext}"),
                labels.join(format!("{f}.{ext}")),
            )
            .expect("copies");
        }
    }
    let linked = dir.join("linked.ron");
    std::os::unix::fs::symlink(&cam, &linked).expect("link");
    let before = std::fs::read(&cam).expect("camera");
    let label = std::fs::read(labels.join("00030.lines.txt")).expect("label");
    let run = |out: &std::path::Path| {
        vpt(&[
            "calibrate",
            labels.to_str().expect("utf-8"),
            "--camera",
            cam.to_str().expect("utf-8"),
            "--out",
            out.to_str().expect("utf-8"),
        ])
    };
    for (out, says) in [
        (cam.clone(), "is the starting camera"),
        (dir.join("labels/../cam.ron"), "is the starting camera"),
        (labels.join("00030.lines.txt"), "a .ron file"),
        (labels.join("00030.jpg"), "a .ron file"),
    ] {
        let (code, _, err) = run(&out);
        assert_eq!(code, Some(1), "{}: {err}", out.display());
        assert!(err.contains(says), "{err}");
    }
    // A link to the camera at --out: refused, as the camera itself.
    let (code, _, err) = run(&linked);
    assert_eq!(code, Some(1), "{err}");
    assert!(err.contains("is the starting camera"), "{err}");
    assert_eq!(std::fs::read(&cam).expect("camera"), before);
    assert_eq!(
        std::fs::read(labels.join("00030.lines.txt")).expect("label"),
        label
    );
    // A link to some other file at --out: the link is replaced by the fitted camera.
    let other = dir.join("other.txt");
    std::fs::write(&other, "keep").expect("writes");
    let out = dir.join("fitted.ron");
    std::os::unix::fs::symlink(&other, &out).expect("link");
    let (code, _, err) = run(&out);
    assert_eq!(code, Some(0), "{err}");
    assert_eq!(std::fs::read_to_string(&other).expect("other"), "keep");
    let text = std::fs::read_to_string(&out).expect("fitted");
    assert!(Camera::from_ron(&text, "fitted.ron").is_ok());
    std::fs::remove_dir_all(&dir).ok();
}
