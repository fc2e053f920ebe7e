//! The vehicle's camera: a V4L2 device (a USB webcam, or the kernel's `vivid` test driver in the
//! QEMU guest test) as `vpt run`'s frame source.
//!
//! Webcams offer some of MJPEG, YUYV (YUV 4:2:2) and packed RGB, each at a list of sizes that
//! rarely contains the camera description's own size (a 320x240 description, a webcam that offers
//! 640x480). [`choose_format`] picks a format and the smallest offered size of the description's
//! aspect ratio that is at least as large; each frame is then converted to RGB and scaled down to
//! the description's size, which keeps the geometry the camera was calibrated for. A size of
//! another aspect ratio is refused: scaling it would distort the bird's-eye view.
//!
//! Hand-written here because no crate does it for V4L2's buffers: the YUYV to RGB conversion
//! (ITU-R BT.601 limited range, which is what V4L2's YUYV defaults to) and the row-stride
//! handling. The device itself is the `linuxvideo` crate's (pure Rust, no libv4l), behind the
//! `v4l2` feature on Linux.

use lane_vision::image::Rgb;

/// A pixel layout of the camera's buffers that [`decode`] converts.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum PixelLayout {
    /// Motion JPEG: each buffer is one JPEG image.
    Mjpeg,
    /// YUV 4:2:2, `Y0 U Y1 V` per two pixels (BT.601, limited range).
    Yuyv,
    /// Packed `R G B` per pixel.
    Rgb24,
    /// Packed `B G R` per pixel.
    Bgr24,
}

impl PixelLayout {
    /// The layouts in the order they are preferred: the smallest transfers first.
    pub const PREFERRED: [PixelLayout; 4] = [Self::Mjpeg, Self::Yuyv, Self::Rgb24, Self::Bgr24];

    /// V4L2's four-character code.
    pub fn fourcc(self) -> [u8; 4] {
        match self {
            Self::Mjpeg => *b"MJPG",
            Self::Yuyv => *b"YUYV",
            Self::Rgb24 => *b"RGB3",
            Self::Bgr24 => *b"BGR3",
        }
    }

    /// The layout of a four-character code, when it is one of these.
    pub fn from_fourcc(code: [u8; 4]) -> Option<Self> {
        Self::PREFERRED.into_iter().find(|l| l.fourcc() == code)
    }
}

/// The sizes a device offers for a layout.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum OfferedSizes {
    /// A list of sizes, `(width, height)` pixels.
    Discrete(Vec<(u32, u32)>),
    /// Any size within `(min_width, min_height)..=(max_width, max_height)` pixels.
    Range {
        /// Smallest size, pixels.
        min: (u32, u32),
        /// Largest size, pixels.
        max: (u32, u32),
    },
}

/// What to ask the device for: a layout and a size, in pixels.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct CaptureFormat {
    /// The buffers' layout.
    pub layout: PixelLayout,
    /// Width, pixels.
    pub width: u32,
    /// Height, pixels.
    pub height: u32,
}

/// True when `(w, h)` has the aspect ratio of `(want_w, want_h)` to within 1%.
fn same_aspect((w, h): (u32, u32), (want_w, want_h): (u32, u32)) -> bool {
    let a = f64::from(w) * f64::from(want_h);
    let b = f64::from(h) * f64::from(want_w);
    (a - b).abs() <= 0.01 * b
}

