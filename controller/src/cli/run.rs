//! `vpt run`: assemble the vehicle's loop from its configuration and run it.

use std::io::Write;
use std::path::Path;
use std::process::ExitCode;
use std::sync::atomic::{AtomicBool, AtomicUsize, Ordering};
use std::sync::{Arc, OnceLock};

use crate::can::sink::{CanSink, CandumpLog, SocketCanSink};
use crate::run::{FolderSource, Loop, Pace, RulesetWatcher, VehicleConfig};
use crate::supervisor::Supervisor;
use crate::{Error, Result};

/// The stop flag and the number of the signal that set it, for the whole process: signal
/// handlers are process-wide, so they are installed once.
struct StopSignals {
    flag: Arc<AtomicBool>,
    signal: Arc<AtomicUsize>,
}

static STOP: OnceLock<StopSignals> = OnceLock::new();

/// The signals that end a run with the safe frame: Ctrl-C, systemd's stop, a closed terminal,
/// Ctrl-\.
const STOP_SIGNALS: [(i32, &str); 4] = [
    (signal_hook::consts::SIGINT, "SIGINT"),
    (signal_hook::consts::SIGTERM, "SIGTERM"),
    (signal_hook::consts::SIGHUP, "SIGHUP"),
    (signal_hook::consts::SIGQUIT, "SIGQUIT"),
];

fn stop_signals() -> std::io::Result<&'static StopSignals> {
    if let Some(s) = STOP.get() {
        return Ok(s);
    }
    let s = StopSignals {
        flag: Arc::new(AtomicBool::new(false)),
        signal: Arc::new(AtomicUsize::new(0)),
    };
    for (sig, _) in STOP_SIGNALS {
        // The number first, so that whoever sees the flag also sees which signal set it.
        signal_hook::flag::register_usize(sig, Arc::clone(&s.signal), sig as usize)?;
        signal_hook::flag::register(sig, Arc::clone(&s.flag))?;
    }
    Ok(STOP.get_or_init(|| s))
}

/// How `vpt run` paces a folder of frames.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum PaceArg {
    /// At the configured rate, time-triggered, as the camera would deliver them.
    Rate,
    /// As fast as they can be processed.
    None,
}

