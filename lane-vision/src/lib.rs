//! lane-vision: filled by the lane-vision issue.
