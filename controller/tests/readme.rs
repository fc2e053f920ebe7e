//! Every command in the README's `sh` blocks runs, so the guide cannot rot: each is run in README
//! order with `sh` from a copy of the repository's layout (its folders linked into a fresh
//! folder, so what the commands write lands there), with `vpt` on the PATH. A command that
//! cannot run here (a camera, a CAN bus, minutes of simulation) must be listed in [`NOT_HERE`]
//! with the place that runs it instead; a new README command that is neither runs or fails.

use std::path::{Path, PathBuf};
use std::process::Command;

/// Commands not run by this test, by prefix, and what runs them instead.
const NOT_HERE: &[(&str, &str)] = &[
    ("cargo test --workspace", "the test command itself: .ci/run runs it"),
    (
        "cargo build --release -p controller",
        "a build; .ci/run builds the release binary for tests/can-vm/run.sh",
    ),
    (
        "cargo run --release -p controller --bin vpt -- experiments",
        "about a minute in release, many in a test build: .ci/run runs it on the release binary",
    ),
    (
        "vpt tune controller/experiments/tune-set-v.ron",
        "about 200 simulated runs, an hour or more on this machine: docs/simulator.md gives its command and figures; tests/tune_cli.rs runs a tiny tuning",
    ),
    (
        "vpt run --config controller/configs/vehicle.ron --device /dev/video0 --can can0",
        "needs a camera and a CAN bus: tests/can-vm/run.sh runs `vpt run --device /dev/video0 --can vcan0` in a QEMU guest",
    ),
];

/// The README's commands: the lines of its `sh` blocks, continuation lines joined, comments
/// (a `#` after a space) and blank lines dropped.
fn commands(readme: &str) -> Vec<String> {
    let mut out = Vec::new();
    let mut in_sh = false;
    let mut pending = String::new();
    for line in readme.lines() {
        let t = line.trim_end();
        if t.starts_with("```") {
            in_sh = t == "```sh";
            continue;
        }
        if !in_sh {
            continue;
        }
        let code = match t.find(" #") {
            Some(k) if !t[..k].contains('\'') => &t[..k],
            _ => t,
        };
        let code = code.trim();
        if code.is_empty() || code.starts_with('#') {
            continue;
        }
        if let Some(head) = code.strip_suffix('\\') {
            pending.push_str(head.trim_end());
            pending.push(' ');
            continue;
        }
        pending.push_str(code);
        out.push(std::mem::take(&mut pending));
    }
    out
}

/// A folder laid out like the repository (its entries linked), to run the README from.
fn sandbox(root: &Path) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("vpt-readme-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(dir.join("bin")).expect("sandbox");
    std::fs::create_dir_all(dir.join("home")).expect("home");
    for entry in std::fs::read_dir(root).expect("repository") {
        let entry = entry.expect("entry");
        let name = entry.file_name();
        if [".git", "target", "out"].iter().any(|n| name == *n) {
            continue;
        }
        std::os::unix::fs::symlink(entry.path(), dir.join(&name)).expect("link");
    }
    std::os::unix::fs::symlink(env!("CARGO_BIN_EXE_vpt"), dir.join("bin").join("vpt"))
        .expect("vpt on the PATH");
    dir
}

#[test]
fn every_readme_command_runs() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("..");
    let readme = std::fs::read_to_string(root.join("README.md")).expect("README.md");
    let list = commands(&readme);
    assert!(list.len() > 10, "found the README's commands: {list:?}");
    let dir = sandbox(&root);
    let path = format!(
        "{}:{}",
        dir.join("bin").display(),
        std::env::var("PATH").unwrap_or_default()
    );
    let mut ran = 0;
    for cmd in &list {
        if let Some((_, why)) = NOT_HERE.iter().find(|(p, _)| cmd.starts_with(p)) {
            eprintln!("not run here: {cmd}\n  ({why})");
            continue;
        }
        assert!(
            cmd.starts_with("vpt ") || cmd.starts_with("mkdir "),
            "a README command this test does not know how to run; run it here or list it in NOT_HERE: {cmd}"
        );
        let out = Command::new("sh")
            .arg("-c")
            .arg(cmd)
            .current_dir(&dir)
            .env("PATH", &path)
            .env("HOME", dir.join("home"))
            .output()
            .expect("sh");
        assert!(
            out.status.success(),
            "the README's `{cmd}` failed ({}):\n{}\n{}",
            out.status,
            String::from_utf8_lossy(&out.stdout),
            String::from_utf8_lossy(&out.stderr)
        );
        ran += 1;
    }
    eprintln!("ran {ran} of the README's {} commands", list.len());
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn continuation_lines_and_comments_are_read_as_the_shell_would() {
    let text = "x\n```sh\nvpt a \\\n    --b c   # note\n# only a comment\n\nvpt d\n```\n```text\nvpt e\n```\n";
    assert_eq!(commands(text), ["vpt a --b c", "vpt d"]);
}

