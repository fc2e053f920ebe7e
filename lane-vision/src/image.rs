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

impl Rgb {
    /// Reads a JPEG or PNG file as 8-bit RGB.
    ///
    /// # Errors
    /// An unreadable or undecodable file.
    pub fn load(path: &std::path::Path) -> Result<Self, ImageFileError> {
        let img = ::image::open(path)
            .map_err(|e| ImageFileError {
                path: path.display().to_string(),
                message: e.to_string(),
            })?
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
