//! The renderer draws what the scene says: paint where the lines are, gaps in a broken centre
//! line, darker frames at night and under trees, and refuses appearances out of range.

use lane_vision::image::Rgb;
use lane_vision::Camera;
use park_sim::render::{Appearance, Night, Shadows};
use park_sim::track::{Element, TrackConfig};
use park_sim::{Renderer, Track};

const CAMERA_AHEAD_M: f64 = 2.0;

fn camera() -> Camera {
    let file = concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../lane-vision/cameras/shuttle.ron"
    );
    Camera::from_ron(
        &std::fs::read_to_string(file).expect("camera"),
        "shuttle.ron",
    )
    .expect("camera")
}

fn straight() -> Track {
    Track::new(TrackConfig::open(
        "straight",
        vec![Element::Straight { length_m: 60.0 }],
    ))
    .expect("track")
}

/// The frame at 10 m along the straight, on the centre line.
fn frame(a: &Appearance) -> Rgb {
    let mut img = Rgb::default();
    Renderer::new(&camera(), CAMERA_AHEAD_M, &straight(), a)
        .expect("renderer")
        .render((10.0, 0.0, 0.0), 3, &mut img);
    img
}

/// Grey level (mean of R, G, B) where the ground point `x_right_m`, `ahead_m` (camera frame)
/// appears.
fn grey_at(img: &Rgb, x_right_m: f64, ahead_m: f64) -> f64 {
    let (u, v) = camera()
        .ground_to_pixel(x_right_m, ahead_m)
        .expect("visible");
    let k = 3 * (v.round() as usize * img.width + u.round() as usize);
    img.data[k..k + 3]
        .iter()
        .map(|&c| f64::from(c))
        .sum::<f64>()
        / 3.0
}

fn mean(img: &Rgb) -> f64 {
    img.data.iter().map(|&c| f64::from(c)).sum::<f64>() / img.data.len() as f64
}

#[test]
fn paint_is_where_the_lines_are() {
    let img = frame(&Appearance::default());
    assert!(grey_at(&img, 0.0, 2.0) > 200.0, "centre line");
    assert!(grey_at(&img, 0.0, 4.0) > 200.0, "centre line, farther");
    assert!(grey_at(&img, 0.8, 2.0) < 130.0, "asphalt");
    assert!(grey_at(&img, -1.75, 4.0) > 200.0, "left edge line");
}

#[test]
fn a_broken_centre_line_has_gaps() {
    // Dashes of 1 m every 2 m from the start: the camera is at 12 m, so ground 2.5 m ahead
    // (s = 14.5, in a dash) is paint and 3.5 m ahead (s = 15.5, in a gap) is asphalt.
    let img = frame(&Appearance {
        centre_dash_m: Some((1.0, 1.0)),
        ..Appearance::default()
    });
    assert!(grey_at(&img, 0.0, 2.5) > 200.0);
    assert!(grey_at(&img, 0.0, 3.5) < 130.0);
}

#[test]
fn worn_paint_loses_paint() {
    let worn = frame(&Appearance {
        wear: 0.6,
        ..Appearance::default()
    });
    let fresh = frame(&Appearance::default());
    let painted = |img: &Rgb| {
        (0..40)
            .filter(|i| grey_at(img, 0.0, 1.0 + 0.1 * f64::from(*i)) > 200.0)
            .count()
    };
    assert_eq!(painted(&fresh), 40);
    assert!(painted(&worn) < 30, "{}", painted(&worn));
}

#[test]
fn night_is_dark_outside_the_headlights_and_trees_shade_the_road() {
    let day = frame(&Appearance::default());
    let night = frame(&Appearance {
        night: Some(Night::default()),
        ..Appearance::default()
    });
    assert!(mean(&night) < mean(&day), "{} {}", mean(&night), mean(&day));
    // In the beam (straight ahead) the asphalt is lit; 3 m aside at 4 m ahead (37 deg off the
    // beam, outside the 32 deg cone) it is dark.
    assert!(grey_at(&night, 0.8, 2.0) > 2.0 * grey_at(&night, 3.0, 4.0));
    let shaded = frame(&Appearance {
        shadows: Some(Shadows {
            per_100m: 40.0,
            darkness: 0.6,
        }),
        ..Appearance::default()
    });
    assert!(mean(&shaded) < mean(&day));
}

