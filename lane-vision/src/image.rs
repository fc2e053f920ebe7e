//! Plain 8-bit image buffers: interleaved RGB and single-channel grey, row-major.

/// An 8-bit RGB image, `3 x width x height` bytes, row-major.
#[derive(Debug, Clone, PartialEq, Eq, Default)]
pub struct Rgb {
    /// Width, pixels.
    pub width: usize,
    /// Height, pixels.
    pub height: usize,
    /// `R G B` per pixel.
    pub data: Vec<u8>,
}

/// An 8-bit single-channel image, `width x height` bytes, row-major.
#[derive(Debug, Clone, PartialEq, Eq, Default)]
pub struct Gray {
    /// Width, pixels.
    pub width: usize,
    /// Height, pixels.
    pub height: usize,
    /// One byte per pixel.
    pub data: Vec<u8>,
}

impl Rgb {
    /// A black image.
    #[must_use]
    pub fn new(width: usize, height: usize) -> Self {
        Self {
            width,
            height,
            data: vec![0; 3 * width * height],
        }
    }

    /// Makes the buffer `width x height`, reusing its allocation.
    pub fn resize(&mut self, width: usize, height: usize) {
        self.width = width;
        self.height = height;
        self.data.resize(3 * width * height, 0);
    }
}

impl Gray {
    /// A black image.
    #[must_use]
    pub fn new(width: usize, height: usize) -> Self {
        Self {
            width,
            height,
            data: vec![0; width * height],
        }
    }

    /// Makes the buffer `width x height`, reusing its allocation.
    pub fn resize(&mut self, width: usize, height: usize) {
        self.width = width;
        self.height = height;
        self.data.resize(width * height, 0);
    }

    /// The value at `(x, y)`.
    #[must_use]
    pub fn at(&self, x: usize, y: usize) -> u8 {
        self.data[y * self.width + x]
    }
}

/// Errors of reading and writing image files.
#[derive(Debug, thiserror::Error)]
#[error("{path}: {message}")]
pub struct ImageFileError {
    /// The file.
    pub path: String,
    /// The decoder's or encoder's reason.
    pub message: String,
}

/// Whether JPEG bytes end their last scan: an end-of-image marker (`FF D9`) after the last
/// start-of-scan marker (`FF DA`; a progressive JPEG has several). The decoder fills a file
/// cut short (a copy interrupted, a camera's partial write) with grey and reports nothing.
/// Neither marker can occur inside a scan's data (a data byte `FF` is followed by `00` there).
fn jpeg_is_whole(bytes: &[u8]) -> bool {
    let last_scan = bytes.windows(2).rposition(|w| w == [0xFF, 0xDA]);
    last_scan.is_some_and(|at| bytes[at..].windows(2).any(|w| w == [0xFF, 0xD9]))
}

impl Rgb {
    /// Reads a JPEG or PNG file as 8-bit RGB, its format told by its bytes, not its name.
    ///
    /// # Errors
    /// An unreadable or undecodable file, a JPEG cut short ([`jpeg_is_whole`]), an image
    /// over [`crate::camera::MAX_IMAGE_SIDE_PX`] pixels a side (refused before decoding), or a
    /// path that is not a regular file or holds over [`ron_span::input::MAX_IMAGE_BYTES`]
    /// (refused before reading: `/dev/zero`, a FIFO, a valid JPEG padded to 3 GB).
    pub fn load(path: &std::path::Path) -> Result<Self, ImageFileError> {
        let fail = |message: String| ImageFileError {
            path: path.display().to_string(),
            message,
        };
        let bytes = ron_span::input::read_bounded(path, ron_span::input::MAX_IMAGE_BYTES)
            .map_err(|e| fail(e.to_string()))?;
        let format = ::image::guess_format(&bytes).map_err(|e| fail(e.to_string()))?;
        if format == ::image::ImageFormat::Jpeg && !jpeg_is_whole(&bytes) {
            return Err(fail(
                "a JPEG cut short: no end-of-image marker after its last scan".into(),
            ));
        }
        // No camera's image is larger: a small file may declare a huge one (a 389 KB PNG of
        // 20000 x 20000 pixels took 1.5 GB to decode before its size was refused).
        let reader = ::image::ImageReader::with_format(std::io::Cursor::new(&bytes), format);
        let (w, h) = reader.into_dimensions().map_err(|e| fail(e.to_string()))?;
        let most = crate::camera::MAX_IMAGE_SIDE_PX;
        if w > most || h > most {
            return Err(fail(format!(
                "{w}x{h} pixels: no camera's image is over {most} pixels a side"
            )));
        }
        let img = ::image::load_from_memory_with_format(&bytes, format)
            .map_err(|e| fail(e.to_string()))?
            .to_rgb8();
        Ok(Self {
            width: img.width() as usize,
            height: img.height() as usize,
            data: img.into_raw(),
        })
    }

