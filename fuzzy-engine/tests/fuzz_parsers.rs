//! Mutated copies of every shipped ruleset, in each format, are loaded, compiled, evaluated and
//! analysed without a panic, a stack overflow or a hang.
//!
//! `no_panic.rs` edits the two RON rulesets with proptest; this test covers the FLL, FIS and
//! FCL readers too, with the mutations that broke them: deep nesting, long hedge chains, huge
//! and non-finite numbers, duplicated and swapped pieces. A plain seeded generator keeps every
//! case reproducible from its number (`VPT_FUZZ_SEED` picks another sequence).
//!
//! Each case runs on its own thread with a 256 KiB stack, so that unbounded recursion aborts
//! the test binary here instead of passing on the main thread's 8 MiB, and must finish within
//! [`CASE_TIMEOUT`].

use std::panic::{catch_unwind, AssertUnwindSafe};
use std::path::{Path, PathBuf};
use std::sync::mpsc;
use std::time::{Duration, Instant};

use fuzzy_engine::analysis::Options;
use fuzzy_engine::formats::{export, import_str, Format};
use fuzzy_engine::{from_system, load_str, Analysis, Loaded};

/// Mutants per file kind.
const CASES: usize = 2000;
/// The stack of a case's thread.
const STACK: usize = 256 * 1024;
/// Longest a case may take (a normal one takes milliseconds).
const CASE_TIMEOUT: Duration = Duration::from_secs(20);

/// splitmix64: small, fast and the same everywhere.
struct Rng(u64);

impl Rng {
    fn next(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^ (z >> 31)
    }

    /// A value in `0..n` (0 when `n` is 0).
    fn below(&mut self, n: usize) -> usize {
        if n == 0 {
            0
        } else {
            (self.next() % n as u64) as usize
        }
    }

    fn pick<'a, T>(&mut self, items: &'a [T]) -> &'a T {
        &items[self.below(items.len())]
    }
}

fn root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("..")
}

/// The shipped files of `format`: `(name, text)`.
fn corpus(format: Format) -> Vec<(String, String)> {
    let ext = format.extension();
    let dirs: &[&str] = match format {
        Format::Ron => &["rulesets"],
        Format::Fll => &["testdata/fuzzylite/engines", "testdata/fuzzylite/terms"],
        Format::Fis | Format::Fcl => &["testdata/fuzzylite/engines"],
    };
    let mut files = Vec::new();
    for dir in dirs {
        let dir = root().join(dir);
        let entries = std::fs::read_dir(&dir).unwrap_or_else(|e| panic!("{}: {e}", dir.display()));
        for entry in entries {
            let path = entry.expect("directory entry").path();
            if path.extension().and_then(|e| e.to_str()) == Some(ext) {
                let text = std::fs::read_to_string(&path).expect("readable");
                files.push((path.display().to_string(), text));
            }
        }
    }
    files.sort();
    files
}

/// The largest char boundary at or before `i`.
fn boundary(s: &str, i: usize) -> usize {
    let mut i = i.min(s.len());
    while !s.is_char_boundary(i) {
        i -= 1;
    }
    i
}

/// A random span `[a, b)` of at most `max` bytes, on char boundaries.
fn span(rng: &mut Rng, s: &str, max: usize) -> (usize, usize) {
    let a = boundary(s, rng.below(s.len() + 1));
    let b = boundary(s, a + 1 + rng.below(max));
    (a, b)
}

/// Byte spans of the numbers in `s` (runs of digits, signs, dots and exponents with a digit).
fn numbers(s: &str) -> Vec<(usize, usize)> {
    let bytes = s.as_bytes();
    let mut out = Vec::new();
    let mut i = 0;
    while i < bytes.len() {
        let starts = bytes[i].is_ascii_digit()
            || ((bytes[i] == b'-' || bytes[i] == b'.')
                && bytes.get(i + 1).is_some_and(u8::is_ascii_digit));
        let after_word = i > 0 && (bytes[i - 1].is_ascii_alphabetic() || bytes[i - 1] == b'_');
        if starts && !after_word {
            let a = i;
            i += 1;
            while i < bytes.len() && (bytes[i].is_ascii_digit() || b".eE+-".contains(&bytes[i])) {
                i += 1;
            }
            out.push((a, i));
        } else {
            i += 1;
        }
    }
    out
}

