//! A fixed rendering workload for instruction counts (`valgrind --tool=cachegrind
//! --cache-sim=no`), where wall time on a shared machine says little:
//! `RAYON_NUM_THREADS=1 cargo run --release -p park-sim --example render_count -- N [reference|read] SCENARIO.ron...`
//! renders N poses spread over each scenario's track through the shuttle camera (the poses of
//! `render_check`) with the fast renderer (or the per-pixel reference, or only the pixels the
//! shuttle pipeline's view reads, as the closed loop draws them) and prints a checksum of
//! the bytes, so that two versions of the code can be compared for work and for output. The
//! cost of N frames is the count of this run minus the count of the run with N = 0.

mod common;

use lane_vision::image::Rgb;

fn main() -> Result<(), String> {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let Some((frames, rest)) = args.split_first() else {
        return Err("usage: render_count N [reference|read] SCENARIO.ron...".into());
    };
    let frames: usize = frames.parse().map_err(|e| format!("N: {e}"))?;
    let (mode, scenarios) = match rest.split_first() {
        Some((r, s)) if r == "reference" || r == "read" => (r.as_str(), s),
        _ => ("fast", rest),
    };
    let camera = common::shuttle_camera()?;
    let read = if mode == "read" {
        common::shuttle_read_pixels(&camera)?
    } else {
        park_sim::DrawnPixels::default()
    };
    for path in scenarios {
        let (scenario, track, r) = common::load(path, &camera)?;
        let mut img = Rgb::default();
        // FNV-1a over every frame's bytes, 8 at a time (a small share of the count).
        let mut sum = 0xcbf2_9ce4_8422_2325_u64;
        for k in 0..frames {
            let pose = common::weaving_pose(&track, k, frames);
            match mode {
                "reference" => r.render_reference(pose, k as u64, &mut img),
                "read" => r.render_read(pose, k as u64, &mut img, &read),
                _ => r.render(pose, k as u64, &mut img),
            }
            let words = img.data.chunks_exact(8);
            let tail = words.remainder().iter().map(|&b| u64::from(b)).sum::<u64>();
            for w in words {
                let w = u64::from_le_bytes(w.try_into().unwrap_or([0; 8]));
                sum = (sum ^ w).wrapping_mul(0x0100_0000_01b3);
            }
            sum = (sum ^ tail).wrapping_mul(0x0100_0000_01b3);
        }
        println!("{}: {frames} frames, checksum {sum:016x}", scenario.name);
    }
    Ok(())
}
