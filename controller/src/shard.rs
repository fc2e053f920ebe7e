//! Runs that outgrow one machine: a sweep, or one stage of a tuning, is a list of independent
//! simulated runs; `--shard K/N` runs one slice of it and writes the slice's results as JSON
//! lines, and `vpt merge` puts the slices back together into exactly the lines the unsharded
//! run writes. Any scheduler that starts N copies of a command with an index (GNU parallel, a
//! Slurm job array, a Kubernetes indexed Job) can then spread the runs.
//!
//! A shard file is JSON lines: a header `{"kind", "shard", "of", "runs"}` (so that a shard that
//! got no run still shows it ran), then one `{"index", "result"}` per run of its slice, `index`
//! being the run's place in the whole list and `result` the line the unsharded run writes for it.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::str::FromStr;

use serde_json::{json, Value};

/// Shard `k` of `n` (1-based): the runs whose index `i` has `i % n == k - 1`, so that runs of
/// similar cost (neighbours in a sweep) spread over the shards.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Shard {
    /// This shard, from 1.
    pub k: usize,
    /// How many shards.
    pub n: usize,
}

/// The most shards a list is cut into (more than any job array needs).
pub const MAX_SHARDS: usize = 100_000;

impl FromStr for Shard {
    type Err = String;

    fn from_str(s: &str) -> Result<Self, String> {
        let bad = || format!("--shard wants K/N with 1 <= K <= N <= {MAX_SHARDS} (got {s:?})");
        let (k, n) = s.split_once('/').ok_or_else(bad)?;
        let k: usize = k.trim().parse().map_err(|_| bad())?;
        let n: usize = n.trim().parse().map_err(|_| bad())?;
        if k == 0 || k > n || n > MAX_SHARDS {
            return Err(bad());
        }
        Ok(Self { k, n })
    }
}

impl std::fmt::Display for Shard {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "{}/{}", self.k, self.n)
    }
}

impl Shard {
    /// Whether run `i` of the whole list belongs to this shard.
    #[must_use]
    pub fn contains(&self, i: usize) -> bool {
        i % self.n == self.k - 1
    }

    /// This shard's runs, each with its index in the whole list.
    #[must_use]
    pub fn select<T>(&self, items: Vec<T>) -> Vec<(usize, T)> {
        items
            .into_iter()
            .enumerate()
            .filter(|(i, _)| self.contains(*i))
            .collect()
    }

    /// The shard file's text: the header, then each run's result with its index.
    #[must_use]
    pub fn file(&self, kind: &str, total: usize, results: &[(usize, Value)]) -> String {
        let mut s = json!({"kind": kind, "shard": self.k, "of": self.n, "runs": total}).to_string();
        s.push('\n');
        for (i, r) in results {
            s.push_str(&json!({"index": i, "result": r}).to_string());
            s.push('\n');
        }
        s
    }
}

/// What [`merge`] puts back together.
#[derive(Debug, Clone, PartialEq)]
pub struct Merged {
    /// What the runs were (`sweep`, `tune`), as the shards' headers say.
    pub kind: String,
    /// Every run's result, in the order of the whole list.
    pub results: Vec<Value>,
}

impl Merged {
    /// The lines the unsharded run writes: one JSON object a run.
    #[must_use]
    pub fn lines(&self) -> String {
        let mut s = String::new();
        for r in &self.results {
            s.push_str(&r.to_string());
            s.push('\n');
        }
        s
    }
}

