//! `vpt can encode | decode | dump`: frames by hand and candump logs read, for checking a
//! vehicle's description, with the conventions of cantools (`decode` reads candump output and
//! finds each frame's message by identifier; `dump` lists a DBC).

use std::io::{BufRead, Write};
use std::path::{Path, PathBuf};
use std::process::ExitCode;

use super::{CanCommand, FrameSource};
use crate::can::candump::{self, Line};
use crate::can::dbc::Database;
use crate::can::{ChecksumKind, ChecksumSpec, FrameSpec};
use crate::{Error, Result};

fn usage(m: impl std::fmt::Display) -> Error {
    Error::Usage(m.to_string())
}

/// `--checksum SIGNAL=KIND`.
fn checksum_arg(c: &str) -> Result<ChecksumSpec> {
    let (signal, kind) = c
        .split_once('=')
        .ok_or_else(|| usage(format!("--checksum '{c}' is not SIGNAL=KIND")))?;
    let kind = match kind.to_ascii_lowercase().as_str() {
        "toyota" => ChecksumKind::ToyotaSum,
        "xor" => ChecksumKind::Xor,
        other => {
            return Err(usage(format!(
                "--checksum kind '{other}' is not toyota or xor"
            )))
        }
    };
    Ok(ChecksumSpec {
        signal: signal.to_string(),
        kind,
    })
}

fn print_notes(path: &Path, spec: &FrameSpec) {
    for note in &spec.notes {
        let _ = writeln!(
            std::io::stderr(),
            "note: {}: {}: {note}",
            path.display(),
            spec.name
        );
    }
}

fn read_ron(frame: &Path) -> Result<FrameSpec> {
    let text = ron_span::input::read_text(frame).map_err(|source| Error::Io {
        path: frame.to_path_buf(),
        source,
    })?;
    FrameSpec::from_ron(&text).map_err(|e| usage(format!("{}: {e}", frame.display())))
}

/// What frames are decoded with: one description, or a DBC's messages by identifier.
enum Decoder {
    One(FrameSpec),
    Dbc(Database, PathBuf),
}

fn decoder(source: &FrameSource) -> Result<Decoder> {
    let checksum = source.checksum.as_deref().map(checksum_arg).transpose()?;
    match (&source.dbc, &source.frame) {
        (Some(path), None) => {
            let db = Database::from_file(path).map_err(usage)?;
            if let Some(name) = &source.message {
                let mut spec = db.message(name).map_err(usage)?.clone();
                print_notes(path, &spec);
                if let Some(c) = checksum {
                    spec.checksum = Some(c);
                    spec.validate().map_err(usage)?;
                }
                return Ok(Decoder::One(spec));
            }
            let mut db = db;
            if let Some(c) = checksum {
                let mut any = false;
                for m in &mut db.messages {
                    if let Ok(spec) = &mut m.spec {
                        if spec.signals.iter().any(|s| s.name == c.signal) {
                            any = true;
                            spec.checksum = Some(c.clone());
                            if let Err(e) = spec.validate() {
                                m.spec = Err(e);
                            }
                        }
                    }
                }
                if !any {
                    return Err(usage(format!(
                        "{}: no message has a signal {} for --checksum",
                        path.display(),
                        c.signal
                    )));
                }
            }
            Ok(Decoder::Dbc(db, path.clone()))
        }
        (None, Some(frame)) => {
            if source.message.is_some() {
                return Err(usage(
                    "--message names a message of a DBC; --frame is one frame",
                ));
            }
            let mut spec = read_ron(frame)?;
            if let Some(c) = checksum {
                spec.checksum = Some(c);
                spec.validate().map_err(usage)?;
            }
            Ok(Decoder::One(spec))
        }
        _ => Err(usage(
            "give --dbc FILE (and --message NAME), or --frame FILE.ron",
        )),
    }
}

/// How decoding went, for the exit status.
#[derive(Default)]
struct Tally {
    failed: usize,
    wrong_checksum: usize,
}

/// One decoded message as cantools prints it, followed by the checksum's verdict when the
/// description has a checksum.
fn print_decoded(
    spec: &FrameSpec,
    decoded: &crate::can::Decoded,
    text: &str,
    single_line: bool,
    out: &mut dyn Write,
) -> std::io::Result<()> {
    let values: Vec<String> = spec
        .signals
        .iter()
        .zip(&decoded.values)
        .map(|(s, (name, v))| format!("{name}: {}", s.format_value(*v)))
        .collect();
    let verdict = match decoded.checksum_ok {
        Some(true) => " checksum ok",
        Some(false) => " checksum WRONG",
        None => "",
    };
    if single_line {
        writeln!(
            out,
            "{text} :: {}({}){verdict}",
            spec.name,
            values.join(", ")
        )
    } else {
        writeln!(out, "{text} ::")?;
        writeln!(out, "{}(", spec.name)?;
        writeln!(out, "    {}", values.join(",\n    "))?;
        writeln!(out, "){verdict}")
    }
}

