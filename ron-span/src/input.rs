//! Reading an input file within bounds: the one reader every crate of the workspace uses for
//! the files a user names (here because every crate depends on this one).
//!
//! `std::fs::read_to_string` reads whatever a path gives: `/dev/zero` or a link to it until
//! memory runs out, a 3 GB file padded after a valid JPEG whole, and a FIFO blocks on opening
//! until something writes to it. An input here is a regular file (a link to one is followed)
//! or a FIFO (a shell's `<(...)`, opened without waiting for a writer), of at most a stated
//! size, read with that bound, so that a file growing meanwhile is cut off there too.

use std::io::Read;
use std::path::Path;

/// Most bytes a text input (a RON, DBC, FLL, FIS or FCL file, a label file) may hold: 64 MiB,
/// many times the largest the project knows (TuSimple's whole label set is a few MB).
pub const MAX_TEXT_BYTES: u64 = 64 << 20;

/// Most bytes an image file may hold: 128 MiB, a 4096 x 4096 image at 8 bytes a pixel.
pub const MAX_IMAGE_BYTES: u64 = 128 << 20;

/// The bytes of the regular file (or FIFO) at `path`, at most `max` of them.
///
/// # Errors
/// An unreadable path, one that is neither a regular file nor a FIFO (a folder, a device such
/// as `/dev/zero`, a socket: refused before it is opened), or over `max` bytes.
pub fn read_bounded(path: impl AsRef<Path>, max: u64) -> std::io::Result<Vec<u8>> {
    use std::os::unix::fs::FileTypeExt;
    let path = path.as_ref();
    let meta = std::fs::metadata(path)?;
    let fifo = meta.file_type().is_fifo();
    if !meta.is_file() && !fifo {
        let kind = if meta.is_dir() {
            "a folder"
        } else {
            "a device or a socket"
        };
        return Err(std::io::Error::new(
            std::io::ErrorKind::InvalidInput,
            format!("not a regular file ({kind})"),
        ));
    }
    let too_big = |bytes: u64| {
        std::io::Error::new(
            std::io::ErrorKind::InvalidData,
            format!(
                "{bytes} bytes: over the {} MiB such a file may hold",
                max >> 20
            ),
        )
    };
    if meta.len() > max {
        return Err(too_big(meta.len()));
    }
    let mut bytes = Vec::with_capacity(usize::try_from(meta.len()).unwrap_or(0));
    if fifo {
        read_pipe(path, max, &mut bytes)?;
    } else {
        std::fs::File::open(path)?
            .take(max.saturating_add(1))
            .read_to_end(&mut bytes)?;
    }
    if bytes.len() as u64 > max {
        return Err(too_big(bytes.len() as u64));
    }
    Ok(bytes)
}

/// A FIFO read to its end, at most `max + 1` bytes: opened without waiting (a FIFO nobody
/// writes to reads as empty, where a plain open waits for a writer for ever), then read as
/// its writer writes (a shell's `--camera <(git show HEAD:lane-vision/cameras/park.ron)`).
fn read_pipe(path: &Path, max: u64, bytes: &mut Vec<u8>) -> std::io::Result<()> {
    use std::os::unix::fs::OpenOptionsExt;
    // O_NONBLOCK, the same on every Linux architecture and on the BSDs' and macOS's.
    #[cfg(target_os = "linux")]
    const O_NONBLOCK: i32 = 0o4000;
    #[cfg(not(target_os = "linux"))]
    const O_NONBLOCK: i32 = 0x0004;
    let mut f = std::fs::OpenOptions::new()
        .read(true)
        .custom_flags(O_NONBLOCK)
        .open(path)?;
    let mut buf = [0u8; 64 * 1024];
    loop {
        match f.read(&mut buf) {
            Ok(0) => return Ok(()),
            Ok(n) => {
                bytes.extend_from_slice(&buf[..n]);
                if bytes.len() as u64 > max {
                    return Ok(());
                }
            }
            // The writer has not written yet.
            Err(e) if e.kind() == std::io::ErrorKind::WouldBlock => {
                std::thread::sleep(std::time::Duration::from_millis(5));
            }
            Err(e) if e.kind() == std::io::ErrorKind::Interrupted => {}
            Err(e) => return Err(e),
        }
    }
}

