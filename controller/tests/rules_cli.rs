//! The `vpt rules` commands, run as the user runs them.

use std::io::Write;
use std::process::{Command, Output, Stdio};

const PARK: &str = "../rulesets/park.ron";
const PARK_LIST: &str = "../rulesets/park-list.ron";

fn vpt(args: &[&str], stdin: Option<&str>) -> Output {
    let mut child = Command::new(env!("CARGO_BIN_EXE_vpt"))
        .args(args)
        .stdin(Stdio::piped())
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .expect("vpt starts");
    if let Some(text) = stdin {
        child
            .stdin
            .take()
            .expect("stdin")
            .write_all(text.as_bytes())
            .expect("writes stdin");
    }
    drop(child.stdin.take());
    child.wait_with_output().expect("vpt finishes")
}

fn text(bytes: &[u8]) -> String {
    String::from_utf8_lossy(bytes).into_owned()
}

fn temp_dir(name: &str) -> std::path::PathBuf {
    let dir = std::env::temp_dir().join(format!("vpt-cli-{name}-{}", std::process::id()));
    std::fs::create_dir_all(&dir).expect("temp dir");
    dir
}

#[test]
fn check_prints_the_summary() {
    let out = vpt(&["rules", "check", PARK], None);
    assert!(out.status.success(), "{}", text(&out.stderr));
    let s = text(&out.stdout);
    assert!(
        s.contains("EOD [m] in [-1.75, 1.75]: 7 terms NB NM NS ZO PS PM PB"),
        "{s}"
    );
    assert!(
        s.contains("CTE [1] in [-3.5, 3.5], WeightedAverage: 13 terms"),
        "{s}"
    );
    assert!(
        s.contains("rules: 49 compiled from 7x7 table EOA x EOD -> CTE"),
        "{s}"
    );
    assert!(
        s.contains("properties (promised: coverage 0.5, monotone, odd):"),
        "{s}"
    );
    assert!(s.ends_with("ok\n"));
    let strict = vpt(&["rules", "check", "--strict", PARK], None);
    assert!(strict.status.success(), "park.ron keeps every promise");
}