/// Decodes one line. `strict` (a frame given as an argument): anything but a decodable frame
/// is an error. Otherwise (a stream) lines that are not frames of a known message are echoed,
/// as cantools does, and a frame that does not decode is reported after its line.
fn decode_line(
    decoder: &Decoder,
    text: &str,
    strict: bool,
    single_line: bool,
    tally: &mut Tally,
    out: &mut dyn Write,
) -> Result<std::result::Result<(), String>> {
    let echo = |out: &mut dyn Write| writeln!(out, "{text}").map_err(Error::stdio);
    let logged = match candump::parse_line(text) {
        Ok(Line::Frame(f)) => f,
        Ok(Line::SetAside(why)) if strict => {
            return Ok(Err(format!("'{text}' is {why}: nothing to decode")));
        }
        Ok(Line::Other) if strict => {
            return Ok(Err(format!(
                "'{text}' is not a frame (ID#DATA, or a line of candump)"
            )));
        }
        Ok(_) => return echo(out).map(Ok),
        Err(e) if strict => return Ok(Err(e.to_string())),
        Err(e) => {
            echo(out)?;
            tally.failed += 1;
            return Ok(Err(e.to_string()));
        }
    };
    let frame = &logged.frame;
    let spec = match decoder {
        Decoder::One(spec) => {
            if (frame.id, frame.extended) != (spec.id, spec.extended) && !strict {
                return echo(out).map(Ok);
            }
            spec
        }
        Decoder::Dbc(db, path) => match db.by_id(frame.id, frame.extended) {
            None if strict => {
                return Ok(Err(format!(
                    "{}: no message has the {} identifier {:X} of frame {frame}",
                    path.display(),
                    if frame.extended {
                        "extended"
                    } else {
                        "standard"
                    },
                    frame.id
                )))
            }
            None => return echo(out).map(Ok),
            Some(m) => match &m.spec {
                Ok(spec) => spec,
                Err(e) => {
                    let e = crate::can::dbc::at_file(path, e.clone());
                    if strict {
                        return Ok(Err(e.to_string()));
                    }
                    writeln!(out, "{text} :: {e}").map_err(Error::stdio)?;
                    tally.failed += 1;
                    return Ok(Ok(()));
                }
            },
        },
    };
    match spec.decode(frame) {
        Ok(d) => {
            if d.checksum_ok == Some(false) {
                tally.wrong_checksum += 1;
            }
            print_decoded(spec, &d, text, single_line, out).map_err(Error::stdio)?;
            Ok(Ok(()))
        }
        Err(e) if strict => Ok(Err(e.to_string())),
        Err(e) => {
            writeln!(out, "{text} :: {e}").map_err(Error::stdio)?;
            tally.failed += 1;
            Ok(Ok(()))
        }
    }
}

/// Decodes every line of a stream; `label` names it in messages (`<stdin>`, a file).
/// Longest line `vpt can decode` reads as a candump line (one is under 200 bytes).
const MAX_LINE_BYTES: u64 = 4096;

fn decode_stream(
    decoder: &Decoder,
    input: &mut dyn BufRead,
    label: &str,
    single_line: bool,
    tally: &mut Tally,
    out: &mut dyn Write,
) -> Result<()> {
    let mut buf = Vec::new();
    let mut number = 0usize;
    let io = |source| Error::Io {
        path: PathBuf::from(label),
        source,
    };
    loop {
        buf.clear();
        // A line is read to at most MAX_LINE_BYTES: a stream without line breaks (a binary
        // file, `tr '\0' A < /dev/zero`) is not held in memory whole.
        let n = <&mut dyn BufRead as std::io::Read>::take(&mut *input, MAX_LINE_BYTES + 1)
            .read_until(b'\n', &mut buf)
            .map_err(io)?;
        if n == 0 {
            return Ok(());
        }
        number += 1;
        if buf.len() as u64 > MAX_LINE_BYTES && buf.last() != Some(&b'\n') {
            // The rest of the line passed by, in bounded pieces.
            loop {
                buf.clear();
                let k = <&mut dyn BufRead as std::io::Read>::take(&mut *input, 64 * 1024)
                    .read_until(b'\n', &mut buf)
                    .map_err(io)?;
                if k == 0 || buf.last() == Some(&b'\n') {
                    break;
                }
            }
            let _ = writeln!(
                std::io::stderr(),
                "vpt: {label}:{number}: over {MAX_LINE_BYTES} bytes: not a candump line"
            );
            continue;
        }
        let text = String::from_utf8_lossy(&buf);
        let text = text.trim_end_matches(['\n', '\r']);
        if let Err(why) = decode_line(decoder, text, false, single_line, tally, out)? {
            let _ = writeln!(std::io::stderr(), "vpt: {label}:{number}: {why}");
        }
    }
}