#[test]
fn appearances_out_of_range_are_refused() {
    for a in [
        Appearance {
            wear: 1.5,
            ..Appearance::default()
        },
        Appearance {
            samples: 0,
            ..Appearance::default()
        },
        Appearance {
            centre_dash_m: Some((1.0, -1.0)),
            ..Appearance::default()
        },
    ] {
        let e = Renderer::new(&camera(), CAMERA_AHEAD_M, &straight(), &a).unwrap_err();
        assert!(e.starts_with("appearance:"), "{e}");
    }
}

/// Appearances that take every branch of the shading: day, tree shadows (dense, so that most
/// frames hold crowns and their edges), night, a broken worn yellow centre line, no noise, 1x1
/// and 3x3 supersampling.
fn appearances() -> Vec<Appearance> {
    let shadows = Some(Shadows {
        per_100m: 40.0,
        darkness: 0.6,
    });
    vec![
        Appearance::default(),
        Appearance {
            shadows,
            ..Appearance::default()
        },
        Appearance {
            night: Some(Night::default()),
            shadows,
            ..Appearance::default()
        },
        Appearance {
            centre_paint: park_sim::render::Paint::Yellow,
            centre_dash_m: Some((1.0, 1.5)),
            wear: 0.3,
            noise_sigma: 0.0,
            samples: 3,
            ..Appearance::default()
        },
        Appearance {
            samples: 1,
            seed: 7,
            ..Appearance::default()
        },
    ]
}

/// The 5 m turn's track (SET-V's).
fn turn5() -> Track {
    Track::load(std::path::Path::new(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/tracks/turn5.ron"
    )))
    .expect("track")
}

/// A rayon pool of `n` threads.
fn pool(n: usize) -> rayon::ThreadPool {
    rayon::ThreadPoolBuilder::new()
        .num_threads(n)
        .build()
        .expect("pool")
}

/// Poses on the 5 m turn's track: on the straight, in the turn, off the centre line, turned
/// away from the road and beyond the track's end.
fn poses(track: &Track) -> Vec<(f64, f64, f64)> {
    let mut p: Vec<_> = [2.0, 18.0, 24.0, 30.0, 40.0]
        .iter()
        .map(|&s| track.pose_at(s))
        .collect();
    let (x, y, h) = track.pose_at(26.0);
    p.push((x + 0.6, y - 0.4, h + 0.3));
    p.push((x, y, h + 1.6));
    p.push((80.0, 80.0, 0.5));
    p
}

#[test]
fn the_fast_renderer_draws_the_reference_bytes() {
    let track = turn5();
    let (mut fast, mut reference) = (Rgb::default(), Rgb::default());
    for (i, a) in appearances().iter().enumerate() {
        let r = Renderer::new(&camera(), CAMERA_AHEAD_M, &track, a).expect("renderer");
        for (j, &pose) in poses(&track).iter().enumerate() {
            r.render(pose, j as u64, &mut fast);
            r.render_reference(pose, j as u64, &mut reference);
            assert_eq!(fast.width, reference.width);
            let differ = fast
                .data
                .iter()
                .zip(&reference.data)
                .filter(|(a, b)| a != b)
                .count();
            assert_eq!(differ, 0, "appearance {i}, pose {j}: {differ} bytes differ");
        }
    }
}

#[test]
fn a_frame_does_not_depend_on_the_number_of_threads() {
    let track = turn5();
    let (one, two) = (pool(1), pool(2));
    for a in &appearances()[1..3] {
        let r = Renderer::new(&camera(), CAMERA_AHEAD_M, &track, a).expect("renderer");
        for (j, &pose) in poses(&track).iter().enumerate() {
            let (mut a1, mut a2) = (Rgb::default(), Rgb::default());
            one.install(|| r.render(pose, j as u64, &mut a1));
            two.install(|| r.render(pose, j as u64, &mut a2));
            assert!(a1.data == a2.data, "pose {j}");
            assert!(a1.data.iter().any(|&c| c > 0));
        }
    }
}