/// Picks the layout (in [`PixelLayout::PREFERRED`] order among those offered) and the size to
/// capture a `want` = `(width, height)` image at: the size itself when offered, else the smallest
/// offered size of the same aspect ratio that is at least as large.
///
/// # Errors
/// No offered layout is convertible, or no offered size has the description's aspect ratio and
/// is large enough (the message lists what is offered).
pub fn choose_format(
    offered: &[(PixelLayout, OfferedSizes)],
    want: (u32, u32),
) -> Result<CaptureFormat, String> {
    if offered.is_empty() {
        return Err("the device offers none of the layouts MJPG, YUYV, RGB3, BGR3".into());
    }
    let mut seen = Vec::new();
    for layout in PixelLayout::PREFERRED {
        for (l, sizes) in offered.iter().filter(|(l, _)| *l == layout) {
            let pick = match sizes {
                OfferedSizes::Range { min, max } => {
                    (min.0 <= want.0 && want.0 <= max.0 && min.1 <= want.1 && want.1 <= max.1)
                        .then_some(want)
                }
                OfferedSizes::Discrete(list) => list
                    .iter()
                    .copied()
                    .filter(|&s| s.0 >= want.0 && s.1 >= want.1 && same_aspect(s, want))
                    .min_by_key(|s| u64::from(s.0) * u64::from(s.1)),
            };
            if let Some((width, height)) = pick {
                return Ok(CaptureFormat {
                    layout: *l,
                    width,
                    height,
                });
            }
            seen.push(format!(
                "{}: {}",
                String::from_utf8_lossy(&l.fourcc()),
                match sizes {
                    OfferedSizes::Range { min, max } =>
                        format!("{}x{} to {}x{}", min.0, min.1, max.0, max.1),
                    OfferedSizes::Discrete(list) => list
                        .iter()
                        .map(|s| format!("{}x{}", s.0, s.1))
                        .collect::<Vec<_>>()
                        .join(", "),
                }
            ));
        }
    }
    Err(format!(
        "the device offers no size of {}x{} or larger with its aspect ratio ({})",
        want.0,
        want.1,
        seen.join("; ")
    ))
}

/// Converts one buffer of `format` (rows `stride` bytes apart) to RGB at `want` = `(width,
/// height)` pixels, scaling down when the capture is larger.
///
/// # Errors
/// A buffer shorter than its format needs, a JPEG that does not decode, or one of another size.
pub fn decode(
    buf: &[u8],
    format: CaptureFormat,
    stride: usize,
    want: (u32, u32),
) -> Result<Rgb, String> {
    let (w, h) = (format.width as usize, format.height as usize);
    let rgb = match format.layout {
        PixelLayout::Mjpeg => {
            let img = image::load_from_memory_with_format(buf, image::ImageFormat::Jpeg)
                .map_err(|e| format!("camera frame: {e}"))?
                .to_rgb8();
            if (img.width(), img.height()) != (format.width, format.height) {
                return Err(format!(
                    "camera frame: a {}x{} JPEG where {w}x{h} was negotiated",
                    img.width(),
                    img.height()
                ));
            }
            img.into_raw()
        }
        layout => {
            let row_bytes = if layout == PixelLayout::Yuyv {
                2 * w
            } else {
                3 * w
            };
            let stride = stride.max(row_bytes);
            let need = stride * h.saturating_sub(1) + row_bytes;
            if h == 0 || buf.len() < need {
                return Err(format!(
                    "camera frame: {} bytes where a {w}x{h} {} frame needs {need}",
                    buf.len(),
                    String::from_utf8_lossy(&layout.fourcc())
                ));
            }
            let mut out = Vec::with_capacity(3 * w * h);
            for row in buf.chunks(stride).take(h) {
                let row = &row[..row_bytes];
                match layout {
                    PixelLayout::Yuyv => yuyv_row(row, &mut out),
                    PixelLayout::Rgb24 => out.extend_from_slice(row),
                    _ => row
                        .chunks_exact(3)
                        .for_each(|p| out.extend([p[2], p[1], p[0]])),
                }
            }
            out
        }
    };
    let frame = Rgb {
        width: w,
        height: h,
        data: rgb,
    };
    if (format.width, format.height) == want {
        return Ok(frame);
    }
    let img = image::RgbImage::from_raw(format.width, format.height, frame.data)
        .ok_or("camera frame: a buffer of the wrong length")?;
    let small =
        image::imageops::resize(&img, want.0, want.1, image::imageops::FilterType::Triangle);
    Ok(Rgb {
        width: want.0 as usize,
        height: want.1 as usize,
        data: small.into_raw(),
    })
}