fn encode(source: &FrameSource, count: u64, values: &[String]) -> Result<String> {
    let checksum = source.checksum.as_deref().map(checksum_arg).transpose()?;
    let mut spec = match (&source.dbc, &source.message, &source.frame) {
        (Some(dbc), Some(message), None) => {
            let spec = FrameSpec::from_dbc_file(dbc, message).map_err(usage)?;
            print_notes(dbc, &spec);
            spec
        }
        (Some(_), None, None) => {
            return Err(usage(
                "vpt can encode --dbc needs --message NAME (`vpt can dump FILE` lists them)",
            ))
        }
        (None, None, Some(frame)) => read_ron(frame)?,
        _ => return Err(usage("give --dbc FILE --message NAME, or --frame FILE.ron")),
    };
    if let Some(c) = checksum {
        spec.checksum = Some(c);
        spec.validate().map_err(usage)?;
    }
    let mut parsed = Vec::new();
    for v in values {
        let (name, value) = v
            .split_once('=')
            .ok_or_else(|| usage(format!("'{v}' is not SIGNAL=VALUE")))?;
        let signal = spec.signal(name).map_err(usage)?;
        let value = signal
            .parse_value(value)
            .map_err(|why| usage(format!("frame {}, signal {name}: {why}", spec.name)))?;
        parsed.push((name, value));
    }
    // An explicit counter value wins over --count: the counter is then a plain signal.
    if spec
        .counter
        .as_deref()
        .is_some_and(|c| parsed.iter().any(|(n, _)| *n == c))
    {
        spec.counter = None;
    }
    let frame = spec.encode(&parsed, count).map_err(usage)?;
    Ok(frame.to_string())
}

/// The rows of `vpt can dump` for one frame description.
fn dump_spec(spec: &FrameSpec, out: &mut dyn Write) -> std::io::Result<()> {
    let mut rows: Vec<[String; 11]> = vec![[
        "SIGNAL",
        "START",
        "LENGTH",
        "ORDER",
        "TYPE",
        "SCALE",
        "OFFSET",
        "RANGE",
        "UNIT",
        "START-VALUE",
        "VALUES",
    ]
    .map(String::from)];
    for s in &spec.signals {
        // A declared range as written; one the bits set at the signal's resolution.
        let range = match s.range {
            Some((lo, hi)) => format!("[{lo}, {hi}]"),
            None => {
                let (lo, hi) = s.bit_range();
                format!("bits [{}, {}]", s.format_number(lo), s.format_number(hi))
            }
        };
        let values: Vec<String> = s
            .choices
            .iter()
            .map(|(raw, name)| {
                if name.contains([' ', ',', '"']) || name.is_empty() {
                    format!("{raw}={name:?}")
                } else {
                    format!("{raw}={name}")
                }
            })
            .collect();
        rows.push([
            s.name.clone(),
            s.start_bit.to_string(),
            s.length.to_string(),
            match s.byte_order {
                crate::can::ByteOrder::LittleEndian => "little-endian",
                crate::can::ByteOrder::BigEndian => "big-endian",
            }
            .to_string(),
            if s.signed { "signed" } else { "unsigned" }.to_string(),
            s.scale.to_string(),
            s.offset.to_string(),
            range,
            if s.unit.is_empty() {
                "-".into()
            } else {
                s.unit.clone()
            },
            s.start.map_or_else(|| "-".into(), |v| s.format_number(v)),
            values.join(", "),
        ]);
    }
    let mut widths = [0usize; 11];
    for row in &rows {
        for (w, cell) in widths.iter_mut().zip(row) {
            *w = (*w).max(cell.chars().count());
        }
    }
    for row in &rows {
        let mut line = String::from("  ");
        for (k, (w, cell)) in widths.iter().zip(row).enumerate() {
            if k + 1 == row.len() {
                line.push_str(cell);
            } else {
                line.push_str(&format!("{cell:w$}  "));
            }
        }
        writeln!(out, "{}", line.trim_end())?;
    }
    let mut roles = Vec::new();
    if let Some(c) = &spec.counter {
        roles.push(format!("counter {c}"));
    }
    if let Some(c) = &spec.checksum {
        let kind = match c.kind {
            ChecksumKind::ToyotaSum => "Toyota sum",
            ChecksumKind::Xor => "XOR",
        };
        roles.push(format!("checksum {} ({kind})", c.signal));
    }
    for (name, v) in &spec.constants {
        let shown = spec
            .signals
            .iter()
            .find(|s| &s.name == name)
            .map_or_else(|| v.to_string(), |s| s.format_value(*v));
        roles.push(format!("constant {name} = {shown}"));
    }
    if !roles.is_empty() {
        writeln!(out, "  {}", roles.join("; "))?;
    }
    for note in &spec.notes {
        writeln!(out, "  note: {note}")?;
    }
    Ok(())
}

