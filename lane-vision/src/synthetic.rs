//! Frames drawn through the camera model: asphalt with painted lines at known positions, for
//! tests and examples (the park simulator has its own, richer renderer).

use crate::camera::Camera;
use crate::image::Rgb;

/// A frame of the camera's size: sky above the horizon, asphalt with a fixed texture below, and
/// 0.15 m wide white lines centred on `lines(y)` (metres, W frame x at distance y).
#[must_use]
pub fn draw_lines(camera: &Camera, lines: &dyn Fn(f64) -> Vec<f64>) -> Rgb {
    let (w, h) = camera.size();
    let (w, h) = (w as usize, h as usize);
    let mut img = Rgb::new(w, h);
    for v in 0..h {
        for u in 0..w {
            let k = 3 * (v * w + u);
            let px = match camera.pixel_to_ground(u as f64, v as f64) {
                None => [150, 180, 220],
                Some((x, y)) => {
                    let noise = ((u * 7919 + v * 104_729) % 23) as u8;
                    if lines(y).iter().any(|c| (x - c).abs() < 0.075) {
                        [225 + noise / 2, 225 + noise / 2, 220 + noise / 2]
                    } else {
                        [70 + noise, 70 + noise, 72 + noise]
                    }
                }
            };
            img.data[k..k + 3].copy_from_slice(&px);
        }
    }
    img
}