/// BT.601 limited range YUV to RGB for one pixel.
fn yuv_to_rgb(y: u8, u: u8, v: u8) -> [u8; 3] {
    let c = 1.164_383 * (f32::from(y) - 16.0);
    let (d, e) = (f32::from(u) - 128.0, f32::from(v) - 128.0);
    let q = |x: f32| x.round().clamp(0.0, 255.0) as u8;
    [
        q(c + 1.596_027 * e),
        q(c - 0.391_762 * d - 0.812_968 * e),
        q(c + 2.017_232 * d),
    ]
}

/// One YUYV row (`Y0 U Y1 V` per two pixels) appended as RGB; an odd last pixel uses its pair's
/// chroma.
fn yuyv_row(row: &[u8], out: &mut Vec<u8>) {
    for quad in row.chunks_exact(4) {
        out.extend(yuv_to_rgb(quad[0], quad[1], quad[3]));
        out.extend(yuv_to_rgb(quad[2], quad[1], quad[3]));
    }
}

/// A V4L2 camera (a webcam at /dev/video0) as a frame source (feature `v4l2`, Linux).
#[cfg(all(feature = "v4l2", target_os = "linux"))]
pub struct V4l2Source {
    stream: linuxvideo::stream::ReadStream,
    format: CaptureFormat,
    stride: usize,
    want: (u32, u32),
}

#[cfg(all(feature = "v4l2", target_os = "linux"))]
impl V4l2Source {
    /// Opens `device` and negotiates frames for a `width x height` camera description (see the
    /// module's docs for how the format and size are chosen).
    ///
    /// # Errors
    /// A device that does not open, offers nothing convertible, or changes the format asked for.
    pub fn open(device: &std::path::Path, width: u32, height: u32) -> Result<Self, String> {
        use linuxvideo::format::{FrameSizes, PixFormat, PixelFormat};
        use linuxvideo::BufType;
        let at = |e: std::io::Error| format!("{}: {e}", device.display());
        let dev = linuxvideo::Device::open(device).map_err(at)?;
        // The crate asserts on what drivers report; a driver that breaks its rules is an error
        // of this camera, not a crash of the vehicle's process.
        let offered = std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| {
            let mut offered = Vec::new();
            for desc in dev.formats(BufType::VIDEO_CAPTURE) {
                let desc = desc.map_err(at)?;
                let code = desc.pixel_format();
                let Some(layout) = PixelLayout::PREFERRED
                    .into_iter()
                    .find(|l| PixelFormat::from_fourcc(l.fourcc()) == code)
                else {
                    continue;
                };
                let sizes = match dev.frame_sizes(code).map_err(at)? {
                    FrameSizes::Discrete(list) => OfferedSizes::Discrete(
                        list.iter().map(|s| (s.width(), s.height())).collect(),
                    ),
                    FrameSizes::Stepwise(s) | FrameSizes::Continuous(s) => OfferedSizes::Range {
                        min: (s.min_width(), s.min_height()),
                        max: (s.max_width(), s.max_height()),
                    },
                };
                offered.push((layout, sizes));
            }
            Ok::<_, String>(offered)
        }))
        .map_err(|_| {
            format!(
                "{}: the driver's format list is malformed",
                device.display()
            )
        })??;
        let want = (width, height);
        let format =
            choose_format(&offered, want).map_err(|e| format!("{}: {e}", device.display()))?;
        let capture = dev
            .video_capture(PixFormat::new(
                format.width,
                format.height,
                PixelFormat::from_fourcc(format.layout.fourcc()),
            ))
            .map_err(at)?;
        let got = capture.format();
        if (got.width(), got.height()) != (format.width, format.height)
            || got.pixel_format() != PixelFormat::from_fourcc(format.layout.fourcc())
        {
            return Err(format!(
                "{}: asked for {}x{} {}, the driver set {}x{} {}",
                device.display(),
                format.width,
                format.height,
                String::from_utf8_lossy(&format.layout.fourcc()),
                got.width(),
                got.height(),
                got.pixel_format()
            ));
        }
        let stride = got.bytes_per_line() as usize;
        let stream = capture.into_stream().map_err(at)?;
        Ok(Self {
            stream,
            format,
            stride,
            want,
        })
    }

    /// The negotiated layout and size.
    pub fn format(&self) -> CaptureFormat {
        self.format
    }
}