/// Byte spans of the whitespace-separated words of `s`.
fn words(s: &str) -> Vec<(usize, usize)> {
    let mut out = Vec::new();
    let mut start = None;
    for (i, c) in s.char_indices() {
        match (c.is_whitespace(), start) {
            (true, Some(a)) => {
                out.push((a, i));
                start = None;
            }
            (false, None) => start = Some(i),
            _ => {}
        }
    }
    if let Some(a) = start {
        out.push((a, s.len()));
    }
    out
}

const HUGE: [&str; 14] = [
    "1e308",
    "-1e308",
    "1.7976931348623157e308",
    "1e309",
    "-1e309",
    "nan",
    "NaN",
    "inf",
    "-inf",
    "1e-320",
    "0",
    "-0",
    "99999999999999999999",
    "4.9e-324",
];

const PIECES: [&str; 16] = [
    "(", ")", "[", "]", ",", ":", ";", "=", "'", "\"", "#", "//", "\n", " is ", " and ", " or ",
];

/// Wraps the condition of one rule (`if ... then` in FLL and FCL, `if: ..., then:` in RON) in
/// `depth` levels of `open`/`close`.
fn wrap_condition(rng: &mut Rng, s: &mut String, format: Format, open: &str, close: &str) {
    let (start, end) = match format {
        Format::Ron => ("if: ", ", then:"),
        _ => ("if ", " then "),
    };
    let starts: Vec<usize> = s
        .match_indices(start)
        .map(|(i, _)| i + start.len())
        .collect();
    if starts.is_empty() {
        return;
    }
    let a = *rng.pick(&starts);
    let Some(b) = s[a..].find(end).map(|k| a + k) else {
        return;
    };
    let depth = *rng.pick(&[63, 64, 65, 200, 3000]);
    s.insert_str(b, &close.repeat(depth));
    s.insert_str(a, &open.repeat(depth));
}

/// Puts `depth` hedges before the term of one proposition (in RON, into a term name).
fn hedge_chain(rng: &mut Rng, s: &mut String, format: Format) {
    let is = if format == Format::Ron {
        "\", \""
    } else {
        " is "
    };
    let at: Vec<usize> = s.match_indices(is).map(|(i, _)| i + is.len()).collect();
    if at.is_empty() {
        return;
    }
    let a = *rng.pick(&at);
    let hedge = *rng.pick(&["very ", "not ", "somewhat ", "seldom not "]);
    let depth = *rng.pick(&[64, 65, 6000]);
    s.insert_str(a, &hedge.repeat(depth));
}

/// One random mutation of `s`.
fn mutate_once(rng: &mut Rng, s: &mut String, format: Format) {
    match rng.below(11) {
        // A byte flipped to a character that means something to some reader.
        0 => {
            let (a, b) = span(rng, s, 1);
            let c = *rng.pick(&PIECES);
            s.replace_range(a..b, c);
        }
        1 => {
            let (a, b) = span(rng, s, 40);
            s.replace_range(a..b, "");
        }
        2 => {
            let (a, b) = span(rng, s, 200);
            let copy = s[a..b].to_string();
            s.insert_str(b, &copy);
        }
        3 => {
            let at = boundary(s, rng.below(s.len() + 1));
            let open = *rng.pick(&["(", "Not(", "And([", "[", "very "]);
            s.insert_str(at, &open.repeat(*rng.pick(&[65, 3000, 10_000])));
        }
        4 => {
            let (open, close) = match format {
                Format::Ron => *rng.pick(&[("Not(", ")"), ("And([", "])"), ("Or([", "])")]),
                _ => ("(", ")"),
            };
            wrap_condition(rng, s, format, open, close);
        }
        5 => hedge_chain(rng, s, format),
        6 | 7 => {
            let spans = numbers(s);
            if !spans.is_empty() {
                let (a, b) = *rng.pick(&spans);
                let n = *rng.pick(&HUGE);
                s.replace_range(a..b, n);
            }
        }
        8 => {
            let spans = words(s);
            if spans.len() >= 2 {
                let (a1, b1) = *rng.pick(&spans);
                let (a2, b2) = *rng.pick(&spans);
                if b1 <= a2 {
                    let (w1, w2) = (s[a1..b1].to_string(), s[a2..b2].to_string());
                    s.replace_range(a2..b2, &w1);
                    s.replace_range(a1..b1, &w2);
                }
            }
        }
        9 => {
            let at = boundary(s, rng.below(s.len() + 1));
            s.truncate(at);
        }
        _ => {
            let (a, b) = span(rng, s, 1);
            let c = char::from(b' ' + (rng.below(95) as u8));
            s.replace_range(a..b, c.encode_utf8(&mut [0; 4]));
        }
    }
}