#[test]
fn far_from_the_origin_the_fast_renderer_still_draws_the_reference_bytes() {
    // The fast texture look-up floors by rounding within 2^22 texels (about 104.9 km) of the
    // origin and takes the reference code beyond: a straight from 104.8 km east crosses that
    // limit in the camera's view, one at 300 km lies wholly beyond it.
    for (x_m, y_m) in [(104_840.0, 0.0), (300_000.0, -200_000.0)] {
        let mut config = TrackConfig::open("far", vec![Element::Straight { length_m: 60.0 }]);
        config.start.x_m = x_m;
        config.start.y_m = y_m;
        let track = Track::new(config).expect("track");
        for a in &appearances()[..3] {
            let r = Renderer::new(&camera(), CAMERA_AHEAD_M, &track, a).expect("renderer");
            let (mut fast, mut reference) = (Rgb::default(), Rgb::default());
            for (j, s) in [2.0, 10.0, 30.0].into_iter().enumerate() {
                let pose = track.pose_at(s);
                r.render(pose, j as u64, &mut fast);
                r.render_reference(pose, j as u64, &mut reference);
                assert!(fast.data == reference.data, "start ({x_m}, {y_m}), s {s}");
            }
        }
    }
}

#[test]
fn a_frame_drawn_for_its_read_pixels_has_the_whole_frames_bytes_there_and_black_elsewhere() {
    let track = turn5();
    let (one, two) = (pool(1), pool(2));
    let cam = camera();
    let (w, h) = cam.size();
    let n = (w * h) as usize;
    // Every third pixel, whole rows and single pixels mixed: no pattern the rows' blocks or
    // the noise chain could line up with.
    let read: Vec<bool> = (0..n).map(|k| (k * 7 + k / 320) % 3 == 0).collect();
    let drawn = park_sim::DrawnPixels::new(&read, w as usize, h as usize);
    assert_eq!(drawn.count(), read.iter().filter(|&&r| r).count());
    // Flags of another length than the frame's set every pixel.
    assert_eq!(
        park_sim::DrawnPixels::new(&read[1..], w as usize, h as usize).count(),
        n
    );
    // No frame is larger than 4096 pixels a side: a list for one is empty (and draws whole).
    assert_eq!(park_sim::DrawnPixels::new(&[], 5000, 10).count(), 0);
    assert_eq!(
        park_sim::DrawnPixels::new(&[], usize::MAX, usize::MAX).count(),
        0
    );
    // Made for another frame's size: the whole frame.
    let other = park_sim::DrawnPixels::new(&read[1..], w as usize, h as usize - 1);
    for (i, a) in appearances().iter().enumerate() {
        let r = Renderer::new(&cam, CAMERA_AHEAD_M, &track, a).expect("renderer");
        for (j, &pose) in poses(&track).iter().enumerate().take(4) {
            let mut whole = Rgb::default();
            r.render(pose, j as u64, &mut whole);
            for pool in [&one, &two] {
                let mut part = Rgb::default();
                pool.install(|| r.render_read(pose, j as u64, &mut part, &drawn));
                assert_eq!((part.width, part.height), (whole.width, whole.height));
                for (k, &drawn) in read.iter().enumerate() {
                    let (p, w) = (&part.data[3 * k..3 * k + 3], &whole.data[3 * k..3 * k + 3]);
                    if drawn {
                        assert_eq!(p, w, "appearance {i}, pose {j}, pixel {k}");
                    } else {
                        assert_eq!(p, [0, 0, 0], "appearance {i}, pose {j}, pixel {k}");
                    }
                }
            }
            let mut all = Rgb::default();
            r.render_read(pose, j as u64, &mut all, &other);
            assert!(all.data == whole.data, "appearance {i}, pose {j}");
        }
    }
}