/// The text of the regular file at `path`: [`read_bounded`] to [`MAX_TEXT_BYTES`], as UTF-8,
/// without a leading byte-order mark.
///
/// # Errors
/// As [`read_bounded`], or text that is not UTF-8.
pub fn read_text(path: impl AsRef<Path>) -> std::io::Result<String> {
    let mut bytes = read_bounded(path, MAX_TEXT_BYTES)?;
    // A byte-order mark, as Windows' editors write one, is no part of the text: left in, every
    // parser refused the file at 1:1 with the mark invisible in its message.
    if bytes.starts_with(&[0xef, 0xbb, 0xbf]) {
        bytes.drain(..3);
    }
    String::from_utf8(bytes).map_err(|e| {
        std::io::Error::new(
            std::io::ErrorKind::InvalidData,
            format!("not UTF-8 text (byte {})", e.utf8_error().valid_up_to()),
        )
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn devices_folders_fifos_and_large_files_are_refused_before_reading() {
        let dir = std::env::temp_dir().join(format!("ron-span-input-{}", std::process::id()));
        std::fs::create_dir_all(&dir).expect("dir");
        let e = read_text(Path::new("/dev/zero")).expect_err("a device");
        assert!(e.to_string().contains("not a regular file"), "{e}");
        let link = dir.join("zero.ron");
        let _ = std::fs::remove_file(&link);
        std::os::unix::fs::symlink("/dev/zero", &link).expect("link");
        assert!(read_text(&link).is_err(), "a link to a device");
        assert!(read_text(&dir)
            .expect_err("a folder")
            .to_string()
            .contains("a folder"));
        // A FIFO nobody writes to reads as empty at once (a plain open waited for a writer for
        // ever); one with a writer reads what it writes, as a shell's `<(...)` gives it.
        let fifo = dir.join("fifo.ron");
        let _ = std::fs::remove_file(&fifo);
        let made = std::process::Command::new("mkfifo").arg(&fifo).status();
        if made.is_ok_and(|s| s.success()) {
            assert_eq!(read_text(&fifo).expect("no writer"), "");
            let writer = {
                let fifo = fifo.clone();
                // Opening waits for a reader; a reader that found no writer yet and closed
                // makes the write fail (a broken pipe): written again until it is read.
                std::thread::spawn(move || {
                    for _ in 0..1000 {
                        if std::fs::write(&fifo, "(rules: [])").is_ok() {
                            return;
                        }
                        std::thread::sleep(std::time::Duration::from_millis(2));
                    }
                })
            };
            let mut text = String::new();
            // The reader may open before the writer (empty) or after: read until it has it.
            for _ in 0..1000 {
                text = read_text(&fifo).expect("reads");
                if !text.is_empty() {
                    break;
                }
                std::thread::sleep(std::time::Duration::from_millis(2));
            }
            writer.join().expect("writer");
            assert_eq!(text, "(rules: [])");
        }
        // A sparse file of 3 MB against a bound of 1 MB: refused from its length.
        let big = dir.join("big.txt");
        std::fs::File::create(&big)
            .and_then(|f| f.set_len(3 << 20))
            .expect("sparse file");
        let e = read_bounded(&big, 1 << 20).expect_err("too big");
        assert!(e.to_string().contains("3145728 bytes"), "{e}");
        std::fs::write(&big, "é").expect("writes");
        assert_eq!(read_text(&big).expect("text"), "é");
        std::fs::write(&big, "\u{feff}(a: 1)").expect("writes");
        assert_eq!(read_text(&big).expect("text"), "(a: 1)", "the mark dropped");
        std::fs::write(&big, [0xff, 0x41]).expect("writes");
        assert!(read_text(&big)
            .expect_err("not UTF-8")
            .to_string()
            .contains("UTF-8"));
        let _ = std::fs::remove_dir_all(&dir);
    }
}