/// Loads `text` as `format` the way `vpt rules check` does.
fn load(text: &str, format: Format, file: &str) -> Result<Loaded, String> {
    let loaded = match format {
        Format::Ron => load_str(text, file),
        _ => {
            import_str(text, format, Path::new(file)).and_then(|i| from_system(i.system, "", file))
        }
    };
    loaded.map_err(|e| e.to_string())
}

/// Everything a loaded system offers, at inputs that are not all sensible.
fn exercise(loaded: &Loaded) -> Result<(), String> {
    let engine = &loaded.engine;
    let mut ev = loaded.evaluator();
    let edges = |f: &dyn Fn(f64, f64) -> f64| -> Vec<f64> {
        engine
            .inputs()
            .iter()
            .map(|v| f(v.universe.min, v.universe.max))
            .collect()
    };
    let mut points = vec![
        edges(&|min, _| min),
        edges(&|_, max| max),
        edges(&|min, max| 0.5 * min + 0.5 * max),
    ];
    for x in [
        f64::INFINITY,
        f64::NEG_INFINITY,
        1e308,
        -1e308,
        f64::MIN_POSITIVE,
        0.0,
    ] {
        points.push(vec![x; engine.inputs().len()]);
    }
    for p in &points {
        if let Ok(y) = ev.evaluate(p) {
            // NaN is an output only where the file declares it as the default (`default: nan`).
            let declared = |o: usize| engine.outputs()[o].default.is_some_and(f64::is_nan);
            if let Some((_, bad)) = y
                .iter()
                .enumerate()
                .find(|(o, v)| v.is_nan() && !declared(*o))
            {
                return Err(format!("evaluating {p:?} gave {bad}"));
            }
        }
    }
    let nan = vec![f64::NAN; engine.inputs().len()];
    if ev.evaluate(&nan).is_ok() {
        return Err("a NaN input evaluated".into());
    }
    let _ = engine.explain(&points[2]);
    // Written back out and read again, where the format can carry the system.
    for format in [Format::Fll, Format::Fis] {
        if let Ok(text) = export(&loaded.system, format) {
            let _ = import_str(&text, format, Path::new("again"));
        }
    }
    // The checks of `vpt rules check`, on a coarse grid to keep each case to milliseconds.
    let _ = Analysis::of(
        loaded,
        Options {
            grid: 7,
            tolerance: 1e-9,
        },
    );
    Ok(())
}

/// How a case ended without a fault.
enum Outcome {
    /// Loaded, and everything after loading ran cleanly.
    Loaded,
    /// Refused, with the message.
    Refused(String),
}

