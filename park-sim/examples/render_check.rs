//! The fast renderer against the reference one on a scenario's track, through the shuttle
//! camera: `cargo run --release -p park-sim --example render_check -- FRAMES SCENARIO.ron...`
//! renders FRAMES poses spread over each track (weaving +-0.3 m and +-4 deg about the centre
//! line) with both, and prints the largest and mean per-pixel difference (grey levels, over
//! every channel) and each one's time per frame: wall, and CPU of all threads (from
//! `/proc/self/stat`, Linux; 0 elsewhere), which a loaded machine inflates less.

use std::time::Instant;

mod common;

use lane_vision::image::Rgb;

/// CPU seconds this process has used, all threads (user and system), or 0 where
/// `/proc/self/stat` is not there.
fn cpu_s() -> f64 {
    let Ok(stat) = std::fs::read_to_string("/proc/self/stat") else {
        return 0.0;
    };
    // Fields after the command's closing parenthesis: utime and stime are the 12th and 13th.
    let rest = stat.rsplit_once(')').map_or("", |(_, r)| r);
    let f: Vec<f64> = rest
        .split_whitespace()
        .skip(11)
        .take(2)
        .filter_map(|v| v.parse().ok())
        .collect();
    // Clock ticks of 10 ms (USER_HZ is 100 on Linux).
    f.iter().sum::<f64>() / 100.0
}

fn main() -> Result<(), String> {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let Some((frames, scenarios)) = args.split_first() else {
        return Err("usage: render_check FRAMES SCENARIO.ron...".into());
    };
    let frames: usize = frames.parse().map_err(|e| format!("FRAMES: {e}"))?;
    let camera = common::shuttle_camera()?;
    for path in scenarios {
        let (scenario, track, r) = common::load(path, &camera)?;
        let (mut fast, mut reference) = (Rgb::default(), Rgb::default());
        let (mut max, mut sum, mut count, mut differ) = (0u8, 0u64, 0u64, 0u64);
        let (mut t_fast, mut t_ref, mut c_fast, mut c_ref) = (0.0, 0.0, 0.0, 0.0);
        for k in 0..frames {
            let pose = common::weaving_pose(&track, k, frames);
            let (t, c) = (Instant::now(), cpu_s());
            r.render(pose, k as u64, &mut fast);
            t_fast += t.elapsed().as_secs_f64();
            c_fast += cpu_s() - c;
            let (t, c) = (Instant::now(), cpu_s());
            r.render_reference(pose, k as u64, &mut reference);
            t_ref += t.elapsed().as_secs_f64();
            c_ref += cpu_s() - c;
            for (a, b) in fast.data.iter().zip(&reference.data) {
                let d = a.abs_diff(*b);
                max = max.max(d);
                sum += u64::from(d);
                differ += u64::from(d > 0);
            }
            count += fast.data.len() as u64;
        }
        println!(
            "{}: {frames} frames, {count} channel values: max difference {max}, mean {:.6}, {differ} differ; fast {:.3} ms/frame wall ({:.3} CPU), reference {:.3} ms/frame wall ({:.3} CPU) ({} threads)",
            scenario.name,
            sum as f64 / count.max(1) as f64,
            1e3 * t_fast / frames.max(1) as f64,
            1e3 * c_fast / frames.max(1) as f64,
            1e3 * t_ref / frames.max(1) as f64,
            1e3 * c_ref / frames.max(1) as f64,
            rayon::current_num_threads()
        );
    }
    Ok(())
}
