//! Seeded mutation fuzzing of configuration files, shared by lane-vision's and park-sim's
//! fuzz tests (park-sim includes this file by path): no fuzzing crate is a dependency, and a
//! fixed seed makes every failure reproducible from its case number.

use std::panic::{catch_unwind, AssertUnwindSafe};
use std::sync::{mpsc, Arc};
use std::time::{Duration, Instant};

/// splitmix64: small, seedable, good enough to pick mutations.
pub struct Rng(u64);

impl Rng {
    pub fn new(seed: u64) -> Self {
        Self(seed)
    }

    pub fn next(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut x = self.0;
        x = (x ^ (x >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        x = (x ^ (x >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        x ^ (x >> 31)
    }

    /// Uniform in `0..n` (`n > 0`).
    pub fn below(&mut self, n: usize) -> usize {
        (self.next() % n as u64) as usize
    }
}

/// Numbers that break unchecked arithmetic: the extremes, the non-finite, zero and -1.
const HUGE: [&str; 16] = [
    "1e308",
    "-1e308",
    "NaN",
    "inf",
    "-inf",
    "0",
    "0.0",
    "-1",
    "-1.0",
    "1e9",
    "1e-300",
    "0.001",
    "4294967295",
    "18446744073709551615",
    "99999999999999999999999",
    "-0.0",
];

/// Bytes that change RON's structure.
const STRUCTURAL: &[u8] = b"()[]{},:.\"'-+0123456789eE_ /\n#rSomeN";

/// `text` with one to three mutations: a bit flipped, a byte replaced, a span deleted, a span
/// duplicated, a number replaced by an extreme, or the text truncated.
pub fn mutate(text: &str, rng: &mut Rng) -> String {
    let mut b = text.as_bytes().to_vec();
    for _ in 0..1 + rng.below(3) {
        if b.is_empty() {
            break;
        }
        let n = b.len();
        let at = rng.below(n);
        match rng.below(7) {
            0 => b[at] ^= 1 << rng.below(8),
            1 => b[at] = STRUCTURAL[rng.below(STRUCTURAL.len())],
            2 => {
                let len = (1 + rng.below(16)).min(n - at);
                b.drain(at..at + len);
            }
            3 => {
                let len = (1 + rng.below(64)).min(n - at);
                let span: Vec<u8> = b[at..at + len].to_vec();
                let to = rng.below(n + 1);
                b.splice(to..to, span);
            }
            4 | 5 => {
                // The number token at or after `at` (digits, sign, point, exponent).
                let is_num = |c: u8| c.is_ascii_digit() || matches!(c, b'.' | b'-' | b'e' | b'+');
                let Some(start) = (at..n).chain(0..at).find(|&k| b[k].is_ascii_digit()) else {
                    continue;
                };
                let mut s = start;
                while s > 0 && is_num(b[s - 1]) {
                    s -= 1;
                }
                let mut e = start;
                while e < n && is_num(b[e]) {
                    e += 1;
                }
                let with = HUGE[rng.below(HUGE.len())].as_bytes();
                b.splice(s..e, with.iter().copied());
            }
            _ => b.truncate(at),
        }
    }
    String::from_utf8_lossy(&b).into_owned()
}

/// What one case did.
#[derive(Debug, Clone, PartialEq)]
pub enum Outcome {
    /// Loaded and used.
    Used,
    /// Refused with a message as it should be (file first).
    Refused,
    /// Refused with a message that does not name its file: the message.
    Unlocated(String),
}

/// The result of a fuzz run.
#[derive(Debug)]
pub struct Report {
    pub cases: usize,
    pub used: usize,
    pub refused: usize,
    /// `(case, message)` of the panics.
    pub panics: Vec<(usize, String)>,
    /// `(case, message)` of refusals that did not name the file.
    pub unlocated: Vec<(usize, String)>,
    pub slowest: Duration,
    pub wall: Duration,
}

/// Runs `case` on `cases` mutants of `seeds` (`(file name, text)`, taken in turn), each
/// inside `catch_unwind` on a worker thread; a case that takes longer than `limit` fails the
/// test at once with its text (a hang cannot be caught, only waited out).
pub fn run(
    kind: &str,
    seeds: &[(String, String)],
    cases: usize,
    seed: u64,
    limit: Duration,
    case: impl Fn(usize, &str, &str) -> Outcome + Send + 'static,
) -> Report {
    let mut rng = Rng::new(seed);
    let mutants: Arc<Vec<(usize, String)>> = Arc::new(
        (0..cases)
            .map(|i| {
                let k = i % seeds.len();
                (k, mutate(&seeds[k].1, &mut rng))
            })
            .collect(),
    );
    let names: Arc<Vec<String>> = Arc::new(seeds.iter().map(|s| s.0.clone()).collect());
    let (tx, rx) = mpsc::channel();
    let (m, n) = (Arc::clone(&mutants), Arc::clone(&names));
    let t0 = Instant::now();
    std::thread::spawn(move || {
        for (i, (k, text)) in m.iter().enumerate() {
            let t = Instant::now();
            let r = catch_unwind(AssertUnwindSafe(|| case(*k, &n[*k], text)));
            let r = r.map_err(|e| {
                e.downcast_ref::<String>()
                    .cloned()
                    .or_else(|| e.downcast_ref::<&str>().map(|s| (*s).to_string()))
                    .unwrap_or_default()
            });
            if tx.send((i, r, t.elapsed())).is_err() {
                return;
            }
        }
    });
    let mut report = Report {
        cases,
        used: 0,
        refused: 0,
        panics: Vec::new(),
        unlocated: Vec::new(),
        slowest: Duration::ZERO,
        wall: Duration::ZERO,
    };
    for i in 0..cases {
        let Ok((j, r, took)) = rx.recv_timeout(limit) else {
            let (k, text) = &mutants[i];
            panic!(
                "{kind} case {i} (a mutant of {}) did not finish in {limit:?}:\n{text}",
                names[*k]
            );
        };
        assert_eq!(i, j);
        report.slowest = report.slowest.max(took);
        match r {
            Ok(Outcome::Used) => report.used += 1,
            Ok(Outcome::Refused) => report.refused += 1,
            Ok(Outcome::Unlocated(m)) => report.unlocated.push((i, m)),
            Err(m) => report.panics.push((i, m)),
        }
    }
    report.wall = t0.elapsed();
    eprintln!(
        "{kind}: {} cases in {:.1} s ({} used, {} refused, {} unlocated, {} panics), slowest case {:.0} ms",
        report.cases,
        report.wall.as_secs_f64(),
        report.used,
        report.refused,
        report.unlocated.len(),
        report.panics.len(),
        report.slowest.as_secs_f64() * 1e3
    );
    report
}

/// Fails the test on any panic or unlocated refusal (printing the mutant), or when fewer than
/// `min_used` mutants loaded (the run would then test only the parser).
pub fn assert_clean(
    kind: &str,
    report: &Report,
    seeds: &[(String, String)],
    seed: u64,
    min_used: usize,
) {
    let text = |i: usize| {
        let mut rng = Rng::new(seed);
        let mut t = String::new();
        for j in 0..=i {
            t = mutate(&seeds[j % seeds.len()].1, &mut rng);
        }
        t
    };
    if let Some((i, m)) = report.panics.first() {
        panic!(
            "{kind}: {} panics; case {i}: {m}\n{}",
            report.panics.len(),
            text(*i)
        );
    }
    if let Some((i, m)) = report.unlocated.first() {
        panic!(
            "{kind}: {} refusals without their file; case {i}: {m}\n{}",
            report.unlocated.len(),
            text(*i)
        );
    }
    assert!(
        report.used >= min_used,
        "{kind}: only {} of {} mutants loaded",
        report.used,
        report.cases
    );
    assert!(report.refused > 0, "{kind}: no mutant was refused");
}