/// One case on a small stack: how it ended, or what went wrong.
fn run_case(text: String, format: Format, file: &'static str) -> Result<Outcome, String> {
    let (tx, rx) = mpsc::channel();
    std::thread::Builder::new()
        .stack_size(STACK)
        .spawn(move || {
            let outcome = catch_unwind(AssertUnwindSafe(|| match load(&text, format, file) {
                // Every refusal names the file (and, from the readers, a line).
                Err(e) if !e.starts_with(file) => Err(format!("error without its file: {e}")),
                Err(e) => Ok(Outcome::Refused(e)),
                Ok(loaded) => exercise(&loaded).map(|()| Outcome::Loaded),
            }));
            let _ = tx.send(outcome.unwrap_or_else(|p| {
                let what = p
                    .downcast_ref::<String>()
                    .cloned()
                    .or_else(|| p.downcast_ref::<&str>().map(|s| (*s).to_string()))
                    .unwrap_or_default();
                Err(format!("panicked: {what}"))
            }));
        })
        .expect("spawns a case thread");
    rx.recv_timeout(CASE_TIMEOUT)
        .unwrap_or_else(|_| Err(format!("did not finish within {CASE_TIMEOUT:?}")))
}

/// Runs [`CASES`] mutants of the shipped files of `format`; panics listing the failures.
fn fuzz(format: Format, seed: u64) {
    let seed = std::env::var("VPT_FUZZ_SEED")
        .ok()
        .and_then(|s| s.parse::<u64>().ok())
        .unwrap_or(seed);
    let files = corpus(format);
    assert!(
        files.len() >= 2,
        "{format:?}: shipped files found: {}",
        files.len()
    );
    let file: &'static str = match format {
        Format::Ron => "mutant.ron",
        Format::Fll => "mutant.fll",
        Format::Fis => "mutant.fis",
        Format::Fcl => "mutant.fcl",
    };
    // The originals run cleanly, and most load (fuzzylite's FIS of a chained system is
    // refused by name: its rules on outputs have no antecedent).
    let mut originals = 0;
    for (name, text) in &files {
        let outcome =
            run_case(text.clone(), format, file).unwrap_or_else(|e| panic!("{name}: {e}"));
        originals += usize::from(matches!(outcome, Outcome::Loaded));
    }
    assert!(
        originals + 1 >= files.len(),
        "{format:?}: {originals} of {} load",
        files.len()
    );
    let started = Instant::now();
    let (mut failures, mut loaded, mut deep) = (Vec::new(), 0, 0);
    for case in 0..CASES {
        let mut rng = Rng(seed ^ (case as u64).wrapping_mul(0xA24B_AED4_963E_E407));
        let (name, original) = rng.pick(&files);
        let mut text = original.clone();
        for _ in 0..1 + rng.below(3) {
            mutate_once(&mut rng, &mut text, format);
        }
        match run_case(text.clone(), format, file) {
            Ok(Outcome::Loaded) => loaded += 1,
            Ok(Outcome::Refused(e)) => {
                deep += usize::from(e.contains("nested deeper") || e.contains("recursion limit"));
            }
            Err(e) => {
                let shown: String = text.chars().take(600).collect();
                failures.push(format!(
                    "case {case} (seed {seed}, from {name}): {e}\n{shown:?}"
                ));
            }
        }
    }
    eprintln!(
        "{format:?}: {CASES} mutants of {} files, {loaded} loaded, {deep} refused as too deep, {} failed, {:.1} s",
        files.len(),
        failures.len(),
        started.elapsed().as_secs_f64()
    );
    // The mutants reached what they are for: some loaded and were evaluated, and (where the
    // format nests) some were refused for their depth rather than overflowing.
    assert!(
        loaded >= CASES / 20,
        "{format:?}: only {loaded} mutants loaded"
    );
    if format != Format::Fis {
        assert!(
            deep >= CASES / 100,
            "{format:?}: only {deep} mutants too deep"
        );
    }
    assert!(
        failures.is_empty(),
        "{} of {CASES} {format:?} mutants failed:\n{}",
        failures.len(),
        failures.join("\n\n")
    );
}

#[test]
fn mutated_ron_rulesets_never_panic() {
    fuzz(Format::Ron, 14);
}

#[test]
fn mutated_fll_files_never_panic() {
    fuzz(Format::Fll, 15);
}

#[test]
fn mutated_fis_files_never_panic() {
    fuzz(Format::Fis, 16);
}

#[test]
fn mutated_fcl_files_never_panic() {
    fuzz(Format::Fcl, 17);
}
