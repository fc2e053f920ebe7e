//! The vision latency of a scenario ([`crate::Scenario::vision_latency_s`]) as a delay line
//! in the simulated loop: what the camera takes now reaches the controller a whole number of
//! control periods later.

/// A fixed delay of `frames` pushes: [`DelayLine::push`] gives back what was pushed `frames`
/// pushes before. Before that many have been pushed, the first item stands in for the frames
/// from before the run began (the camera was already showing that scene).
#[derive(Debug, Clone)]
pub struct DelayLine<T> {
    frames: usize,
    ring: Vec<T>,
    next: usize,
}

impl<T: Clone> DelayLine<T> {
    /// A delay of `frames` control periods (0: no delay).
    #[must_use]
    pub fn new(frames: usize) -> Self {
        Self {
            frames,
            ring: Vec::new(),
            next: 0,
        }
    }

    /// The delay, in control periods.
    #[must_use]
    pub fn frames(&self) -> usize {
        self.frames
    }

    /// Takes the newest item and gives back the one `frames` pushes old.
    pub fn push(&mut self, item: T) -> T {
        if self.frames == 0 {
            return item;
        }
        if self.ring.is_empty() {
            self.ring = vec![item.clone(); self.frames];
        }
        let out = std::mem::replace(&mut self.ring[self.next], item);
        self.next = (self.next + 1) % self.frames;
        out
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_step_comes_out_exactly_n_pushes_later() {
        for n in 0..5 {
            let mut d = DelayLine::new(n);
            let out: Vec<f64> = (0..12)
                .map(|k| d.push(if k >= 3 { 1.0 } else { 0.0 }))
                .collect();
            let first = out.iter().position(|&v| v == 1.0);
            assert_eq!(first, Some(3 + n), "delay {n}: {out:?}");
            assert!(out[3 + n..].iter().all(|&v| v == 1.0), "{out:?}");
        }
    }

    #[test]
    fn the_first_item_stands_in_for_the_frames_before_the_run() {
        let mut d = DelayLine::new(3);
        let out: Vec<u32> = (10..16).map(|k| d.push(k)).collect();
        assert_eq!(out, [10, 10, 10, 10, 11, 12]);
    }
}