/// GitHub's anchor of a heading: lower case, punctuation other than `-` and `_` dropped, spaces
/// as `-`.
fn slug(heading: &str) -> String {
    heading
        .trim()
        .to_lowercase()
        .chars()
        .filter(|c| c.is_alphanumeric() || *c == '-' || *c == '_' || *c == ' ')
        .map(|c| if c == ' ' { '-' } else { c })
        .collect()
}

/// The anchors of a Markdown file's headings (outside code blocks).
fn anchors(text: &str) -> Vec<String> {
    let mut out = Vec::new();
    let mut in_code = false;
    for line in text.lines() {
        if line.trim_start().starts_with("```") {
            in_code = !in_code;
        } else if !in_code && line.starts_with('#') {
            out.push(slug(line.trim_start_matches('#')));
        }
    }
    out
}

/// The targets of a Markdown file's inline links `[text](target)` (outside code blocks).
fn link_targets(text: &str) -> Vec<String> {
    let mut out = Vec::new();
    let mut in_code = false;
    for line in text.lines() {
        if line.trim_start().starts_with("```") {
            in_code = !in_code;
            continue;
        }
        if in_code {
            continue;
        }
        let mut rest = line;
        while let Some(k) = rest.find("](") {
            let after = &rest[k + 2..];
            let Some(end) = after.find(')') else { break };
            out.push(after[..end].to_string());
            rest = &after[end..];
        }
    }
    out
}

#[test]
fn every_relative_link_of_the_readme_and_the_docs_resolves() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("..");
    let mut pages = vec![root.join("README.md")];
    for entry in std::fs::read_dir(root.join("docs")).expect("docs/") {
        let path = entry.expect("entry").path();
        if path.extension().is_some_and(|e| e == "md") {
            pages.push(path);
        }
    }
    let mut checked = 0;
    for page in &pages {
        let text = std::fs::read_to_string(page).expect("page");
        for target in link_targets(&text) {
            if target.contains("://") || target.starts_with("mailto:") {
                continue;
            }
            let (file, anchor) = match target.split_once('#') {
                Some((f, a)) => (f, Some(a)),
                None => (target.as_str(), None),
            };
            let path = if file.is_empty() {
                page.clone()
            } else {
                page.parent().expect("folder").join(file)
            };
            assert!(
                path.exists(),
                "{}: the link ({target}) names {}, which does not exist",
                page.display(),
                path.display()
            );
            if let Some(anchor) = anchor {
                let heads = anchors(&std::fs::read_to_string(&path).expect("linked page"));
                assert!(
                    heads.iter().any(|h| h == anchor),
                    "{}: the link ({target}) names no heading of {} (its anchors: {heads:?})",
                    page.display(),
                    path.display()
                );
            }
            checked += 1;
        }
    }
    assert!(checked > 10, "found the links: {checked}");
}

#[test]
fn anchors_and_links_are_read_as_github_writes_them() {
    assert_eq!(
        slug(" `vpt rules`: rulesets"),
        "vpt-rules-rulesets",
        "backticks and colons dropped"
    );
    assert_eq!(
        slug(" Lane vision: `vpt synth`, `vpt frame`"),
        "lane-vision-vpt-synth-vpt-frame"
    );
    assert_eq!(
        link_targets("see [a](docs/x.md#y) and [b](#z)\n```\n[c](no)\n```\n"),
        ["docs/x.md#y", "#z"]
    );
}
