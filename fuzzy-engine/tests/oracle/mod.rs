//! What the fuzzylite oracle tests share: the CLI, our engine's outputs, the comparison, a
//! seeded generator.

#![allow(dead_code)]

use std::path::{Path, PathBuf};
use std::process::Command;

use fuzzy_engine::formats::{self, Format};
use fuzzy_engine::{from_system, Engine};

/// Relative agreement asked of every output.
pub const TOLERANCE: f64 = 1e-6;

pub fn cli() -> Option<PathBuf> {
    if let Ok(p) = std::env::var("FUZZYLITE") {
        return Some(PathBuf::from(p));
    }
    let path = std::env::var_os("PATH")?;
    std::env::split_paths(&path)
        .map(|d| d.join("fuzzylite"))
        .find(|p| p.is_file())
}

pub fn scratch_dir(tag: &str) -> PathBuf {
    let dir =
        std::env::temp_dir().join(format!("fuzzy-engine-oracle-{}-{tag}", std::process::id()));
    std::fs::create_dir_all(&dir).expect("temp dir");
    dir
}

pub fn parse_value(s: &str) -> f64 {
    match s {
        "nan" | "-nan" => f64::NAN,
        "inf" => f64::INFINITY,
        "-inf" => f64::NEG_INFINITY,
        other => other.parse().unwrap_or(f64::NAN),
    }
}

/// fuzzylite's outputs for `rows` of inputs, one row per input row, or why it failed.
pub fn run_cli(
    cli: &Path,
    dir: &Path,
    fll: &str,
    rows: &[Vec<f64>],
) -> Result<Vec<Vec<f64>>, String> {
    run_cli_as(cli, dir, fll, "fll", rows)
}

/// As [`run_cli`], for a system written in `format` (`fll`, `fcl` or `fis`).
pub fn run_cli_as(
    cli: &Path,
    dir: &Path,
    text: &str,
    format: &str,
    rows: &[Vec<f64>],
) -> Result<Vec<Vec<f64>>, String> {
    let fll = text;
    let engine = dir.join(format!("engine.{format}"));
    let inputs = dir.join("inputs.fld");
    let out = dir.join("outputs.fld");
    std::fs::write(&engine, fll).map_err(|e| e.to_string())?;
    let text: String = rows
        .iter()
        .map(|r| {
            r.iter()
                .map(|v| format!("{v:.17e}"))
                .collect::<Vec<_>>()
                .join(" ")
                + "\n"
        })
        .collect();
    std::fs::write(&inputs, text).map_err(|e| e.to_string())?;
    let _ = std::fs::remove_file(&out);
    let status = Command::new(cli)
        .arg("-i")
        .arg(&engine)
        .args(["-if", format, "-of", "fld", "-d"])
        .arg(&inputs)
        .args([
            "-dheader",
            "false",
            "-dinputs",
            "false",
            "-decimals",
            "15",
            "-o",
        ])
        .arg(&out)
        .output()
        .map_err(|e| e.to_string())?;
    if !status.status.success() {
        return Err(format!(
            "fuzzylite failed: {}",
            String::from_utf8_lossy(&status.stderr)
        ));
    }
    let text = std::fs::read_to_string(&out).map_err(|e| e.to_string())?;
    let got: Vec<Vec<f64>> = text
        .lines()
        .filter(|l| !l.trim().is_empty())
        .map(|l| l.split_whitespace().map(parse_value).collect())
        .collect();
    if got.len() != rows.len() {
        // fuzzylite reports some errors on stdout and exits 0: say what it said.
        let said = String::from_utf8_lossy(&status.stdout);
        let said = said
            .lines()
            .chain(String::from_utf8_lossy(&status.stderr).lines())
            .find(|l| !l.trim().is_empty())
            .unwrap_or("")
            .to_string();
        return Err(format!(
            "fuzzylite gave {} rows for {}: {said}",
            got.len(),
            rows.len()
        ));
    }
    Ok(got)
}

/// Our outputs for `rows`, evaluated in order through one scratch (lock-previous carries
/// over, as in fuzzylite's run over a data file). An output without a value is NaN.
pub fn run_ours(engine: &Engine, rows: &[Vec<f64>]) -> Vec<Vec<f64>> {
    let mut scratch = engine.scratch();
    rows.iter()
        .map(|r| {
            let mut out = vec![f64::NAN; engine.outputs().len()];
            let _ = engine.evaluate(r, &mut out, &mut scratch);
            out
        })
        .collect()
}

/// The first disagreement: (row, output, ours, theirs).
pub fn disagreement(
    engine: &Engine,
    ours: &[Vec<f64>],
    theirs: &[Vec<f64>],
) -> Option<(usize, usize, f64, f64)> {
    for (i, (a, b)) in ours.iter().zip(theirs).enumerate() {
        for (o, (&x, &y)) in a.iter().zip(b).enumerate() {
            let width = engine.outputs()[o].var.universe.width();
            let same = (x.is_nan() && y.is_nan()) || x == y || (x - y).abs() <= TOLERANCE * width;
            if !same {
                return Some((i, o, x, y));
            }
        }
    }
    None
}

pub fn import_fll(text: &str, name: &str) -> Result<std::sync::Arc<Engine>, String> {
    let imported =
        formats::import_str(text, Format::Fll, Path::new(name)).map_err(|e| e.to_string())?;
    from_system(imported.system, "", name)
        .map(|l| l.engine)
        .map_err(|e| e.to_string())
}

// ---------------------------------------------------------------------------------------
// The examples Debian ships.

/// splitmix64: a small seeded generator, so that a failing seed reproduces anywhere.
#[derive(Clone)]
pub struct Rng(pub u64);

impl Rng {
    pub fn next(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9e37_79b9_7f4a_7c15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
        z ^ (z >> 31)
    }
    pub fn unit(&mut self) -> f64 {
        (self.next() >> 11) as f64 / (1u64 << 53) as f64
    }
    pub fn below(&mut self, n: usize) -> usize {
        (self.next() % n as u64) as usize
    }
    pub fn range(&mut self, lo: f64, hi: f64) -> f64 {
        lo + (hi - lo) * self.unit()
    }
    pub fn chance(&mut self, p: f64) -> bool {
        self.unit() < p
    }
    pub fn pick<T: Copy>(&mut self, items: &[T]) -> T {
        items[self.below(items.len())]
    }
    /// A value rounded to 3 decimals (ties and plateaus happen, as in written systems).
    pub fn round(&mut self, lo: f64, hi: f64) -> f64 {
        (self.range(lo, hi) * 1000.0).round() / 1000.0
    }
}