    /// Writes a PNG file.
    ///
    /// # Errors
    /// An unwritable file.
    pub fn save_png(&self, path: &std::path::Path) -> Result<(), ImageFileError> {
        save(
            path,
            &self.data,
            self.width,
            self.height,
            ::image::ExtendedColorType::Rgb8,
        )
    }
}

impl Gray {
    /// Writes a PNG file.
    ///
    /// # Errors
    /// An unwritable file.
    pub fn save_png(&self, path: &std::path::Path) -> Result<(), ImageFileError> {
        save(
            path,
            &self.data,
            self.width,
            self.height,
            ::image::ExtendedColorType::L8,
        )
    }
}

fn save(
    path: &std::path::Path,
    data: &[u8],
    width: usize,
    height: usize,
    color: ::image::ExtendedColorType,
) -> Result<(), ImageFileError> {
    ::image::save_buffer(path, data, width as u32, height as u32, color).map_err(|e| {
        ImageFileError {
            path: path.display().to_string(),
            message: e.to_string(),
        }
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A JPEG cut short is refused, by name; the whole file reads; a PNG named `.jpg` reads
    /// as the PNG it is.
    #[test]
    fn a_jpeg_cut_short_is_refused() {
        let dir = std::env::temp_dir().join(format!("vpt-jpeg-{}", std::process::id()));
        std::fs::create_dir_all(&dir).expect("dir");
        let whole = std::fs::read(concat!(
            env!("CARGO_MANIFEST_DIR"),
            "/../testdata/lanes/culane-seq/00000.jpg"
        ))
        .expect("a CULane frame");
        assert!(jpeg_is_whole(&whole));
        let cut = dir.join("cut.jpg");
        std::fs::write(&cut, &whole[..whole.len() / 2]).expect("writes");
        let e = Rgb::load(&cut).expect_err("cut short").to_string();
        assert!(e.contains("cut.jpg") && e.contains("cut short"), "{e}");
        let full = dir.join("full.jpg");
        std::fs::write(&full, &whole).expect("writes");
        let img = Rgb::load(&full).expect("whole");
        assert_eq!((img.width, img.height), (1640, 590));
        // `save_png` takes the format from the name: written as .png, then renamed.
        let png = dir.join("named.png");
        img.save_png(&png).expect("writes");
        let named = dir.join("named.jpg");
        std::fs::rename(&png, &named).expect("renames");
        assert!(Rgb::load(&named).expect("a PNG").data == img.data);
        // A device, and a whole JPEG padded to 200 MB: refused before reading.
        assert!(Rgb::load(std::path::Path::new("/dev/zero")).is_err());
        let padded = dir.join("padded.jpg");
        std::fs::copy(&full, &padded).expect("copies");
        std::fs::OpenOptions::new()
            .write(true)
            .open(&padded)
            .and_then(|f| f.set_len(200 << 20))
            .expect("pads");
        let e = Rgb::load(&padded).expect_err("padded").to_string();
        assert!(e.contains("209715200 bytes"), "{e}");
        // A PNG declaring 5000 x 10 pixels is refused from its header.
        let wide = dir.join("wide.png");
        Rgb::new(5000, 10).save_png(&wide).expect("writes");
        let e = Rgb::load(&wide).expect_err("too wide").to_string();
        assert!(e.contains("5000x10") && e.contains("4096"), "{e}");
        let _ = std::fs::remove_dir_all(&dir);
    }
}
