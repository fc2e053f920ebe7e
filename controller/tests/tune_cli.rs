//! `vpt tune` and `vpt merge`: the tuning file's bad inputs are located errors, a tiny seeded
//! tuning gives the same tuned files with one thread and with two shards of two threads, the
//! tuned peaks keep their order and odd symmetry by construction, and a sharded sweep merges
//! into the unsharded sweep's results.
#![cfg(feature = "sim")]

use std::path::{Path, PathBuf};
use std::process::Command;

use controller::tune::{self, Tuning};
use proptest::prelude::*;

fn root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).to_path_buf()
}

fn data() -> PathBuf {
    root().join("tests/data/tune")
}

fn vpt(args: &[&str]) -> (bool, String) {
    let o = Command::new(env!("CARGO_BIN_EXE_vpt"))
        .args(args)
        .current_dir(root())
        .output()
        .expect("vpt runs");
    (
        o.status.success(),
        format!(
            "{}{}",
            String::from_utf8_lossy(&o.stdout),
            String::from_utf8_lossy(&o.stderr)
        ),
    )
}

fn temp(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("vpt-tune-test-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).expect("temp dir");
    d
}

/// The tiny tuning file, one line per item so that a changed line has a known number.
const GOOD: [&str; 16] = [
    "(",
    "    vehicle: \"../../../configs/vehicle.ron\",",
    "    controller: \"tiny-controller.ron\",",
    "    parameters: [",
    "        Kp(min: 5.0, max: 20.0),",
    "        Ki(min: 5.0, max: 20.0),",
    "        Peaks(variable: \"EOD\", steps: [(min: 0.2, max: 0.5), (min: 0.2, max: 0.5), (min: 0.2, max: 0.5)]),",
    "    ],",
    "    training: [(scenario: \"tiny.ron\")],",
    "    validation: [(scenario: \"tiny-offset.ron\")],",
    "    cost: (max_mid: 1.0, rms_mid: 1.0, left_road: 10.0, steer_change_rms: 0.01),",
    "    optimiser: Cmaes(population: 4, sigma: 0.3, generations: 2),",
    "    seed: 7,",
    ")",
    "",
    "",
];

#[test]
fn bad_tuning_files_are_located_errors() {
    // (line number from 1, its replacement, what the message says)
    let cases: &[(usize, &str, &str)] = &[
        (13, "    seed: 7, colour: 3,", "colour"),
        (5, "        Kp(min: 20.0, max: 5.0),", "min < max"),
        (5, "        Kp(min: 12.0, max: 20.0),", "start value 10"),
        (6, "        Kp(min: 5.0, max: 20.0),", "Kp is tuned twice"),
        (5, "        Lookahead(min: 2.0, max: 9.0),", "not PurePursuit"),
        (5, "        Kp(min: -1.0, max: 20.0),", "must not be negative"),
        (7, "        Peaks(variable: \"EOX\", steps: []),", "no variable EOX"),
        (7, "        Peaks(variable: \"EOD\", steps: [(min: 0.2, max: 0.5)]),", "so 3 steps"),
        (7, "        Peaks(variable: \"EOD\", steps: [(min: 0.0, max: 0.5), (min: 0.2, max: 0.5), (min: 0.2, max: 0.5)]),", "must be positive"),
        (7, "        Peaks(variable: \"EOD\", steps: [(min: 0.2, max: 0.7), (min: 0.2, max: 0.7), (min: 0.2, max: 0.7)]),", "past its shoulder"),
        (9, "    training: [],", "no training scenario"),
        (9, "    training: [(scenario: \"tiny.ron\", weight: -1.0)],", "weight must be positive"),
        (11, "    cost: (),", "every weight is 0"),
        (11, "    cost: (max_mid: -1.0),", "not negative"),
        (11, "    cost: (max_rear: -0.5),", "max_rear"),
        (11, "    cost: (max_front: -0.1),", "max_front"),
        (12, "    optimiser: Cmaes(population: 2, sigma: 0.3, generations: 2),", "population must be"),
        (12, "    optimiser: Cmaes(population: 4, sigma: 0.0, generations: 2),", "sigma"),
        (12, "    optimiser: Cmaes(population: 4, sigma: 0.3, generations: 0),", "generations must be"),
        (12, "    optimiser: Annealing(steps: 3),", "Annealing"),
        // Files it names that cannot be read, at their fields (they were reported without
        // the tuning file's place once the runs started).
        (2, "    vehicle: \"no-such-vehicle.ron\",", "vehicle: "),
        (3, "    controller: \"no-such-controller.ron\",", "controller: "),
        (9, "    training: [(scenario: \"no-such-scenario.ron\")],", "training[0].scenario"),
        (9, "    training: [(scenario: \"tiny.ron\", controller: \"nope.ron\")],", "training[0].controller"),
        (10, "    validation: [(scenario: \".\")],", "not a file"),
    ];
    let dir = data();
    for (line, replacement, says) in cases {
        let mut lines: Vec<&str> = GOOD.to_vec();
        lines[line - 1] = replacement;
        let file = dir.join(format!("bad-{}.ron", std::process::id()));
        std::fs::write(&file, lines.join("\n")).expect("write");
        let err = Tuning::load(&file).expect_err(replacement);
        let _ = std::fs::remove_file(&file);
        let at = format!("{}:{line}:", file.display());
        assert!(
            err.contains(&at),
            "{replacement}: {err} is not located at line {line}"
        );
        assert!(
            err.contains(says),
            "{replacement}: {err} does not say {says}"
        );
    }
    // The file as given loads.
    let file = dir.join(format!("good-{}.ron", std::process::id()));
    std::fs::write(&file, GOOD.join("\n")).expect("write");
    let t = Tuning::load(&file);
    let _ = std::fs::remove_file(&file);
    let t = t.expect("the good file loads");
    // tiny-controller.ron's gains (the paper's SET-V Kp and Ki) and park.ron's 0.35 m steps
    // (the last one 1.05 - 0.7, to the last bit).
    let want = [10.0, 14.0, 0.35, 0.35, 0.35];
    assert_eq!(t.start.len(), want.len());
    for (a, b) in t.start.iter().zip(want) {
        assert!((a - b).abs() < 1e-12, "{:?}", t.start);
    }
    // And the command says where the problem is, without panicking.
    let (ok, text) = vpt(&["tune", "tests/data/tune/no-such.ron"]);
    assert!(!ok && text.contains("no-such.ron"), "{text}");
}

fn files(dir: &Path) -> Vec<(String, String)> {
    let mut v: Vec<(String, String)> = ["tiny-controller.ron", "park.ron", "runs.jsonl"]
        .iter()
        .map(|n| {
            (
                n.to_string(),
                std::fs::read_to_string(dir.join(n)).unwrap_or_else(|e| panic!("{n}: {e}")),
            )
        })
        .collect();
    v.sort();
    v
}

#[test]
fn a_tiny_tuning_is_the_same_with_one_thread_and_with_two_shards() {
    let file = "tests/data/tune/tiny-tune.ron";
    let one = temp("one");
    let (ok, text) = vpt(&["tune", file, "--jobs", "1", "--out", one.to_str().unwrap()]);
    assert!(ok, "{text}");
    assert!(text.contains("training cost"), "{text}");
    assert!(text.contains("validation / training"), "{text}");
    assert!(text.contains("vpt rules check --strict: ok"), "{text}");
    // Each stage's progress line gives the lowest cost of the runs it made, by role: the
    // validation stage has no training runs, and once printed `inf` for want of them.
    assert!(text.contains("runs, lowest training run cost"), "{text}");
    assert!(text.contains("runs, lowest validation run cost"), "{text}");
    assert!(!text.contains("cost inf"), "{text}");
    let single = files(&one);
    // The tuned ruleset keeps its promises, and the controller points to it.
    let (ok, check) = vpt(&[
        "rules",
        "check",
        "--strict",
        one.join("park.ron").to_str().unwrap(),
    ]);
    assert!(ok, "{check}");
    assert!(
        single[2].1.contains("ruleset: \"park.ron\""),
        "{}",
        single[2].1
    );

    // The same tuning, each stage's runs cut into two shards of two threads, merged into a cache.
    let cache = temp("cache");
    let parts = temp("parts");
    let mut stages = 0;
    loop {
        let mut names = Vec::new();
        let mut complete = false;
        for k in 1..=2 {
            let part = parts.join(format!("stage{stages}-{k}.jsonl"));
            let (ok, text) = vpt(&[
                "tune",
                file,
                "--jobs",
                "2",
                "--cache",
                cache.to_str().unwrap(),
                "--shard",
                &format!("{k}/2"),
                "--json",
                part.to_str().unwrap(),
            ]);
            assert!(ok, "{text}");
            complete |= text.contains("nothing left to run");
            names.push(part);
        }
        if complete {
            break;
        }
        let merged = cache.join(format!("stage{stages}.jsonl"));
        let mut args = vec!["merge".to_string()];
        args.extend(names.iter().map(|p| p.display().to_string()));
        args.extend(["-o".to_string(), merged.display().to_string()]);
        let args: Vec<&str> = args.iter().map(String::as_str).collect();
        let (ok, text) = vpt(&args);
        assert!(ok, "{text}");
        stages += 1;
        assert!(stages <= 5, "the tiny tuning has 4 stages");
    }
    // The start, 2 generations, and the best point's validation unless the best is the start
    // (whose validation ran with it).
    assert!((3..=4).contains(&stages), "{stages} stages");
    let sharded = temp("sharded");
    let (ok, text) = vpt(&[
        "tune",
        file,
        "--cache",
        cache.to_str().unwrap(),
        "--out",
        sharded.to_str().unwrap(),
    ]);
    assert!(ok, "{text}");
    // Nothing was left to run here.
    assert!(!text.contains("runs, lowest"), "{text}");
    assert_eq!(files(&sharded), single);
    for d in [one, cache, parts, sharded] {
        let _ = std::fs::remove_dir_all(d);
    }
}

fn without_times(lines: &str) -> Vec<serde_json::Value> {
    lines
        .lines()
        .map(|l| {
            let mut v: serde_json::Value = serde_json::from_str(l).expect("JSON");
            // Processing time is measured, not simulated: the one field two runs differ in.
            v.as_object_mut().expect("object").remove("time_ms");
            v
        })
        .collect()
}

#[test]
fn a_sharded_sweep_merges_into_the_unsharded_results() {
    let dir = temp("sweep");
    let common = [
        "sim",
        "--scenario",
        "tests/data/tune/tiny.ron",
        "--controller",
        "configs/set-v.ron",
        "--vehicle",
        "configs/vehicle.ron",
        "--sweep",
        "kp=5,10,15",
    ];
    let full = dir.join("full.jsonl");
    let mut args = common.to_vec();
    let out_full = dir.join("full");
    args.extend([
        "--json",
        full.to_str().unwrap(),
        "--out",
        out_full.to_str().unwrap(),
    ]);
    let (ok, text) = vpt(&args);
    assert!(ok, "{text}");
    let mut parts = Vec::new();
    for k in 1..=2 {
        let part = dir.join(format!("part{k}.jsonl"));
        let out = dir.join(format!("out{k}"));
        let shard = format!("{k}/2");
        let mut args = common.to_vec();
        args.extend([
            "--shard",
            &shard,
            "--json",
            part.to_str().unwrap(),
            "--out",
            out.to_str().unwrap(),
        ]);
        let (ok, text) = vpt(&args);
        assert!(ok, "{text}");
        parts.push(part);
    }
    let merged = dir.join("merged.jsonl");
    let (ok, text) = vpt(&[
        "merge",
        parts[1].to_str().unwrap(),
        parts[0].to_str().unwrap(),
        "-o",
        merged.to_str().unwrap(),
    ]);
    assert!(ok, "{text}");
    let a = without_times(&std::fs::read_to_string(&full).expect("full"));
    let b = without_times(&std::fs::read_to_string(&merged).expect("merged"));
    assert_eq!(a.len(), 3);
    assert_eq!(a, b);
    // The runs differ from each other (the test would pass on identical runs otherwise).
    assert_ne!(a[0]["mid"], a[2]["mid"]);
    // One shard alone is refused, named.
    let (ok, text) = vpt(&["merge", parts[0].to_str().unwrap()]);
    assert!(!ok && text.contains("shard 2/2 is missing"), "{text}");
    let _ = std::fs::remove_dir_all(dir);
}

#[test]
fn merge_refuses_shards_that_do_not_make_one_list() {
    let s1 = controller::shard::Shard { k: 1, n: 2 };
    let s2 = controller::shard::Shard { k: 2, n: 2 };
    let r = |i: usize| (i, serde_json::json!({"name": format!("run{i}")}));
    let a = s1.file("sweep", 3, &[r(0), r(2)]);
    let b = s2.file("sweep", 3, &[r(1)]);
    let p = |n: &str| PathBuf::from(n);
    let ok = controller::shard::merge(&[(p("b"), b.clone()), (p("a"), a.clone())]).expect("ok");
    assert_eq!(
        ok.lines(),
        "{\"name\":\"run0\"}\n{\"name\":\"run1\"}\n{\"name\":\"run2\"}\n"
    );
    let cases: Vec<(Vec<(PathBuf, String)>, &str)> = vec![
        (vec![(p("a"), a.clone())], "shard 2/2 is missing"),
        (
            vec![(p("a"), a.clone()), (p("a2"), a.clone())],
            "a2:1: shard 1/2 is also a",
        ),
        (
            vec![(p("a"), a.clone()), (p("c"), s2.file("sweep", 4, &[r(1)]))],
            "c:1: this shard is of a list of 4",
        ),
        (
            vec![(p("a"), a.clone()), (p("d"), s2.file("sweep", 3, &[]))],
            "run 1 is missing from shard 2/2",
        ),
        (
            vec![(p("a"), a.clone()), (p("e"), s2.file("sweep", 3, &[r(2)]))],
            "e:2: run 2 is not in shard 2/2",
        ),
        (
            vec![(p("a"), a.clone()), (p("f"), format!("{b}not json\n"))],
            "f:3: not JSON",
        ),
        (vec![(p("g"), String::new())], "g: empty"),
        (
            vec![(
                p("h"),
                "{\"kind\":\"sweep\",\"shard\":3,\"of\":2,\"runs\":1}\n".into(),
            )],
            "h:1: shard 3 of 2",
        ),
    ];
    for (files, says) in cases {
        let err = controller::shard::merge(&files).expect_err(says);
        assert!(err.contains(says), "{err} does not say {says}");
    }
    for bad in ["0/2", "3/2", "1-2", "x/2", "1/0", ""] {
        assert!(bad.parse::<controller::shard::Shard>().is_err(), "{bad}");
    }
    assert!("2/3".parse::<controller::shard::Shard>().is_ok());
}

/// The cost adds each axle's largest error by its weight, and counts nothing for an axle
/// whose weight is absent (0: the files written before the axles had weights cost the same).
#[test]
fn the_axles_cost_what_their_weights_say() {
    let mut t = tiny();
    let f = tune::RunFigures {
        refused: false,
        mid_max_m: 0.1,
        mid_rms_m: 0.04,
        left_road: false,
        stopped: false,
        steer_change_rms_deg: 0.5,
        front_max_m: 0.3,
        rear_max_m: 0.2,
    };
    let base = t.run_cost(&f);
    t.cost.max_front = 2.0;
    t.cost.max_rear = 0.5;
    let with_axles = t.run_cost(&f);
    assert!(
        (with_axles - base - (2.0 * 0.3 + 0.5 * 0.2)).abs() < 1e-12,
        "{base} {with_axles}"
    );
    // A rear axle that cuts the turn deeper costs more, the midpoint unchanged.
    let deeper = t.run_cost(&tune::RunFigures {
        rear_max_m: 0.4,
        ..f
    });
    assert!((deeper - with_axles - 0.5 * 0.2).abs() < 1e-12);
    // A result written before the axles were recorded is refused where it is, not read as 0
    // (which would make every cached point look cheap to a cost that weighs the axles); so is
    // a figure below 0 or not a number.
    let mut into = std::collections::HashMap::new();
    let file = Path::new("old.jsonl");
    let old = r#"{"key":"k","figures":{"refused":false,"mid_max_m":0.1,"mid_rms_m":0.04,"left_road":false,"stopped":false,"steer_change_rms_deg":0.5}}"#;
    let err = tune::read_results(file, &format!("\n{old}\n"), &mut into).expect_err("old result");
    assert!(
        err.starts_with("old.jsonl:2:")
            && err.contains("front_max_m")
            && err.contains("run it again"),
        "{err}"
    );
    let negative = old.replace(
        r#""steer_change_rms_deg":0.5"#,
        r#""steer_change_rms_deg":0.5,"front_max_m":-5.0,"rear_max_m":0.2"#,
    );
    let err = tune::read_results(file, &negative, &mut into).expect_err("negative figure");
    assert!(
        err.contains("old.jsonl:1:") && err.contains("front_max_m"),
        "{err}"
    );
    assert!(into.is_empty());
    let good = negative.replace("-5.0", "0.3");
    tune::read_results(file, &good, &mut into).expect("a whole result reads");
    assert_eq!(into["k"], f);
}

/// A run's key holds what the run read besides the point: the same tuning file with another
/// training scenario gives other keys, so a cache of the first is not taken for the second
/// (the keys were once the case's place and the point alone).
#[test]
fn a_cache_is_not_taken_for_another_scenario() {
    let t = tiny();
    let x = t.start.clone();
    let key = |t: &Tuning| tune::run_key(tune::Role::Training, 0, t.training[0].fingerprint, &x);
    let text = std::fs::read_to_string(data().join("tiny-tune.ron")).expect("tiny-tune.ron");
    let load = |name: &str, text: &str| {
        let file = data().join(format!("{name}-{}.ron", std::process::id()));
        std::fs::write(&file, text).expect("write");
        let t = Tuning::load(&file);
        let _ = std::fs::remove_file(&file);
        t.expect("loads")
    };
    assert_eq!(
        key(&t),
        key(&load("same", &text)),
        "the same files, the same key"
    );
    let other = text.replace(
        r#"training: [(scenario: "tiny.ron")]"#,
        r#"training: [(scenario: "tiny-offset.ron")]"#,
    );
    assert_ne!(other, text);
    assert_ne!(
        key(&t),
        key(&load("other", &other)),
        "another scenario, another key"
    );
    // And another vehicle file (here one comment more) is another vehicle.
    let file = root().join("configs/vehicle.ron");
    let text = std::fs::read_to_string(&file).expect("vehicle.ron");
    let config = controller::run::VehicleConfig::from_ron(&text, &file).expect("loads");
    assert_ne!(
        tune::vehicle_fingerprint(&file, &text, &config),
        tune::vehicle_fingerprint(&file, &format!("// edited\n{text}"), &config)
    );
}

fn tiny() -> Tuning {
    Tuning::load(&data().join("tiny-tune.ron")).expect("the tiny tuning loads")
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(64))]

    /// Whatever point in its bounds the optimiser picks, the tuned EOD's peaks rise from 0
    /// and its negative half mirrors the positive one: the surface stays odd.
    #[test]
    fn tuned_peaks_keep_their_order_and_symmetry(u in prop::collection::vec(0.0..=1.0f64, 5)) {
        let t = tiny();
        let x: Vec<f64> = t
            .params
            .iter()
            .zip(&u)
            .map(|(p, u)| p.bounds.min + u * (p.bounds.max - p.bounds.min))
            .collect();
        let system = t.ruleset_at(&x).expect("builds").expect("peaks are tuned");
        let peaks = tune::positive_peaks(&system, "EOD").expect("still a partition");
        prop_assert_eq!(peaks[0], 0.0);
        for w in peaks.windows(2) {
            prop_assert!(w[1] > w[0], "{:?}", peaks);
        }
        for (k, p) in peaks.iter().enumerate().skip(1) {
            prop_assert!((p - peaks[k - 1] - x[1 + k]).abs() < 1e-12);
        }
        let v = &system.inputs[0];
        let n = v.terms.len();
        for i in 0..n {
            for probe in [0.1, 0.37, 0.9, 1.3] {
                let a = v.terms[i].mf.eval(probe);
                let b = v.terms[n - 1 - i].mf.eval(-probe);
                prop_assert!((a - b).abs() < 1e-12, "{} at {probe}", v.terms[i].name);
            }
        }
        let loaded = fuzzy_engine::from_system(system, "", "tuned").expect("validates");
        let mut e = loaded.evaluator();
        for (eod, eoa) in [(0.3, 10.0), (0.8, -25.0), (1.2, 50.0)] {
            let plus = e.evaluate(&[eod, eoa]).expect("evaluates")[0];
            let minus = e.evaluate(&[-eod, -eoa]).expect("evaluates")[0];
            prop_assert!((plus + minus).abs() < 1e-9, "{plus} {minus}");
        }
    }
}

/// Output into closed pipes (`vpt tune ... 2>&1 | head -1`) ends the command with its error
/// status, not a panic's (101): the error message itself, which could not be written either,
/// once panicked in `eprintln!`.
#[test]
fn closed_pipes_end_the_command_without_a_panic() {
    let out = temp("closed-pipes");
    let mut child = Command::new(env!("CARGO_BIN_EXE_vpt"))
        .args(["tune", "tests/data/tune/tiny-tune.ron", "--out"])
        .arg(&out)
        .current_dir(root())
        .stdout(std::process::Stdio::piped())
        .stderr(std::process::Stdio::piped())
        .spawn()
        .expect("vpt runs");
    // Both read ends closed before the first line is written (the start stage runs first).
    drop(child.stdout.take());
    drop(child.stderr.take());
    let status = child.wait().expect("vpt ends");
    let _ = std::fs::remove_dir_all(&out);
    assert_eq!(status.code(), Some(1), "{status:?}");
}
