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
