//! Mutation fuzz of the files and text the controller reads: vehicle configurations, frame
//! descriptions, DBC files and candump frames. Each mutant is read (and, when it reads, used:
//! assembled, encoded, decoded) inside `catch_unwind`; none may panic. Seeded and
//! deterministic; `VPT_FUZZ_SEED` picks another seed.

use std::panic::{catch_unwind, AssertUnwindSafe};
use std::path::Path;
use std::time::{Duration, Instant};

use controller::can::{CanFrame, FrameSpec};
use controller::run::VehicleConfig;

const CASES: usize = 2000;

/// xorshift64*: small, seeded, good enough to pick mutations.
struct Rng(u64);

impl Rng {
    fn next(&mut self) -> u64 {
        self.0 ^= self.0 >> 12;
        self.0 ^= self.0 << 25;
        self.0 ^= self.0 >> 27;
        self.0.wrapping_mul(0x2545_F491_4F6C_DD1D)
    }

    fn below(&mut self, n: usize) -> usize {
        (self.next() % n.max(1) as u64) as usize
    }
}

fn seed() -> u64 {
    std::env::var("VPT_FUZZ_SEED")
        .ok()
        .and_then(|s| s.parse().ok())
        .unwrap_or(0x5EED_CAFE)
}

const TOKENS: &[&str] = &[
    "1e308",
    "-1e308",
    "NaN",
    "inf",
    "-inf",
    "0",
    "-1",
    "0.0",
    "4294967296",
    "((((((((",
    ")",
    "\"",
    "#",
    ",",
    ":",
    "99999999999999999999",
    "-",
    "|",
    "@",
    "BO_ ",
    "SG_ ",
];

/// One to three mutations of `text`: byte changes, deletions, duplicated spans, inserted
/// tokens, truncation.
fn mutate(text: &str, rng: &mut Rng) -> String {
    let mut b = text.as_bytes().to_vec();
    for _ in 0..=rng.below(3) {
        if b.is_empty() {
            break;
        }
        let at = rng.below(b.len());
        match rng.below(6) {
            0 => b[at] ^= 1 << rng.below(8),
            1 => {
                let set = b" 0123456789.-+eE()[]{},:;\"'#xX|@";
                b[at] = set[rng.below(set.len())];
            }
            2 => {
                let end = (at + 1 + rng.below(16)).min(b.len());
                b.drain(at..end);
            }
            3 => {
                let end = (at + 1 + rng.below(32)).min(b.len());
                let span = b[at..end].to_vec();
                b.splice(at..at, span);
            }
            4 => {
                let t = TOKENS[rng.below(TOKENS.len())].as_bytes();
                b.splice(at..at, t.iter().copied());
            }
            _ => b.truncate(at),
        }
    }
    String::from_utf8_lossy(&b).into_owned()
}

/// Runs `case` on `CASES` mutants of each of `files`, asserting that none panics or takes long;
/// returns how many mutants `case` accepted.
fn fuzz(kind: &str, files: &[String], case: impl Fn(&str) -> bool) -> usize {
    let mut rng = Rng(seed() ^ kind.len() as u64);
    let mut accepted = 0;
    let mut panics = Vec::new();
    let start = Instant::now();
    for k in 0..CASES {
        let original = &files[k % files.len()];
        let text = mutate(original, &mut rng);
        let t = Instant::now();
        match catch_unwind(AssertUnwindSafe(|| case(&text))) {
            Ok(true) => accepted += 1,
            Ok(false) => {}
            Err(_) => panics.push(text.clone()),
        }
        assert!(
            t.elapsed() < Duration::from_secs(10),
            "{kind}: case {k} took {:?}:\n{text}",
            t.elapsed()
        );
    }
    assert!(
        panics.is_empty(),
        "{kind}: {} of {CASES} mutants panicked; the first:\n{}",
        panics.len(),
        panics[0]
    );
    eprintln!(
        "{kind}: {CASES} mutants, {accepted} accepted, {:.1} s",
        start.elapsed().as_secs_f64()
    );
    accepted
}

fn read(path: &str) -> String {
    std::fs::read_to_string(path).unwrap_or_else(|e| panic!("{path}: {e}"))
}

#[test]
fn mutated_vehicle_configurations_never_panic() {
    let files = vec![read("configs/vehicle.ron")];
    let accepted = fuzz("vehicle", &files, |text| {
        let Ok(cfg) = VehicleConfig::from_ron(text, Path::new("configs/vehicle.ron")) else {
            return false;
        };
        cfg.assemble(Path::new("configs")).is_ok()
    });
    assert!(
        accepted >= CASES / 50,
        "too few mutants assembled: {accepted}"
    );
}

fn use_frame(spec: &FrameSpec) {
    for s in &spec.signals {
        for v in [0.0, 1.0, -1.0, 1e308, f64::NAN] {
            if let Ok(f) = spec.encode(&[(s.name.as_str(), v)], 3) {
                let _ = spec.decode(&f);
            }
        }
    }
}

#[test]
fn mutated_frame_descriptions_never_panic() {
    let files = vec![
        read("frames/park_steering.ron"),
        read("frames/toyota_steering_lka.ron"),
    ];
    let accepted = fuzz("frame", &files, |text| {
        let Ok(spec) = FrameSpec::from_ron(text) else {
            return false;
        };
        use_frame(&spec);
        true
    });
    assert!(accepted >= CASES / 50, "too few mutants read: {accepted}");
}

#[test]
fn mutated_dbc_files_never_panic() {
    let files = vec![
        read("../testdata/can/toyota_prius_2010_pt.dbc"),
        read("../testdata/can/toyota_nodsu_pt.dbc"),
    ];
    let names = ["STEERING_LKA", "STEERING_LTA", "GEAR_PACKET"];
    let accepted = fuzz("dbc", &files, |text| {
        let mut any = false;
        for name in names {
            if let Ok(spec) = FrameSpec::from_dbc(text, name) {
                use_frame(&spec);
                any = true;
            }
        }
        any
    });
    assert!(accepted >= CASES / 50, "too few mutants read: {accepted}");
}

#[test]
fn mutated_candump_frames_never_panic() {
    let files: Vec<String> = [
        "2E4#81FA24008D000000",
        "120#0000010000000A5C",
        "1FFFFFFF#",
        "000002E4#8500000073000000",
        "7FF#00",
    ]
    .iter()
    .map(|s| (*s).to_string())
    .collect();
    let spec = FrameSpec::from_ron(&read("frames/park_steering.ron")).expect("frame");
    let accepted = fuzz("candump", &files, |text| {
        let Ok(f) = text.parse::<CanFrame>() else {
            return false;
        };
        let _ = spec.decode(&f);
        let _ = f.to_string();
        true
    });
    assert!(accepted >= CASES / 50, "too few mutants read: {accepted}");
}