/// Puts shard files (name, text) back together: each of the N shards exactly once, all of one
/// list (the same kind, N and number of runs), every run exactly once.
///
/// # Errors
/// A line that is not a shard file's, shards that disagree, a shard missing or twice, a run
/// missing or twice: each named by file and line.
pub fn merge(files: &[(PathBuf, String)]) -> Result<Merged, String> {
    if files.is_empty() {
        return Err("vpt merge: no shard files given".into());
    }
    let mut header: Option<(String, usize, usize, PathBuf)> = None;
    let mut seen_shards: BTreeMap<usize, PathBuf> = BTreeMap::new();
    let mut results: BTreeMap<usize, Value> = BTreeMap::new();
    for (path, text) in files {
        let at = |line: usize| format!("{}:{line}", path.display());
        let mut lines = text
            .lines()
            .enumerate()
            .filter(|(_, l)| !l.trim().is_empty());
        let Some((h0, first)) = lines.next() else {
            return Err(format!(
                "{}: empty: not a shard file (its first line is a header)",
                path.display()
            ));
        };
        let h: Value =
            serde_json::from_str(first).map_err(|e| format!("{}: not JSON: {e}", at(h0 + 1)))?;
        let field = |name: &str| -> Result<usize, String> {
            h.get(name)
                .and_then(Value::as_u64)
                .and_then(|v| usize::try_from(v).ok())
                .ok_or_else(|| {
                    format!(
                        "{}: the header has no whole number '{name}' (a shard file starts with {{\"kind\", \"shard\", \"of\", \"runs\"}})",
                        at(h0 + 1)
                    )
                })
        };
        let kind = h
            .get("kind")
            .and_then(Value::as_str)
            .ok_or_else(|| format!("{}: the header has no 'kind'", at(h0 + 1)))?
            .to_string();
        let (k, n, runs) = (field("shard")?, field("of")?, field("runs")?);
        if k == 0 || k > n {
            return Err(format!(
                "{}: shard {k} of {n} is not a shard (1 <= K <= N)",
                at(h0 + 1)
            ));
        }
        match &header {
            None => header = Some((kind.clone(), n, runs, path.clone())),
            Some((k0, n0, r0, p0)) => {
                if (k0, *n0, *r0) != (&kind, n, runs) {
                    return Err(format!(
                        "{}: this shard is of a list of {runs} {kind} runs in {n} shards, {} of {r0} {k0} runs in {n0}: not the same list",
                        at(h0 + 1),
                        p0.display()
                    ));
                }
            }
        }
        if let Some(other) = seen_shards.insert(k, path.clone()) {
            return Err(format!(
                "{}: shard {k}/{n} is also {}",
                at(h0 + 1),
                other.display()
            ));
        }
        let shard = Shard { k, n };
        for (j, line) in lines {
            let v: Value =
                serde_json::from_str(line).map_err(|e| format!("{}: not JSON: {e}", at(j + 1)))?;
            let index = v
                .get("index")
                .and_then(Value::as_u64)
                .and_then(|i| usize::try_from(i).ok())
                .ok_or_else(|| format!("{}: no whole number 'index'", at(j + 1)))?;
            let result = v
                .get("result")
                .cloned()
                .ok_or_else(|| format!("{}: no 'result'", at(j + 1)))?;
            if index >= runs || !shard.contains(index) {
                return Err(format!(
                    "{}: run {index} is not in shard {shard} of {runs} runs",
                    at(j + 1)
                ));
            }
            if results.insert(index, result).is_some() {
                return Err(format!("{}: run {index} is there twice", at(j + 1)));
            }
        }
    }
    let Some((kind, n, runs, _)) = header else {
        return Err("vpt merge: no shard files given".into());
    };
    if let Some(k) = (1..=n).find(|k| !seen_shards.contains_key(k)) {
        return Err(format!(
            "shard {k}/{n} is missing (given: {})",
            seen_shards
                .keys()
                .map(ToString::to_string)
                .collect::<Vec<_>>()
                .join(", ")
        ));
    }
    if let Some(i) = (0..runs).find(|i| !results.contains_key(i)) {
        let k = i % n + 1;
        return Err(format!(
            "{}: run {i} is missing from shard {k}/{n}",
            seen_shards
                .get(&k)
                .map_or(Path::new("?"), |p| p.as_path())
                .display()
        ));
    }
    Ok(Merged {
        kind,
        results: results.into_values().collect(),
    })
}

#[cfg(test)]
mod tests {
    use super::Shard;

    #[test]
    fn bad_shard_arguments_are_refused_by_name() {
        for bad in [
            "",
            "1",
            "0/2",
            "3/2",
            "1/0",
            "a/2",
            "1/b",
            "-1/2",
            "1/2/3",
            "1/100000000",
        ] {
            let e = bad.parse::<Shard>().expect_err(bad);
            assert!(e.contains("--shard wants K/N"), "{bad}: {e}");
        }
        let s: Shard = " 2 / 3 ".parse().expect("spaces around the numbers");
        assert_eq!(s.to_string(), "2/3");
    }
}