#[test]
fn strict_check_fails_on_one_broken_cell() {
    let dir = temp_dir("strict");
    let bad = dir.join("broken.ron");
    let park = std::fs::read_to_string(PARK).expect("park.ron");
    let row = r#"("ZO", [ "NM", "NMS",  "NS",  "ZO",  "PS", "PMS",  "PM"]),"#;
    std::fs::write(
        &bad,
        park.replacen(row, &row.replacen(r#"  "PS","#, r#"  "NS","#, 1), 1),
    )
    .expect("writes");
    let path = bad.to_str().expect("utf-8 path");
    let lenient = vpt(&["rules", "check", path], None);
    assert!(
        lenient.status.success(),
        "without --strict violations are reported, not fatal"
    );
    let out = vpt(&["rules", "check", "--strict", path], None);
    assert_eq!(out.status.code(), Some(1));
    let s = text(&out.stdout);
    assert!(s.contains("continuity: VIOLATED: 2 jumps"), "{s}");
    assert!(
        s.contains("rules[0]: [ZO][PS] NS -> [ZO][PM] PMS: 3 terms apart"),
        "{s}"
    );
    assert!(
        s.contains("monotone promised: rules[0] consequents are not monotone along EOD"),
        "{s}"
    );
    assert!(s.contains("odd symmetry promised but not held"), "{s}");
    // Each violation is located in the file: the jump at the cell it jumps to, the promises at
    // the ruleset's `properties`.
    let text_of = std::fs::read_to_string(&bad).expect("broken.ron");
    let (row_no, row_text) = text_of
        .lines()
        .enumerate()
        .find(|(_, l)| l.contains(r#"("ZO", [ "NM", "NMS",  "NS",  "ZO",  "NS","#))
        .expect("the edited row");
    // Column PM of row ZO holds "PMS" (the header is NB NM NS ZO PS PM PB).
    let pm = row_text.find(r#""PMS""#).expect("the PM column's cell") + 1;
    assert!(
        s.contains(&format!(
            "{path}:{}:{pm}: continuity: rules[0] [ZO][PS] -> [ZO][PM] jumps 3 terms",
            row_no + 1
        )),
        "{s}"
    );
    let props = text_of
        .lines()
        .position(|l| l.trim_start().starts_with("properties:"))
        .expect("properties")
        + 1;
    assert!(
        s.contains(&format!("{path}:{props}:")) && s.contains("odd symmetry promised but not held"),
        "{s}"
    );
}

#[test]
fn check_refuses_a_broken_file_with_positions() {
    let dir = temp_dir("check");
    let bad = dir.join("bad.ron");
    let park = std::fs::read_to_string(PARK).expect("park.ron");
    let edited = park.replacen(r#""PS", "PMS"]),"#, r#""PX", "PMS"]),"#, 1);
    let line = edited
        .lines()
        .position(|l| l.contains(r#""PX""#))
        .expect("edited line")
        + 1;
    let column = edited
        .lines()
        .nth(line - 1)
        .and_then(|l| l.find(r#""PX""#))
        .expect("column")
        + 1;
    std::fs::write(&bad, edited).expect("writes");
    let out = vpt(&["rules", "check", bad.to_str().expect("utf-8 path")], None);
    assert_eq!(out.status.code(), Some(1));
    let err = text(&out.stderr);
    assert!(err.contains("invalid ruleset (1 problem)"), "{err}");
    assert!(
        err.contains(&format!("bad.ron:{line}:{column}: ")),
        "file, line and column: {err}"
    );
    assert!(
        err.contains("rules[0].cells[NS][PM]: unknown term 'PX' of output 'CTE'"),
        "{err}"
    );
}

#[test]
fn eval_one_point_and_explain() {
    let out = vpt(&["rules", "eval", PARK, "--input", "EOD=0.3,EOA=-2"], None);
    assert!(out.status.success(), "{}", text(&out.stderr));
    let s = text(&out.stdout);
    let cte: f64 = s
        .trim()
        .strip_prefix("CTE=")
        .expect("CTE=value")
        .parse()
        .expect("number");
    assert!((cte - 0.344_155_844_155_844_1).abs() < 1e-12, "{s}");

    let out = vpt(
        &[
            "rules",
            "eval",
            PARK,
            "--input",
            "EOD=0.3,EOA=-2",
            "--explain",
        ],
        None,
    );
    let s = text(&out.stdout);
    assert!(
        s.contains("0.8571  if EOA is ZO and EOD is PS then CTE is PS  [rules[0].cells[ZO][PS]]"),
        "{s}"
    );

    let out = vpt(&["rules", "eval", PARK, "--input", "EOD=3,EOA=0"], None);
    assert!(text(&out.stdout).contains("note: EOD clamped to [-1.75, 1.75]"));

    let out = vpt(&["rules", "eval", PARK, "--input", "EOD=0.3"], None);
    assert_eq!(out.status.code(), Some(1));
    assert!(text(&out.stderr).contains("no value for input 'EOA'"));
}

#[test]
fn eval_csv_rows_with_bad_rows_kept_in_place() {
    let input = "EOA,EOD\n-2,0.3\n0,0\nx,1\n0,NaN\n0,5\n";
    let out = vpt(&["rules", "eval", PARK], Some(input));
    assert_eq!(out.status.code(), Some(1), "bad rows make the exit code 1");
    let s = text(&out.stdout);
    let lines: Vec<&str> = s.lines().collect();
    assert_eq!(lines[0], "EOD,EOA,CTE,status");
    assert!(
        lines[1].starts_with("0.3,-2,0.3441558441558"),
        "{}",
        lines[1]
    );
    assert!(lines[1].ends_with(",ok"));
    assert_eq!(lines[2], "0,0,0,ok");
    assert_eq!(lines[3], "x,1,,line 4: 'x' is not a number");
    assert!(lines[4].ends_with(",input 'EOD' is NaN"), "{}", lines[4]);
    assert!(lines[5].ends_with(",clamped EOD"), "{}", lines[5]);
    assert_eq!(lines.len(), 6);

    let out = vpt(&["rules", "eval", PARK], Some("EOD,SPEED\n1,2\n"));
    assert_eq!(out.status.code(), Some(1));
    assert!(text(&out.stderr).contains("unknown column 'SPEED' (inputs: EOD, EOA)"));
}

#[test]
fn surface_prints_the_table_and_draws_pictures() {
    let dir = temp_dir("surface");
    let png = dir.join("park.png");
    let out = vpt(
        &[
            "rules",
            "surface",
            PARK,
            "--n",
            "5",
            "--png",
            png.to_str().expect("utf-8 path"),
        ],
        None,
    );
    assert!(out.status.success(), "{}", text(&out.stderr));
    let s = text(&out.stdout);
    assert!(
        s.contains("EOA\\EOD |  -1.750  -0.875   0.000   0.875   1.750"),
        "{s}"
    );
    assert!(
        s.contains("  0.000 |  -1.500  -1.250   0.000   1.250   1.500"),
        "{s}"
    );
    for file in [png.clone(), dir.join("park.memberships.png")] {
        let bytes = std::fs::read(&file).expect("picture written");
        assert_eq!(
            &bytes[..8],
            b"\x89PNG\r\n\x1a\n",
            "{} is a PNG",
            file.display()
        );
        assert!(bytes.len() > 10_000, "{} has content", file.display());
    }
}

/// park.ron with a centroid instead of its weighted average (which FLL and FIS cannot
/// carry), written into `dir`.
fn write_park_centroid(dir: &std::path::Path) -> std::path::PathBuf {
    let park = std::fs::read_to_string(PARK).expect("park.ron");
    let path = dir.join("park-centroid.ron");
    std::fs::write(
        &path,
        park.replace(
            "defuzzifier: WeightedAverage",
            "defuzzifier: Centroid(resolution: 1001)",
        ),
    )
    .expect("writes");
    path
}

/// park.ron with one cell changed (ZO/PS from PS to PMS), written to `path`.
fn write_edited_park(path: &std::path::Path) {
    let park = std::fs::read_to_string(PARK).expect("park.ron");
    let row = r#"("ZO", [ "NM", "NMS",  "NS",  "ZO",  "PS", "PMS",  "PM"]),"#;
    std::fs::write(
        path,
        park.replacen(row, &row.replacen(r#"  "PS","#, r#" "PMS","#, 1), 1),
    )
    .expect("writes");
}

#[test]
fn diff_of_equivalent_and_edited_rulesets() {
    let out = vpt(&["rules", "diff", PARK, PARK_LIST], None);
    let s = text(&out.stdout);
    // Same rules in another form: only the origins differ, the surface is identical.
    assert!(
        s.contains("CTE: surfaces equal within 0.000000001 on a 21x21 grid"),
        "{s}"
    );

    let dir = temp_dir("diff");
    let edited = dir.join("edited.ron");
    write_edited_park(&edited);
    let out = vpt(
        &["rules", "diff", PARK, edited.to_str().expect("utf-8 path")],
        None,
    );
    assert_eq!(out.status.code(), Some(1), "a difference exits 1");
    let s = text(&out.stdout);
    assert!(s.contains("rules: 1 only in"), "{s}");
    assert!(
        s.contains("- if EOA is ZO and EOD is PS then CTE is PS  [rules[0].cells[ZO][PS]]"),
        "{s}"
    );
    assert!(
        s.contains("+ if EOA is ZO and EOD is PS then CTE is PMS  [rules[0].cells[ZO][PS]]"),
        "{s}"
    );
    assert!(
        s.contains("largest |B - A| = 0.500000 at EOD=0.3500, EOA=0.0000 (0.500000 -> 1.000000)"),
        "{s}"
    );
}

const ENGINES: &str = "../testdata/fuzzylite/engines";

#[test]
fn import_export_and_verify_foreign_formats() {
    let dir = temp_dir("formats");
    let ron = dir.join("tipper.ron");
    let out = vpt(
        &[
            "rules",
            "import",
            &format!("{ENGINES}/tipper.fis"),
            "-o",
            ron.to_str().expect("utf-8 path"),
        ],
        None,
    );
    assert!(out.status.success(), "{}", text(&out.stderr));
    assert!(
        text(&out.stderr)
            .contains("note: output 'tip': no rule fired gives the middle of its range, 15.0"),
        "{}",
        text(&out.stderr)
    );
    // The written RON is a ruleset every command reads, and it computes MATLAB's value.
    let out = vpt(
        &[
            "rules",
            "eval",
            ron.to_str().expect("utf-8 path"),
            "--input",
            "service=2,food=1",
        ],
        None,
    );
    let tip: f64 = text(&out.stdout)
        .trim()
        .strip_prefix("tip=")
        .expect("tip=")
        .parse()
        .expect("number");
    assert_eq!(format!("{tip:.4}"), "7.0169");
    // Every rules command reads .fll, .fis and .fcl directly.
    for ext in ["fll", "fis", "fcl"] {
        let out = vpt(
            &["rules", "check", &format!("{ENGINES}/tipper.{ext}")],
            None,
        );
        assert!(out.status.success(), "tipper.{ext}: {}", text(&out.stderr));
        assert!(
            text(&out.stdout).contains("rules: 3 compiled from 3 list rules"),
            "{}",
            text(&out.stdout)
        );
    }
    // park.ron's weighted average of term peaks (eq 3-5) has no FLL words: refused, not
    // written as fuzzylite's per-rule WeightedAverage, which would be another system.
    let out = vpt(&["rules", "export", PARK, "--to", "fll"], None);
    assert_eq!(out.status.code(), Some(1));
    assert!(
        text(&out.stderr).contains("averages its terms' peaks over their aggregated activations"),
        "{}",
        text(&out.stderr)
    );
    let centroid = write_park_centroid(&temp_dir("fll-centroid"));
    let out = vpt(
        &[
            "rules",
            "export",
            centroid.to_str().expect("utf-8"),
            "--to",
            "fll",
        ],
        None,
    );
    let fll = text(&out.stdout);
    assert!(
        fll.contains("rule: if EOA is ZO and EOD is PS then CTE is PS"),
        "{fll}"
    );
    assert!(fll.contains("defuzzifier: Centroid 1001"), "{fll}");
    let out = vpt(
        &[
            "rules",
            "verify",
            &format!("{ENGINES}/tank.fcl"),
            "--against",
            &format!("{ENGINES}/tank.fld"),
            "--resolution",
            "200",
        ],
        None,
    );
    assert!(out.status.success(), "{}", text(&out.stderr));
    let s = text(&out.stdout);
    let line = s.lines().nth(1).expect("result line");
    let err: f64 = line
        .split_whitespace()
        .nth(3)
        .expect("max error")
        .parse()
        .expect("number");
    assert!(err < 1e-8, "{s}");
}

#[test]
fn diff_compares_rules_by_meaning_and_exits_on_the_surfaces() {
    // The FLL export writes each rule's clauses in input order (`EOD is .. and EOA is ..`),
    // park.ron's table the other way round: the same 49 rules.
    let dir = temp_dir("meaning");
    let centroid = write_park_centroid(&dir);
    let c = centroid.to_str().expect("utf-8");
    let fll = dir.join("park.fll");
    let out = vpt(
        &[
            "rules",
            "export",
            c,
            "--to",
            "fll",
            "-o",
            fll.to_str().expect("utf-8"),
        ],
        None,
    );
    assert!(out.status.success(), "{}", text(&out.stderr));
    let out = vpt(&["rules", "diff", c, fll.to_str().expect("utf-8")], None);
    let s = text(&out.stdout);
    assert!(out.status.success(), "{s}");
    assert!(
        s.starts_with(&format!("rules: 0 only in {c}, 0 only in")),
        "{s}"
    );
    assert!(s.contains("CTE: surfaces equal"), "{s}");
    // MATLAB takes wtaver only in Sugeno systems: park.ron's FIS export is refused, in words.
    let out = vpt(&["rules", "export", PARK, "--to", "fis"], None);
    assert_eq!(out.status.code(), Some(1));
    assert!(
        text(&out.stderr).contains("which MATLAB accepts only in Sugeno systems"),
        "{}",
        text(&out.stderr)
    );

    // JSON and CSV of an edited cell: the rule on each side, the surfaces, exit 1.
    let edited = dir.join("edited.ron");
    write_edited_park(&edited);
    let e = edited.to_str().expect("utf-8");
    // The cell changes the surface near EOD 0.35, which the default 21-point grid samples.
    let out = vpt(&["rules", "diff", PARK, e, "--format", "json"], None);
    assert_eq!(out.status.code(), Some(1));
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).expect("JSON");
    assert_eq!(v["surfaces_equal"], false);
    assert_eq!(v["rules_only_in_a"].as_array().map(Vec::len), Some(1));
    assert_eq!(v["rules_only_in_b"].as_array().map(Vec::len), Some(1));
    let cte = &v["outputs"][0];
    assert_eq!(cte["output"], "CTE");
    assert_eq!(cte["points"], 441);
    assert_eq!(cte["changed"], 13);
    assert_eq!(cte["a"]["values"].as_array().map(Vec::len), Some(21));
    let out = vpt(&["rules", "diff", PARK, e, "--format", "csv"], None);
    let csv = text(&out.stdout);
    let mut lines = csv.lines();
    assert_eq!(lines.next(), Some("output,EOD,EOA,a,b,b_minus_a"));
    let rows: Vec<Vec<f64>> = lines
        .map(|l| {
            l.split(',')
                .skip(1)
                .map(|c| c.parse().expect("number"))
                .collect()
        })
        .collect();
    assert_eq!(rows.len(), 441);
    assert_eq!(rows.iter().filter(|r| r[4].abs() > 1e-9).count(), 13);
    for r in &rows {
        assert!((r[4] - (r[3] - r[2])).abs() < 1e-12, "{r:?}");
    }
}

#[test]
fn surfaces_print_as_csv_and_json() {
    let out = vpt(
        &["rules", "surface", PARK, "--n", "4", "--format", "csv"],
        None,
    );
    assert!(out.status.success());
    let csv = text(&out.stdout);
    let lines: Vec<&str> = csv.lines().collect();
    assert_eq!(lines[0], "EOD,EOA,CTE");
    assert_eq!(lines.len(), 1 + 16);
    let out = vpt(
        &["rules", "surface", PARK, "--n", "4", "--format", "json"],
        None,
    );
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).expect("JSON");
    assert_eq!(v["x"]["name"], "EOD");
    assert_eq!(v["y"]["name"], "EOA");
    // The JSON and the CSV carry the same numbers.
    let first: f64 = lines[1]
        .split(',')
        .nth(2)
        .expect("cell")
        .parse()
        .expect("number");
    assert_eq!(v["values"][0][0].as_f64(), Some(first));
}

#[test]
fn a_picture_that_cannot_be_written_is_said_in_words() {
    let dir = temp_dir("png-errors");
    let missing = dir.join("no-such-folder").join("x.png");
    let jpeg = dir.join("x.jpg");
    for (path, want) in [
        (missing.as_path(), "does not exist"),
        (
            jpeg.as_path(),
            "pictures are written as PNG: name the file NAME.png",
        ),
        (dir.as_path(), "pictures are written as PNG"),
    ] {
        let out = vpt(
            &[
                "rules",
                "surface",
                PARK,
                "--png",
                path.to_str().expect("utf-8"),
            ],
            None,
        );
        assert_eq!(out.status.code(), Some(1));
        let e = text(&out.stderr);
        assert!(e.contains(want) && !e.contains("Error("), "{e}");
    }
}

/// The width and height of a PNG file.
fn png_size(path: &std::path::Path) -> (u32, u32) {
    let bytes = std::fs::read(path).expect("png");
    assert_eq!(
        &bytes[..8],
        b"\x89PNG\r\n\x1a\n",
        "{} is a PNG",
        path.display()
    );
    let be = |k: usize| u32::from_be_bytes([bytes[k], bytes[k + 1], bytes[k + 2], bytes[k + 3]]);
    (be(16), be(20))
}

#[test]
fn a_diff_is_drawn_as_a_b_and_their_difference_and_one_input_as_a_curve() {
    let dir = temp_dir("diff-png");
    let edited = dir.join("edited.ron");
    write_edited_park(&edited);
    let png = dir.join("diff.png");
    let out = vpt(
        &[
            "rules",
            "diff",
            PARK,
            edited.to_str().expect("utf-8"),
            "--png",
            png.to_str().expect("utf-8"),
        ],
        None,
    );
    assert_eq!(out.status.code(), Some(1));
    assert_eq!(png_size(&png), (1800, 620));
    // SimpleDimmer has one input: its surface is a curve, not a one-row heat map.
    let dimmer = dir.join("dimmer.png");
    let out = vpt(
        &[
            "rules",
            "surface",
            &format!("{ENGINES}/SimpleDimmer.fll"),
            "--png",
            dimmer.to_str().expect("utf-8"),
        ],
        None,
    );
    assert!(out.status.success(), "{}", text(&out.stderr));
    assert_eq!(png_size(&dimmer), (940, 760));
}

/// A ruleset saved with a byte-order mark (as Windows' editors save) loads as without one; a
/// surface of 10^12 points is refused, not computed for ever.
#[test]
fn a_byte_order_mark_is_no_part_of_the_file_and_surfaces_are_bounded() {
    let dir = std::env::temp_dir().join(format!("vpt-rules-bom-{}", std::process::id()));
    std::fs::create_dir_all(&dir).expect("dir");
    let bom = dir.join("park.ron");
    let mut bytes = vec![0xef, 0xbb, 0xbf];
    bytes.extend(std::fs::read(PARK).expect("park.ron"));
    std::fs::write(&bom, bytes).expect("writes");
    let with = vpt(
        &["rules", "surface", bom.to_str().expect("utf-8"), "--n", "4"],
        None,
    );
    let without = vpt(&["rules", "surface", PARK, "--n", "4"], None);
    assert_eq!(with.status.code(), Some(0), "{}", text(&with.stderr));
    assert_eq!(text(&with.stdout), text(&without.stdout));
    for n in ["1000000", "1"] {
        let out = vpt(&["rules", "surface", PARK, "--n", n], None);
        assert_eq!(out.status.code(), Some(1), "--n {n}");
        assert!(
            text(&out.stderr).contains("--n must lie in [2, 2001]"),
            "{}",
            text(&out.stderr)
        );
    }
    let out = vpt(&["rules", "diff", PARK, PARK_LIST, "--n", "1000000"], None);
    assert_eq!(out.status.code(), Some(1));
    let _ = std::fs::remove_dir_all(&dir);
}