/// Runs `f` on its own thread and fails if it has not returned within `secs` seconds: a hang
/// is a failure here, not a stuck test run.
fn within_seconds<F: FnOnce() + Send + 'static>(what: &str, secs: u64, f: F) {
    let (done, finished) = std::sync::mpsc::channel();
    let worker = std::thread::spawn(move || {
        f();
        let _ = done.send(());
    });
    match finished.recv_timeout(std::time::Duration::from_secs(secs)) {
        Ok(()) => worker.join().expect("test thread"),
        Err(std::sync::mpsc::RecvTimeoutError::Disconnected) => {
            // The thread panicked: its panic is the failure.
            if let Err(panic) = worker.join() {
                std::panic::resume_unwind(panic);
            }
        }
        Err(std::sync::mpsc::RecvTimeoutError::Timeout) => panic!("{what}: hung"),
    }
}

/// Runs `f` on `pool` (of two threads) while the pool's other thread is held busy, so that
/// nothing `f` spawns can start before `f` yields to the pool.
fn with_the_other_thread_busy<R: Send>(
    pool: &rayon::ThreadPool,
    f: impl FnOnce() -> R + Send,
) -> R {
    let (started, is_started) = std::sync::mpsc::channel();
    let (release, released) = std::sync::mpsc::channel::<()>();
    pool.install(move || {
        let me = rayon::current_thread_index();
        rayon::spawn(move || {
            // Held only on the other thread (one spawned task could come back to this one
            // while it waits in `f`'s joins: it then returns at once).
            if rayon::current_thread_index() != me {
                let _ = started.send(());
                let _ = released.recv_timeout(std::time::Duration::from_secs(20));
            }
        });
        is_started
            .recv_timeout(std::time::Duration::from_secs(20))
            .expect("the other pool thread took the task");
        let r = f();
        let _ = release.send(());
        r
    })
}

#[test]
fn noise_drawn_ahead_gives_the_frames_drawn_alone_their_bytes() {
    within_seconds("noise drawn ahead", 120, || {
        let track = turn5();
        let (one, two) = (pool(1), pool(2));
        let cam = camera();
        let (w, h) = (cam.size().0 as usize, cam.size().1 as usize);
        let read: Vec<bool> = (0..w * h).map(|k| (k * 7 + k / 320) % 3 == 0).collect();
        let drawn = park_sim::DrawnPixels::new(&read, w, h);
        let other = park_sim::DrawnPixels::new(&read.iter().map(|r| !r).collect::<Vec<_>>(), w, h);
        let pause = || std::thread::sleep(std::time::Duration::from_millis(30));
        let jobs = park_sim::render::AHEAD_FRAMES as u64;
        // Day with shadows and night (noisier): the noise is what is drawn ahead.
        for a in &appearances()[1..3] {
            let r = Renderer::new(&cam, CAMERA_AHEAD_M, &track, a).expect("renderer");
            let poses = poses(&track);
            // More frames than one job draws, so that the next job is started and taken too.
            let frames = 2 * jobs + 1;
            let alone: Vec<Rgb> = (0..frames)
                .map(|f| {
                    let mut img = Rgb::default();
                    let pose = poses[f as usize % 3];
                    two.install(|| r.render_read(pose, 10 + f, &mut img, &drawn));
                    img
                })
                .collect();
            // On two threads the job waits in the renderer until its last frame takes it;
            // the pool's task has drawn it (`wait`), or draws it meanwhile, or (the other
            // thread held busy) has not started, so the frame draws it. On the only thread
            // of its pool nothing is started (the frame could not have its noise sooner).
            for (threads, wait, busy) in [
                (1, false, false),
                (2, false, false),
                (2, true, false),
                (2, false, true),
            ] {
                let pool = if threads == 1 { &one } else { &two };
                let run = || {
                    let mut img = Rgb::default();
                    r.draw_noise_ahead(10, &drawn);
                    for (f, alone) in (0..frames).zip(&alone) {
                        let ahead = r.noise_ahead_frames();
                        if threads == 1 {
                            assert_eq!(ahead, None, "one thread, frame {f}");
                        } else {
                            let start = 10 + f / jobs * jobs;
                            assert_eq!(ahead, Some(start..start + jobs), "frame {f}");
                        }
                        if wait {
                            pause();
                        }
                        r.render_read(poses[f as usize % 3], 10 + f, &mut img, &drawn);
                        assert!(
                            img.data == alone.data,
                            "{threads} threads, wait {wait}, busy {busy}, frame {f}"
                        );
                        // A job's last frame takes it out of the renderer.
                        let last = (f + 1) % jobs == 0;
                        assert_eq!(r.noise_ahead_frames().is_none(), threads == 1 || last);
                        // As the closed loop does.
                        r.draw_noise_ahead(11 + f, &drawn);
                    }
                };
                if busy {
                    with_the_other_thread_busy(pool, run);
                } else {
                    pool.install(run);
                }
            }
            // Started for other frames, another list or a clone of the list.
            for (start, list, what) in [
                (11, &drawn, "the next frame"),
                (10 - jobs, &drawn, "frames before"),
                (10, &other, "other pixels"),
                (10, &drawn.clone(), "a clone of the list"),
            ] {
                let mut img = Rgb::default();
                two.install(|| {
                    r.draw_noise_ahead(start, list);
                    pause();
                    r.render_read(poses[0], 10, &mut img, &drawn);
                });
                assert!(img.data == alone[0].data, "{what}");
            }
            // Not covering frame 10, the job is dropped; covering it, kept for frame 11.
            assert_eq!(
                r.noise_ahead_frames(),
                Some(10..10 + jobs),
                "the clone's job"
            );
            // A list made for another frame size starts nothing (and a job waiting is kept).
            let small = park_sim::DrawnPixels::new(&read[..w * (h - 1)], w, h - 1);
            r.draw_noise_ahead(40, &small);
            assert_eq!(r.noise_ahead_frames(), Some(10..10 + jobs), "another size");
            // Frame numbers wrap: a job started two frames before the last number covers
            // the last and frame 0.
            let last = u64::MAX - 1;
            let fresh = Renderer::new(&cam, CAMERA_AHEAD_M, &track, a).expect("renderer");
            two.install(|| {
                r.draw_noise_ahead(last, &drawn);
                assert_eq!(r.noise_ahead_frames(), Some(last..last.wrapping_add(jobs)));
                pause();
                for (k, frame) in [last, u64::MAX, 0].into_iter().enumerate() {
                    let (mut ahead, mut alone) = (Rgb::default(), Rgb::default());
                    r.render_read(poses[k], frame, &mut ahead, &drawn);
                    fresh.render_read(poses[k], frame, &mut alone, &drawn);
                    assert!(ahead.data == alone.data, "frame {frame}");
                }
            });
            assert_eq!(r.noise_ahead_frames(), None, "taken by its last frame");
        }
    });
}