/// Runs the loop over a folder of frames or a camera.
///
/// Exit status: 0 when every frame reached the sink; 1 when the configuration does not load
/// or frames failed to send, encode or flush (the run still ends with the safe frame).
///
/// # Errors
/// A configuration that does not load, no sink, an unopenable sink.
#[allow(clippy::too_many_arguments)]
pub fn vehicle(
    config: &Path,
    frames: Option<&Path>,
    device: Option<&Path>,
    repeat: usize,
    can: Option<&str>,
    log: Option<&Path>,
    log_iface: &str,
    pace: PaceArg,
    record: Option<&Path>,
    out: &mut dyn Write,
) -> Result<ExitCode> {
    let usage = |m: String| Error::Usage(m);
    let text = ron_span::input::read_text(config).map_err(|source| Error::Io {
        path: config.to_path_buf(),
        source,
    })?;
    let base = config.parent().unwrap_or(Path::new("."));
    let parts = VehicleConfig::from_ron(&text, config)
        .map_err(usage)?
        .assemble(base)
        .map_err(usage)?;
    let at = |p: &Path| VehicleConfig::resolve(base, p);
    let camera_path = at(&parts.config.camera);
    if can.is_some() == log.is_some() {
        return Err(usage("give --can IFACE or --log FILE".into()));
    }
    if let Some(path) = log {
        // The log is opened (emptied) only once everything else is known good, and never onto
        // a file the run reads: `--log rulesets/park.ron`, a frame, the recording replayed.
        let mut inputs: Vec<(std::path::PathBuf, String)> = vec![
            (config.to_path_buf(), "the vehicle file".into()),
            (camera_path.clone(), "the camera file".into()),
            (
                at(&parts.config.can.frame),
                "the CAN frame description".into(),
            ),
        ];
        inputs.extend(
            parts
                .config
                .pipeline
                .as_ref()
                .map(|p| (at(p), "the pipeline file".into())),
        );
        inputs.extend(
            parts
                .controller
                .ruleset_path()
                .map(|p| (p.to_path_buf(), "the ruleset".into())),
        );
        if let Some(dir) = frames {
            let files = std::fs::read_dir(dir).into_iter().flatten().flatten();
            inputs.extend(
                files
                    .map(|e| e.path())
                    .filter(|p| p.is_file())
                    .map(|p| (p, "a file of the frames' folder".into())),
            );
        }
        let named: Vec<(&Path, &str)> = inputs
            .iter()
            .map(|(p, w)| (p.as_path(), w.as_str()))
            .collect();
        crate::outputs::refuse_inputs(path, "--log", &named).map_err(usage)?;
        if path.is_dir() {
            return Err(usage(format!(
                "--log {}: a folder, not a file",
                path.display()
            )));
        }
    }
    if let Some(dir) = record {
        crate::record::ensure_new_or_empty(dir, "a recording").map_err(usage)?;
    }
    let mut source: Box<dyn crate::run::FrameSource> = match (frames, device) {
        (Some(dir), None) => {
            crate::sidecar::check(
                dir,
                parts.pipeline.camera(),
                &camera_path.display().to_string(),
            )
            .map_err(usage)?;
            // Not played (a broken link, a FIFO, a folder named as a frame): said once, here.
            for f in crate::run::named_but_not_frames(dir) {
                let _ = writeln!(
                    std::io::stderr(),
                    "not a frame, not played: {} (not a regular file)",
                    f.display()
                );
            }
            Box::new(FolderSource::new(dir, repeat).map_err(usage)?)
        }
        (None, Some(dev)) => {
            let (source, what) =
                camera_source(dev, parts.pipeline.camera().size()).map_err(usage)?;
            // Which format and size the driver gave is the first thing to check on a new car.
            let _ = writeln!(out, "camera {}: {what}", dev.display());
            source
        }
        _ => return Err(usage("give --frames DIR or --device /dev/videoN".into())),
    };
    let mut sink: Box<dyn CanSink> = match (can, log) {
        (Some(iface), _) => Box::new(SocketCanSink::open(iface).map_err(|e| usage(e.to_string()))?),
        (None, Some(path)) => {
            Box::new(
                CandumpLog::create(path, log_iface).map_err(|source| Error::Io {
                    path: path.to_path_buf(),
                    source,
                })?,
            )
        }
        (None, None) => return Err(usage("give --can IFACE or --log FILE".into())),
    };
    let stop = stop_signals().map_err(|e| usage(format!("cannot install signal handlers: {e}")))?;
    let watcher = parts.controller.ruleset_path().map(|p| {
        RulesetWatcher::start_checked(
            p.to_path_buf(),
            std::time::Duration::from_millis(200),
            parts.controller.ruleset_check(),
        )
    });
    // The status line's reader may go away (a closed pipe): the loop goes on, counting what
    // could not be written, instead of dying on the first line.
    let mut log_failures = 0u64;
    let mut print = |m: &str| {
        if writeln!(std::io::stderr(), "{m}").is_err() {
            log_failures += 1;
        }
    };
    let limits = parts.config.steering;
    let hold = parts.config.loop_config.lost_hold_frames;
    let mut lp = Loop {
        pipeline: parts.pipeline,
        controller: parts.controller,
        supervisor: Supervisor::new(limits, hold),
        frame: parts.frame,
        command: parts.config.can.clone(),
        sink: sink.as_mut(),
        config: parts.config.loop_config,
        watcher,
        log: &mut print,
        pace: match pace {
            PaceArg::Rate => Pace::Rate,
            PaceArg::None => Pace::None,
        },
    };
    let (summary, recorded) = match record {
        Some(dir) => {
            let camera_ron =
                ron_span::input::read_text(&camera_path).map_err(|source| Error::Io {
                    path: camera_path.clone(),
                    source,
                })?;
            let mut rec = crate::record::Recording::start(source.as_mut(), dir, &camera_ron)
                .map_err(usage)?;
            let summary = lp.run(&mut rec, &stop.flag);
            (summary, Some(rec.finish().report(dir)))
        }
        None => (lp.run(source.as_mut(), &stop.flag), None),
    };
    drop(lp);
    let mut report = summary.report();
    if let Some(line) = recorded {
        report.push_str(&line);
        report.push('\n');
    }
    let signal = stop.signal.load(Ordering::Relaxed);
    if let Some((_, name)) = STOP_SIGNALS.iter().find(|(s, _)| *s as usize == signal) {
        report.push_str(&format!("stopped by {name}: the safe frame was sent\n"));
    }
    if log_failures > 0 {
        report.push_str(&format!("status lines not written: {log_failures}\n"));
    }
    // The summary goes to stdout; a closed stdout loses it but not the exit status.
    let _ = out.write_all(report.as_bytes()).and_then(|()| out.flush());
    if summary.all_sent() {
        Ok(ExitCode::SUCCESS)
    } else {
        let _ = writeln!(
            std::io::stderr(),
            "vpt: {} frames failed to send, {} could not be encoded{}",
            summary.can.failed,
            summary.encode_errors,
            if summary.flush_failed {
                ", and the sink did not flush"
            } else {
                ""
            }
        );
        Ok(ExitCode::from(1))
    }
}