#[cfg(all(feature = "v4l2", target_os = "linux"))]
impl crate::run::FrameSource for V4l2Source {
    fn next_frame(&mut self) -> Option<Result<Rgb, String>> {
        let (format, stride, want) = (self.format, self.stride, self.want);
        let mut frame = None;
        if let Err(e) = self.stream.dequeue(|buf| {
            frame = Some(decode(&buf, format, stride, want));
            Ok(())
        }) {
            return Some(Err(format!("camera: {e}")));
        }
        Some(frame.unwrap_or_else(|| Err("camera: no buffer".into())))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn yuyv_primaries_convert_to_rgb() {
        // Limited-range white, black and the BT.601 red (Y 81, U 90, V 240).
        assert_eq!(yuv_to_rgb(235, 128, 128), [255, 255, 255]);
        assert_eq!(yuv_to_rgb(16, 128, 128), [0, 0, 0]);
        let [r, g, b] = yuv_to_rgb(81, 90, 240);
        assert!(r >= 253 && g <= 2 && b <= 2, "{r} {g} {b}");
    }

    #[test]
    fn a_webcam_without_the_size_gives_the_next_larger_of_its_aspect() {
        // vivid's webcam sizes: 320x240 is not among them.
        let sizes = OfferedSizes::Discrete(vec![
            (320, 180),
            (640, 360),
            (640, 480),
            (1280, 720),
            (1920, 1080),
        ]);
        let f = choose_format(&[(PixelLayout::Yuyv, sizes.clone())], (320, 240)).expect("size");
        assert_eq!((f.layout, f.width, f.height), (PixelLayout::Yuyv, 640, 480));
        let f = choose_format(&[(PixelLayout::Yuyv, sizes.clone())], (320, 180)).expect("size");
        assert_eq!((f.width, f.height), (320, 180));
        let e = choose_format(&[(PixelLayout::Yuyv, sizes)], (1640, 590)).expect_err("none");
        assert!(e.contains("YUYV: 320x180, 640x360"), "{e}");
        let any = OfferedSizes::Range {
            min: (16, 16),
            max: (4096, 2160),
        };
        let f = choose_format(
            &[(PixelLayout::Rgb24, any.clone()), (PixelLayout::Mjpeg, any)],
            (320, 240),
        )
        .expect("size");
        assert_eq!(f.layout, PixelLayout::Mjpeg, "MJPEG first");
    }

    #[test]
    fn frames_convert_with_their_stride_and_scale_down() {
        let format = CaptureFormat {
            layout: PixelLayout::Yuyv,
            width: 4,
            height: 2,
        };
        // Two rows of white-black pixel pairs, 12 bytes apart (4 of padding).
        let row = [235, 128, 16, 128, 235, 128, 16, 128, 9, 9, 9, 9];
        let buf: Vec<u8> = row.iter().chain(row.iter()).copied().collect();
        let rgb = decode(&buf, format, 12, (4, 2)).expect("frame");
        assert_eq!(&rgb.data[..6], &[255, 255, 255, 0, 0, 0]);
        assert_eq!(rgb.data.len(), 4 * 2 * 3);
        let half = decode(&buf, format, 12, (2, 1)).expect("scaled");
        assert_eq!((half.width, half.height, half.data.len()), (2, 1, 6));
        decode(&buf[..20], format, 12, (4, 2)).expect("the last row needs no padding");
        let e = decode(&buf[..19], format, 12, (4, 2)).expect_err("short");
        assert_eq!(e, "camera frame: 19 bytes where a 4x2 YUYV frame needs 20");
        let bgr = CaptureFormat {
            layout: PixelLayout::Bgr24,
            width: 1,
            height: 1,
        };
        assert_eq!(
            decode(&[1, 2, 3], bgr, 3, (1, 1)).expect("bgr").data,
            [3, 2, 1]
        );
        let jpeg = CaptureFormat {
            layout: PixelLayout::Mjpeg,
            width: 4,
            height: 2,
        };
        assert!(decode(b"not a jpeg", jpeg, 0, (4, 2)).is_err());
    }
}