#[test]
fn a_renderer_shared_by_two_threads_does_not_hang() {
    // One thread draws frame 10 again and again while another keeps starting frame 10's
    // noise and replacing it with other frames', on a pool whose tasks cannot start: each job
    // is claimed by a frame or given up. A frame that claimed a job after another thread had
    // given it up (the job marked as taken, its task skipping it) waited on it for ever.
    within_seconds("a shared renderer", 120, || {
        let track = turn5();
        let cam = camera();
        let (w, h) = (cam.size().0 as usize, cam.size().1 as usize);
        let read: Vec<bool> = (0..w * h).map(|k| k % 97 == 0).collect();
        let drawn = park_sim::DrawnPixels::new(&read, w, h);
        let r =
            Renderer::new(&cam, CAMERA_AHEAD_M, &track, &Appearance::default()).expect("renderer");
        let pose = track.pose_at(12.0);
        let mut alone = Rgb::default();
        r.render_read(pose, 10, &mut alone, &drawn);
        let (starter, renderer_pool) = (pool(2), pool(2));
        let stop = std::sync::atomic::AtomicBool::new(false);
        std::thread::scope(|s| {
            s.spawn(|| {
                while !stop.load(std::sync::atomic::Ordering::Relaxed) {
                    with_the_other_thread_busy(&starter, || {
                        for k in 0..64u64 {
                            r.draw_noise_ahead(10, &drawn);
                            r.draw_noise_ahead(1000 + k % 2 * 10, &drawn);
                        }
                    });
                }
            });
            let mut img = Rgb::default();
            for i in 0..3000 {
                renderer_pool.install(|| r.render_read(pose, 10, &mut img, &drawn));
                assert!(img.data == alone.data, "frame {i}");
            }
            stop.store(true, std::sync::atomic::Ordering::Relaxed);
        });
    });
}
