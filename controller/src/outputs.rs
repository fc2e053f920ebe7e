//! Writing the command's output files without harming its inputs.
//!
//! A tired engineer's `--out` can name an input (`--out cam.ron` for the camera being
//! calibrated from `cam.ron`), or an output's place can hold a link to one (a
//! `measurements.csv` linked to the frames' `camera.ron`). So an output that is the same file
//! as an input is refused before anything runs ([`refuse_inputs`]), and every output is
//! written beside its place and renamed onto it ([`write_replacing`]): a link or a second
//! hard link found there is replaced, never written through, and a reader never sees half a
//! file.

use std::path::{Path, PathBuf};

/// Whether `a` and `b` name the same file: the same device and inode where both exist (a
/// symbolic or hard link to it, `..` in the path), else the same place, the folder resolved
/// and the name as given (a file not yet written).
#[must_use]
pub fn same_file(a: &Path, b: &Path) -> bool {
    use std::os::unix::fs::MetadataExt;
    match (std::fs::metadata(a), std::fs::metadata(b)) {
        (Ok(x), Ok(y)) => x.dev() == y.dev() && x.ino() == y.ino(),
        (Err(_), Err(_)) => place(a).is_some_and(|p| place(b) == Some(p)),
        // One exists and the other does not: not the same file.
        _ => false,
    }
}

/// `path` with its folder resolved (links, `..`) and its own name as given.
fn place(path: &Path) -> Option<PathBuf> {
    let parent = match path.parent() {
        Some(d) if !d.as_os_str().is_empty() => d,
        _ => Path::new("."),
    };
    Some(parent.canonicalize().ok()?.join(path.file_name()?))
}

/// Refuses `output` (named by `option`, as `--out`) when it is the same file as one of
/// `inputs` (each with what it is: "the camera file"), saying which.
///
/// # Errors
/// The message naming the output, the input and why.
pub fn refuse_inputs(output: &Path, option: &str, inputs: &[(&Path, &str)]) -> Result<(), String> {
    match inputs.iter().find(|(input, _)| same_file(output, input)) {
        Some((input, what)) => Err(format!(
            "{option} {} is {what} of this run ({}): it would be overwritten",
            output.display(),
            input.display()
        )),
        None => Ok(()),
    }
}

/// Writes `bytes` to `path` by writing a new file beside it and renaming that onto `path`, so
/// that a link found at `path` is replaced, not written through. A path that is (or links to)
/// a device, a FIFO or a socket (`/dev/stdout`, `/dev/fd/1`, a shell's `>(gzip > x.gz)`) is
/// written straight to: it is a stream, not a file to replace.
///
/// # Errors
/// The folder cannot be written, or `path` is a folder.
pub fn write_replacing(path: impl AsRef<Path>, bytes: impl AsRef<[u8]>) -> std::io::Result<()> {
    let (path, bytes) = (path.as_ref(), bytes.as_ref());
    write_via(path, |tmp| {
        use std::io::Write;
        std::fs::OpenOptions::new()
            .write(true)
            .truncate(true)
            .open(tmp)?
            .write_all(bytes)
    })
}