/// Writes `count` frames of a straight line at `offset_m` drawn through `camera`.
///
/// # Errors
/// An unreadable camera or an unwritable folder.
pub fn synth(
    camera: &Path,
    dir: &Path,
    count: usize,
    offset_m: f64,
    out: &mut dyn Write,
) -> Result<ExitCode> {
    let text = ron_span::input::read_text(camera).map_err(|source| Error::Io {
        path: camera.to_path_buf(),
        source,
    })?;
    let cam = lane_vision::Camera::from_ron(&text, &camera.display().to_string())
        .map_err(|e| Error::Usage(e.to_string()))?;
    if count == 0 {
        return Err(Error::Usage("--count: at least one frame".into()));
    }
    // Beyond 100 m nothing of any camera's view is left; NaN drew blank frames.
    if !(offset_m.is_finite() && offset_m.abs() <= 100.0) {
        return Err(Error::Usage(format!(
            "--offset-m must lie in [-100, 100] m, got {offset_m}"
        )));
    }
    crate::record::ensure_new_or_empty(dir, "vpt synth").map_err(Error::Usage)?;
    std::fs::create_dir_all(dir).map_err(|source| Error::Io {
        path: dir.to_path_buf(),
        source,
    })?;
    let img = lane_vision::synthetic::draw_lines(&cam, &|_| {
        vec![offset_m, offset_m - 1.75, offset_m + 1.75]
    });
    crate::sidecar::write(dir, &text).map_err(Error::Usage)?;
    for k in 0..count {
        let path = dir.join(format!("{k:05}.png"));
        img.save_png(&path)
            .map_err(|e| Error::Usage(e.to_string()))?;
    }
    writeln!(out, "wrote {count} frames to {}", dir.display()).map_err(Error::stdio)?;
    Ok(ExitCode::SUCCESS)
}

#[cfg(all(feature = "v4l2", target_os = "linux"))]
fn camera_source(
    device: &Path,
    (w, h): (u32, u32),
) -> std::result::Result<(Box<dyn crate::run::FrameSource>, String), String> {
    let source = crate::camera::V4l2Source::open(device, w, h)?;
    let f = source.format();
    let mut what = format!(
        "{} {}x{}",
        String::from_utf8_lossy(&f.layout.fourcc()),
        f.width,
        f.height
    );
    if (f.width, f.height) != (w, h) {
        what.push_str(&format!(", scaled to {w}x{h}"));
    }
    Ok((Box::new(source), what))
}

#[cfg(not(all(feature = "v4l2", target_os = "linux")))]
fn camera_source(
    device: &Path,
    _size: (u32, u32),
) -> std::result::Result<(Box<dyn crate::run::FrameSource>, String), String> {
    Err(format!(
        "{}: this vpt was built without the v4l2 feature (it is Linux-only; cargo build --features v4l2)",
        device.display()
    ))
}
