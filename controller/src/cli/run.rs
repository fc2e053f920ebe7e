//! `vpt run`: assemble the vehicle's loop from its configuration and run it.

use std::io::Write;
use std::path::Path;
use std::process::ExitCode;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::{Arc, OnceLock};

use crate::can::sink::{CanSink, CandumpLog, SocketCanSink};
use crate::run::{FolderSource, Loop, RulesetWatcher, VehicleConfig};
use crate::steering::SteeringStage;
use crate::{Error, Result};

static STOP: OnceLock<Arc<AtomicBool>> = OnceLock::new();

/// Runs the loop over a folder of frames.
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
    fast: bool,
    out: &mut dyn Write,
) -> Result<ExitCode> {
    let usage = |m: String| Error::Usage(m);
    let text = std::fs::read_to_string(config).map_err(|source| Error::Io {
        path: config.to_path_buf(),
        source,
    })?;
    let base = config.parent().unwrap_or(Path::new("."));
    let parts = VehicleConfig::from_ron(&text, config)
        .map_err(usage)?
        .assemble(base)
        .map_err(usage)?;
    let mut sink: Box<dyn CanSink> =
        match (can, log) {
            (Some(iface), None) => {
                Box::new(SocketCanSink::open(iface).map_err(|e| usage(e.to_string()))?)
            }
            (None, Some(path)) => Box::new(CandumpLog::create(path, log_iface).map_err(
                |source| Error::Io {
                    path: path.to_path_buf(),
                    source,
                },
            )?),
            _ => return Err(usage("give --can IFACE or --log FILE".into())),
        };
    let mut source: Box<dyn crate::run::FrameSource> = match (frames, device) {
        (Some(dir), None) => Box::new(FolderSource::new(dir, repeat).map_err(usage)?),
        (None, Some(dev)) => camera_source(dev, parts.pipeline.camera().size()).map_err(usage)?,
        _ => return Err(usage("give --frames DIR or --device /dev/videoN".into())),
    };
    let stop = STOP.get_or_init(|| {
        let flag = Arc::new(AtomicBool::new(false));
        let f = Arc::clone(&flag);
        // Without a handler (another one installed), Ctrl-C ends the process the usual way.
        let _ = ctrlc::set_handler(move || f.store(true, Ordering::Relaxed));
        flag
    });
    let watcher = parts
        .controller
        .ruleset_path()
        .map(|p| RulesetWatcher::start(p.to_path_buf(), std::time::Duration::from_millis(200)));
    let mut print = |m: &str| eprintln!("{m}");
    let limits = parts.config.steering;
    let mut lp = Loop {
        pipeline: parts.pipeline,
        controller: parts.controller,
        steering: SteeringStage::new(limits),
        limits,
        frame: parts.frame,
        command: parts.config.can.clone(),
        sink: sink.as_mut(),
        config: parts.config.loop_config,
        watcher,
        log: &mut print,
        pace: !fast,
    };
    let summary = lp.run(source.as_mut(), stop);
    out.write_all(summary.report().as_bytes())
        .map_err(Error::stdio)?;
    Ok(ExitCode::SUCCESS)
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
    let text = std::fs::read_to_string(camera).map_err(|source| Error::Io {
        path: camera.to_path_buf(),
        source,
    })?;
    let cam = lane_vision::Camera::from_ron(&text, &camera.display().to_string())
        .map_err(|e| Error::Usage(e.to_string()))?;
    std::fs::create_dir_all(dir).map_err(|source| Error::Io {
        path: dir.to_path_buf(),
        source,
    })?;
    let img = lane_vision::synthetic::draw_lines(&cam, &|_| {
        vec![offset_m, offset_m - 1.75, offset_m + 1.75]
    });
    for k in 0..count {
        let path = dir.join(format!("{k:05}.png"));
        img.save_png(&path)
            .map_err(|e| Error::Usage(e.to_string()))?;
    }
    writeln!(out, "wrote {count} frames to {}", dir.display()).map_err(Error::stdio)?;
    Ok(ExitCode::SUCCESS)
}

#[cfg(feature = "v4l2")]
fn camera_source(
    device: &Path,
    (w, h): (u32, u32),
) -> std::result::Result<Box<dyn crate::run::FrameSource>, String> {
    Ok(Box::new(crate::run::V4l2Source::open(device, w, h)?))
}

#[cfg(not(feature = "v4l2"))]
fn camera_source(
    device: &Path,
    _size: (u32, u32),
) -> std::result::Result<Box<dyn crate::run::FrameSource>, String> {
    Err(format!(
        "{}: this vpt was built without the v4l2 feature (cargo build --features v4l2)",
        device.display()
    ))
}