fn header(name: &str, id: u32, extended: bool) -> String {
    if extended {
        format!("{name}: id 0x{id:08X} (extended)")
    } else {
        format!("{name}: id 0x{id:03X} (standard)")
    }
}

fn dump(file: &Path, message: Option<&str>, out: &mut dyn Write) -> Result<()> {
    let io = Error::stdio;
    let is_ron = file
        .extension()
        .is_some_and(|e| e.eq_ignore_ascii_case("ron"));
    if is_ron {
        let spec = read_ron(file)?;
        if let Some(m) = message {
            if m != spec.name {
                return Err(usage(format!(
                    "{}: the frame is {}, not {m}",
                    file.display(),
                    spec.name
                )));
            }
        }
        writeln!(
            out,
            "{}, {} bytes",
            header(&spec.name, spec.id, spec.extended),
            spec.dlc
        )
        .map_err(io)?;
        return dump_spec(&spec, out).map_err(io);
    }
    let db = Database::from_file(file).map_err(usage)?;
    if let Some(m) = message {
        db.message(m)
            .map_err(|e| usage(crate::can::dbc::at_file(file, e)))?;
    }
    for (k, m) in db
        .messages
        .iter()
        .filter(|m| message.is_none_or(|n| n == m.name))
        .enumerate()
    {
        if k > 0 {
            writeln!(out).map_err(io)?;
        }
        match &m.spec {
            Ok(spec) => {
                writeln!(
                    out,
                    "{}, {} bytes, line {}",
                    header(&m.name, m.id, m.extended),
                    spec.dlc,
                    m.line
                )
                .map_err(io)?;
                dump_spec(spec, out).map_err(io)?;
            }
            Err(e) => writeln!(
                out,
                "{}: not usable: {}",
                header(&m.name, m.id, m.extended),
                crate::can::dbc::at_file(file, e.clone())
            )
            .map_err(io)?,
        }
    }
    Ok(())
}

/// Runs one `vpt can` command; `input` stands for stdin (frames for decode).
///
/// # Errors
/// A description that does not load, a value that does not fit, a signal left without a
/// value, a frame given as an argument that does not decode.
pub fn run(cmd: CanCommand, input: &mut dyn BufRead, out: &mut dyn Write) -> Result<ExitCode> {
    match cmd {
        CanCommand::Encode {
            source,
            count,
            values,
        } => {
            let frame = encode(&source, count, &values)?;
            writeln!(out, "{frame}").map_err(Error::stdio)?;
            Ok(ExitCode::SUCCESS)
        }
        CanCommand::Decode {
            source,
            single_line,
            log,
            frames,
        } => {
            let decoder = decoder(&source)?;
            let mut tally = Tally::default();
            for f in &frames {
                if let Err(why) =
                    decode_line(&decoder, f.trim(), true, single_line, &mut tally, out)?
                {
                    return Err(usage(why));
                }
            }
            for path in &log {
                // A log is a file, or a FIFO a capture writes into; `/dev/zero` read for ever.
                let stream = std::fs::metadata(path).map(|m| {
                    use std::os::unix::fs::FileTypeExt;
                    m.is_file() || m.file_type().is_fifo()
                });
                if stream.is_ok_and(|ok| !ok) {
                    return Err(usage(format!(
                        "--log {}: not a file or a FIFO (a device, a folder or a socket)",
                        path.display()
                    )));
                }
                let file = std::fs::File::open(path).map_err(|source| Error::Io {
                    path: path.clone(),
                    source,
                })?;
                let mut reader = std::io::BufReader::new(file);
                let label = path.display().to_string();
                decode_stream(&decoder, &mut reader, &label, single_line, &mut tally, out)?;
            }
            if frames.is_empty() && log.is_empty() {
                decode_stream(&decoder, input, "<stdin>", single_line, &mut tally, out)?;
            }
            if tally.failed > 0 {
                let _ = writeln!(
                    std::io::stderr(),
                    "vpt: {} frame(s) did not decode",
                    tally.failed
                );
            }
            Ok(if tally.failed > 0 || tally.wrong_checksum > 0 {
                ExitCode::from(1)
            } else {
                ExitCode::SUCCESS
            })
        }
        CanCommand::Dump { file, message } => {
            dump(&file, message.as_deref(), out)?;
            Ok(ExitCode::SUCCESS)
        }
    }
}
