//! `vpt --version` and `vpt completions`.

use std::process::Command;

fn vpt(args: &[&str]) -> std::process::Output {
    Command::new(env!("CARGO_BIN_EXE_vpt"))
        .args(args)
        .output()
        .expect("vpt runs")
}

#[test]
fn the_version_says_the_features_built_in() {
    let o = vpt(&["--version"]);
    assert!(o.status.success());
    let text = String::from_utf8_lossy(&o.stdout);
    assert!(
        text.starts_with(concat!("vpt ", env!("CARGO_PKG_VERSION"), " (features:")),
        "{text}"
    );
    assert_eq!(text.contains(" sim"), cfg!(feature = "sim"), "{text}");
    assert_eq!(
        text.contains(" v4l2"),
        cfg!(all(feature = "v4l2", target_os = "linux")),
        "{text}"
    );
}

#[test]
fn completion_scripts_are_written_for_each_shell() {
    for shell in ["bash", "zsh", "fish", "elvish", "powershell"] {
        let o = vpt(&["completions", shell]);
        assert!(o.status.success(), "{shell}");
        let script = String::from_utf8_lossy(&o.stdout);
        for word in ["run", "rules", "frames", "--record"] {
            assert!(script.contains(word), "{shell} completes {word}");
        }
    }
    // The bash script is valid bash.
    let dir = std::env::temp_dir().join(format!("vpt-completions-{}", std::process::id()));
    std::fs::create_dir_all(&dir).expect("dir");
    let path = dir.join("vpt.bash");
    std::fs::write(&path, vpt(&["completions", "bash"]).stdout).expect("write");
    let check = Command::new("bash")
        .arg("-n")
        .arg(&path)
        .status()
        .expect("bash");
    assert!(check.success(), "bash -n");
    let o = vpt(&["completions", "tcsh"]);
    assert!(!o.status.success(), "an unknown shell is refused");
}
