//! After the first frame the pipeline allocates nothing: counted by a global allocator.
//! (The one place with `unsafe`: a counting allocator must implement `GlobalAlloc`.)

#![allow(unsafe_code)]

use std::alloc::{GlobalAlloc, Layout, System};
use std::cell::Cell;

use lane_vision::synthetic::draw_lines;
use lane_vision::{Camera, LanePipeline, PipelineConfig};

struct Counting;

thread_local! {
    static ALLOCATIONS: Cell<usize> = const { Cell::new(0) };
}

// SAFETY: forwards to the system allocator; only counts on the calling thread.
unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        ALLOCATIONS.with(|c| c.set(c.get() + 1));
        // SAFETY: same contract as the caller's.
        unsafe { System.alloc(layout) }
    }
    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        // SAFETY: same contract as the caller's.
        unsafe { System.dealloc(ptr, layout) }
    }
}

#[global_allocator]
static GLOBAL: Counting = Counting;

#[test]
fn frames_after_the_first_allocate_nothing() {
    let text = std::fs::read_to_string("cameras/park.ron").expect("camera");
    let cam = Camera::from_ron(&text, "park.ron").expect("camera");
    let line = draw_lines(&cam, &|y| vec![0.2 + 0.02 * y, -1.5, 2.0]);
    let black = lane_vision::image::Rgb::new(320, 240);
    let mut p = LanePipeline::new(cam, PipelineConfig::default()).expect("pipeline");
    p.process(&line).expect("frame");
    let before = ALLOCATIONS.with(Cell::get);
    let mut seen = 0;
    for k in 0..20 {
        let img = if k % 5 == 4 { &black } else { &line };
        let r = p.process(img).expect("frame");
        seen += u32::from(!r.measurement.lost);
    }
    let after = ALLOCATIONS.with(Cell::get);
    assert_eq!(after - before, 0, "frames allocated");
    assert!(seen >= 15, "the line was measured: {seen}");
}
