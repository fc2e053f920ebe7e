//! `vpt can encode | decode`: frames by hand, for checking a vehicle's description.

use std::io::Write;
use std::process::ExitCode;

use super::{CanCommand, FrameSource};
use crate::can::{CanFrame, ChecksumKind, ChecksumSpec, FrameSpec};
use crate::{Error, Result};

fn spec(source: &FrameSource) -> Result<FrameSpec> {
    let usage = |m: String| Error::Usage(m);
    let mut spec = match (&source.dbc, &source.message, &source.frame) {
        (Some(dbc), Some(message), None) => {
            let spec = FrameSpec::from_dbc_file(dbc, message).map_err(|e| usage(e.to_string()))?;
            for note in &spec.notes {
                let _ = writeln!(std::io::stderr(), "note: {}: {note}", dbc.display());
            }
            spec
        }
        (None, _, Some(frame)) => {
            let text = std::fs::read_to_string(frame).map_err(|source| Error::Io {
                path: frame.clone(),
                source,
            })?;
            FrameSpec::from_ron(&text).map_err(|e| usage(format!("{}: {e}", frame.display())))?
        }
        _ => {
            return Err(usage(
                "give --dbc FILE --message NAME, or --frame FILE.ron".into(),
            ))
        }
    };
    if let Some(c) = &source.checksum {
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
        spec.checksum = Some(ChecksumSpec {
            signal: signal.to_string(),
            kind,
        });
        spec.validate().map_err(|e| usage(e.to_string()))?;
    }
    Ok(spec)
}

/// Runs one `vpt can` command.
///
/// # Errors
/// A description that does not load, a value that does not fit, a frame that does not parse.
pub fn run(cmd: CanCommand, out: &mut dyn Write) -> Result<ExitCode> {
    let usage = |m: String| Error::Usage(m);
    match cmd {
        CanCommand::Encode {
            source,
            count,
            values,
        } => {
            let spec = spec(&source)?;
            let mut parsed = Vec::new();
            for v in &values {
                let (name, value) = v
                    .split_once('=')
                    .ok_or_else(|| usage(format!("'{v}' is not SIGNAL=VALUE")))?;
                let value: f64 = value
                    .parse()
                    .map_err(|_| usage(format!("'{value}' is not a number for {name}")))?;
                parsed.push((name, value));
            }
            let counter_given = spec
                .counter
                .as_deref()
                .is_some_and(|c| parsed.iter().any(|(n, _)| *n == c));
            let mut frame = spec
                .encode(&parsed, count)
                .map_err(|e| usage(e.to_string()))?;
            if counter_given {
                // An explicit counter value wins over --count: encode again without the counter.
                let mut plain = spec.clone();
                plain.counter = None;
                frame = plain.encode(&parsed, 0).map_err(|e| usage(e.to_string()))?;
            }
            writeln!(out, "{frame}").map_err(Error::stdio)?;
            Ok(ExitCode::SUCCESS)
        }
        CanCommand::Decode { source, data } => {
            let spec = spec(&source)?;
            let frame: CanFrame = data
                .parse()
                .map_err(|e: crate::can::CanError| usage(e.to_string()))?;
            let decoded = spec.decode(&frame).map_err(|e| usage(e.to_string()))?;
            for (name, value) in &decoded.values {
                writeln!(out, "{name}={value}").map_err(Error::stdio)?;
            }
            match decoded.checksum_ok {
                Some(true) => writeln!(out, "checksum ok").map_err(Error::stdio)?,
                Some(false) => {
                    writeln!(out, "checksum WRONG").map_err(Error::stdio)?;
                    return Ok(ExitCode::from(1));
                }
                None => {}
            }
            Ok(ExitCode::SUCCESS)
        }
    }
}