/// [`write_replacing`] for a writer of its own: `write` writes the file at the path it is
/// given (made empty for it beforehand, so a link planted at that name is not followed),
/// a sibling of `path` whose name ends as `path`'s does (an image writer tells the format by
/// the extension).
///
/// # Errors
/// As `write`, or the rename.
pub fn write_via(
    path: &Path,
    write: impl FnOnce(&Path) -> std::io::Result<()>,
) -> std::io::Result<()> {
    match std::fs::metadata(path) {
        Ok(m) if m.is_dir() => {
            return Err(std::io::Error::new(
                std::io::ErrorKind::IsADirectory,
                "a folder is in the way",
            ))
        }
        // A stream: renaming a file onto `/dev/stdout` would replace the link, as root for
        // every process of the machine.
        Ok(m) if !m.is_file() => return write(path),
        _ => {}
    }
    let name = path.file_name().map_or_else(
        || std::ffi::OsString::from("out"),
        std::ffi::OsStr::to_os_string,
    );
    // A fresh name, made exclusively: a file or link already there (another run's, or one
    // planted in a shared folder) is never opened.
    static COUNT: std::sync::atomic::AtomicU64 = std::sync::atomic::AtomicU64::new(0);
    let nanos = std::time::SystemTime::now()
        .duration_since(std::time::UNIX_EPOCH)
        .map_or(0, |d| d.subsec_nanos());
    let mut last = None;
    for _ in 0..16 {
        let n = COUNT.fetch_add(1, std::sync::atomic::Ordering::Relaxed);
        let mut tmp_name =
            std::ffi::OsString::from(format!(".vpt-{}-{nanos:x}-{n}-", std::process::id()));
        tmp_name.push(&name);
        let tmp = path.with_file_name(tmp_name);
        match std::fs::OpenOptions::new()
            .write(true)
            .create_new(true)
            .open(&tmp)
        {
            Ok(_) => {
                // The file replaced keeps its permissions (its owner only where we may).
                let keep = |()| match std::fs::metadata(path) {
                    Ok(m) if m.is_file() => std::fs::set_permissions(&tmp, m.permissions()),
                    _ => Ok(()),
                };
                let done = write(&tmp)
                    .and_then(keep)
                    .and_then(|()| std::fs::rename(&tmp, path));
                if done.is_err() {
                    let _ = std::fs::remove_file(&tmp);
                }
                return done;
            }
            Err(e) if e.kind() == std::io::ErrorKind::AlreadyExists => last = Some(e),
            Err(e) => return Err(e),
        }
    }
    Err(last.unwrap_or_else(|| std::io::Error::other("no free temporary name")))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn links_are_replaced_not_written_through_and_inputs_are_named() {
        let dir = std::env::temp_dir().join(format!("vpt-outputs-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&dir);
        std::fs::create_dir_all(dir.join("sub")).expect("dir");
        let input = dir.join("camera.ron");
        std::fs::write(&input, "camera").expect("writes");
        let soft = dir.join("soft.csv");
        std::os::unix::fs::symlink(&input, &soft).expect("link");
        let hard = dir.join("hard.csv");
        std::fs::hard_link(&input, &hard).expect("link");
        for (out, why) in [
            (&soft, "a symbolic link"),
            (&hard, "a hard link"),
            (&dir.join("sub/../camera.ron"), "through .."),
        ] {
            assert!(same_file(out, &input), "{why}");
            let e = refuse_inputs(out, "--out", &[(&input, "the camera file")]).expect_err(why);
            assert!(
                e.contains("the camera file") && e.contains("overwritten"),
                "{e}"
            );
        }
        assert!(!same_file(&dir.join("new.csv"), &input));
        assert!(same_file(&dir.join("new.csv"), &dir.join("sub/../new.csv")));
        // Written through neither link: the input keeps its bytes.
        write_replacing(&soft, b"csv").expect("writes");
        write_replacing(&hard, b"csv").expect("writes");
        // A file replaced keeps its mode.
        use std::os::unix::fs::PermissionsExt;
        let private = dir.join("private.csv");
        std::fs::write(&private, "old").expect("writes");
        std::fs::set_permissions(&private, std::fs::Permissions::from_mode(0o600)).expect("chmod");
        write_replacing(&private, b"new").expect("writes");
        let mode = std::fs::metadata(&private)
            .expect("meta")
            .permissions()
            .mode();
        assert_eq!(mode & 0o777, 0o600);
        assert_eq!(std::fs::read(&input).expect("input"), b"camera");
        assert_eq!(std::fs::read(&soft).expect("output"), b"csv");
        assert!(!std::fs::symlink_metadata(&soft).expect("meta").is_symlink());
        assert!(write_replacing(dir.join("sub"), b"x").is_err(), "a folder");
        // A stream is written to, not replaced: a link to /dev/null stays a link.
        let null = dir.join("null.json");
        std::os::unix::fs::symlink("/dev/null", &null).expect("link");
        write_replacing(&null, b"lines").expect("writes");
        assert!(std::fs::symlink_metadata(&null).expect("meta").is_symlink());
        // Nothing left beside them.
        let left: Vec<_> = std::fs::read_dir(&dir)
            .expect("dir")
            .filter_map(Result::ok)
            .filter(|e| e.file_name().to_string_lossy().starts_with(".vpt-"))
            .collect();
        assert!(left.is_empty(), "{left:?}");
        let _ = std::fs::remove_dir_all(&dir);
    }
}
