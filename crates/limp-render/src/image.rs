//! The RGB8 image every figure is drawn on, its PNG output, captions and grids of images.

use std::path::Path;

use crate::error::RenderError;
use crate::font::text_size;

/// An RGB8 image, row-major, top row first: pixel (`x`, `y`) is `pixels[y * width + x]`.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Image {
    /// Width in pixels.
    pub width: u32,
    /// Height in pixels.
    pub height: u32,
    /// `width × height` pixels, row-major, top row first.
    pub pixels: Vec<[u8; 3]>,
}

impl Image {
    /// A `width × height` image filled with `background`. A zero side gives an empty image
    /// (which [`Image::encode_png`] refuses).
    pub fn new(width: u32, height: u32, background: [u8; 3]) -> Self {
        Image { width, height, pixels: vec![background; width as usize * height as usize] }
    }

    /// The colour of pixel (`x`, `y`).
    ///
    /// # Panics
    /// When (`x`, `y`) is outside the image.
    pub fn pixel(&self, x: u32, y: u32) -> [u8; 3] {
        assert!(
            x < self.width && y < self.height,
            "pixel ({x}, {y}) is outside the {} x {} image",
            self.width,
            self.height
        );
        self.pixels[y as usize * self.width as usize + x as usize]
    }

    /// Sets pixel (`x`, `y`) to `color`.
    ///
    /// # Panics
    /// When (`x`, `y`) is outside the image.
    pub fn set_pixel(&mut self, x: u32, y: u32, color: [u8; 3]) {
        assert!(
            x < self.width && y < self.height,
            "pixel ({x}, {y}) is outside the {} x {} image",
            self.width,
            self.height
        );
        self.pixels[y as usize * self.width as usize + x as usize] = color;
    }

    /// Sets pixel (`x`, `y`) when it lies inside the image; does nothing otherwise.
    pub(crate) fn put_clipped(&mut self, x: i64, y: i64, color: [u8; 3]) {
        if x >= 0 && y >= 0 && x < i64::from(self.width) && y < i64::from(self.height) {
            self.pixels[y as usize * self.width as usize + x as usize] = color;
        }
    }

    /// Mixes `color` into pixel (`x`, `y`) with weight `coverage` in `[0, 1]`, when the pixel
    /// lies inside the image.
    pub(crate) fn blend_clipped(&mut self, x: i64, y: i64, color: [u8; 3], coverage: f64) {
        if x < 0 || y < 0 || x >= i64::from(self.width) || y >= i64::from(self.height) {
            return;
        }
        let coverage = coverage.clamp(0.0, 1.0);
        let pixel = &mut self.pixels[y as usize * self.width as usize + x as usize];
        for channel in 0..3 {
            let mixed =
                f64::from(pixel[channel]) * (1.0 - coverage) + f64::from(color[channel]) * coverage;
            pixel[channel] = mixed.round() as u8;
        }
    }

    /// Fills the rectangle of `width × height` pixels with top-left corner (`x`, `y`),
    /// clipped to the image.
    pub(crate) fn fill_rect(&mut self, x: i64, y: i64, width: u32, height: u32, color: [u8; 3]) {
        for row in y..y + i64::from(height) {
            for column in x..x + i64::from(width) {
                self.put_clipped(column, row, color);
            }
        }
    }

    /// Copies `source` into this image with its top-left corner at (`x`, `y`), clipped.
    pub(crate) fn blit(&mut self, source: &Image, x: i64, y: i64) {
        for row in 0..source.height {
            for column in 0..source.width {
                let color = source.pixels[row as usize * source.width as usize + column as usize];
                self.put_clipped(x + i64::from(column), y + i64::from(row), color);
            }
        }
    }

    /// The image as an 8-bit RGB PNG file, in memory. Deterministic: the same image always
    /// gives the same bytes.
    ///
    /// # Errors
    /// [`RenderError::EmptyImage`] when a side is zero (PNG has no empty images);
    /// [`RenderError::Png`] when the encoder fails.
    pub fn encode_png(&self) -> Result<Vec<u8>, RenderError> {
        if self.width == 0 || self.height == 0 {
            return Err(RenderError::EmptyImage { width: self.width, height: self.height });
        }
        assert_eq!(
            self.pixels.len(),
            self.width as usize * self.height as usize,
            "an Image's pixels must number width x height"
        );
        let mut bytes = Vec::new();
        {
            let mut encoder = png::Encoder::new(&mut bytes, self.width, self.height);
            encoder.set_color(png::ColorType::Rgb);
            encoder.set_depth(png::BitDepth::Eight);
            let mut writer = encoder.write_header()?;
            writer.write_image_data(self.pixels.as_flattened())?;
            writer.finish()?;
        }
        Ok(bytes)
    }

    /// Writes the image as a PNG file at `path`, all or nothing: through a temporary file
    /// beside it, synced and renamed over `path`, so a failed write leaves an existing file as
    /// it was and no temporary file behind.
    ///
    /// # Errors
    /// Those of [`Image::encode_png`], and [`RenderError::Io`] naming `path` when the file
    /// cannot be written.
    pub fn save_png(&self, path: impl AsRef<Path>) -> Result<(), RenderError> {
        let path = path.as_ref();
        let bytes = self.encode_png()?;
        crate::file::write_atomic(path, &bytes)
            .map_err(|source| RenderError::Io { path: path.to_path_buf(), source })
    }

    /// This image with `text` centred in a strip below it. The strip takes the colour of the
    /// image's top-left pixel (normally its background) and the text is black or white,
    /// whichever contrasts more. The text is drawn at scale 2 when it fits the image's width at
    /// that scale, else at scale 1; when it is wider than the image even at scale 1, the result
    /// is widened (the image stays centred) so that the caption is never cut.
    pub fn with_caption(&self, text: &str) -> Image {
        // A margin of a few pixels around the text keeps it off the image and the edges.
        const MARGIN: u32 = 4;
        let background = if self.pixels.is_empty() { [255, 255, 255] } else { self.pixels[0] };
        let luminance = 0.299 * f64::from(background[0])
            + 0.587 * f64::from(background[1])
            + 0.114 * f64::from(background[2]);
        let ink = if luminance > 127.5 { [0, 0, 0] } else { [255, 255, 255] };
        let scale = if text_size(text, 2).0 + 2 * MARGIN <= self.width { 2 } else { 1 };
        let (text_width, text_height) = text_size(text, scale);
        let width = self.width.max(text_width + 2 * MARGIN);
        let height = self.height + text_height + 2 * MARGIN;
        let mut captioned = Image::new(width, height, background);
        captioned.blit(self, i64::from((width - self.width) / 2), 0);
        let text_x = (width - text_width) / 2;
        let text_y = self.height + MARGIN;
        captioned.draw_text(text_x as i32, text_y as i32, text, ink, scale);
        captioned
    }
}

/// Lays `images` out in rows of `columns`, left to right then top to bottom, on a
/// `background`. Every cell has the size of the largest image (widest width, tallest height)
/// and a smaller image is centred in its cell; `padding` pixels separate the cells and
/// surround the grid. With `n` images the result is
/// `c·cell_width + (c + 1)·padding` wide, where `c = min(columns, n)`, and
/// `r·cell_height + (r + 1)·padding` tall, where `r = ⌈n / columns⌉`. With no images the
/// result is an empty 0 × 0 image, which [`Image::encode_png`] refuses.
///
/// # Panics
/// When `columns` is zero.
pub fn grid(images: &[Image], columns: usize, padding: u32, background: [u8; 3]) -> Image {
    assert!(columns > 0, "a grid needs at least one column");
    if images.is_empty() {
        return Image::new(0, 0, background);
    }
    let cell_width = images.iter().map(|image| image.width).max().unwrap_or(0);
    let cell_height = images.iter().map(|image| image.height).max().unwrap_or(0);
    let used_columns = columns.min(images.len()) as u32;
    let rows = images.len().div_ceil(columns) as u32;
    let width = used_columns * cell_width + (used_columns + 1) * padding;
    let height = rows * cell_height + (rows + 1) * padding;
    let mut out = Image::new(width, height, background);
    for (index, image) in images.iter().enumerate() {
        let (column, row) = ((index % columns) as u32, (index / columns) as u32);
        let x = padding + column * (cell_width + padding) + (cell_width - image.width) / 2;
        let y = padding + row * (cell_height + padding) + (cell_height - image.height) / 2;
        out.blit(image, i64::from(x), i64::from(y));
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    /// Decodes a PNG with the `png` crate itself, independently of our encoder settings.
    fn decode(bytes: &[u8]) -> Image {
        let decoder = png::Decoder::new(std::io::Cursor::new(bytes));
        let mut reader = decoder.read_info().unwrap();
        let mut buffer = vec![0; reader.output_buffer_size().unwrap()];
        let info = reader.next_frame(&mut buffer).unwrap();
        assert_eq!(info.color_type, png::ColorType::Rgb);
        assert_eq!(info.bit_depth, png::BitDepth::Eight);
        let pixels = buffer[..info.buffer_size()]
            .chunks_exact(3)
            .map(|chunk| [chunk[0], chunk[1], chunk[2]])
            .collect();
        Image { width: info.width, height: info.height, pixels }
    }

    /// A small image where every pixel differs from its neighbours.
    fn gradient(width: u32, height: u32) -> Image {
        let mut image = Image::new(width, height, [0, 0, 0]);
        for y in 0..height {
            for x in 0..width {
                image.set_pixel(x, y, [(x * 7) as u8, (y * 13) as u8, ((x + y) * 3) as u8]);
            }
        }
        image
    }

    #[test]
    fn png_round_trip_keeps_every_pixel() {
        let image = gradient(37, 23);
        let bytes = image.encode_png().unwrap();
        assert_eq!(&bytes[..8], b"\x89PNG\r\n\x1a\n");
        assert_eq!(decode(&bytes), image);
        assert_eq!(image.encode_png().unwrap(), bytes, "encoding is deterministic");
    }

    #[test]
    fn empty_image_is_refused() {
        let error = Image::new(0, 5, [0, 0, 0]).encode_png().unwrap_err();
        assert!(matches!(error, RenderError::EmptyImage { width: 0, height: 5 }), "{error}");
    }

    #[test]
    fn save_png_names_the_path_on_error() {
        let path = std::env::temp_dir().join("limp-render-no-such-folder").join("x.png");
        let error = gradient(2, 2).save_png(&path).unwrap_err();
        match &error {
            RenderError::Io { path: reported, .. } => assert_eq!(reported, &path),
            other => panic!("expected an Io error, got {other}"),
        }
        assert!(error.to_string().contains("limp-render-no-such-folder"));
    }

    #[test]
    fn save_png_writes_a_decodable_file() {
        let path = std::env::temp_dir().join(format!("limp-render-{}.png", std::process::id()));
        let image = gradient(9, 4);
        image.save_png(&path).unwrap();
        let bytes = std::fs::read(&path).unwrap();
        std::fs::remove_file(&path).unwrap();
        assert_eq!(decode(&bytes), image);
    }

    #[test]
    #[should_panic(expected = "outside the 4 x 3 image")]
    fn pixel_outside_panics() {
        Image::new(4, 3, [0, 0, 0]).pixel(4, 0);
    }

    #[test]
    fn grid_sizes_and_places_cells() {
        let red = Image::new(10, 6, [255, 0, 0]);
        let green = Image::new(4, 8, [0, 255, 0]);
        let blue = Image::new(10, 8, [0, 0, 255]);
        let white = [255, 255, 255];
        let out = grid(&[red, green, blue], 2, 3, white);
        // Cells are 10 × 8; two columns, two rows.
        assert_eq!((out.width, out.height), (2 * 10 + 3 * 3, 2 * 8 + 3 * 3));
        // Red (10 × 6) is centred vertically in cell (0, 0): rows 3 + 1 ..= 3 + 6.
        assert_eq!(out.pixel(3, 3), white);
        assert_eq!(out.pixel(3, 4), [255, 0, 0]);
        assert_eq!(out.pixel(12, 9), [255, 0, 0]);
        assert_eq!(out.pixel(12, 10), white);
        // Green (4 × 8) is centred horizontally in cell (1, 0), which starts at x = 16.
        assert_eq!(out.pixel(16 + 2, 3), white);
        assert_eq!(out.pixel(16 + 3, 3), [0, 255, 0]);
        assert_eq!(out.pixel(16 + 6, 10), [0, 255, 0]);
        assert_eq!(out.pixel(16 + 7, 10), white);
        // Blue fills cell (0, 1), which starts at y = 14; cell (1, 1) stays empty.
        assert_eq!(out.pixel(3, 14), [0, 0, 255]);
        assert_eq!(out.pixel(12, 21), [0, 0, 255]);
        assert_eq!(out.pixel(16 + 5, 14 + 4), white);
    }

    #[test]
    fn grid_of_one_row_uses_only_the_needed_columns() {
        let cell = Image::new(5, 5, [0, 0, 0]);
        let out = grid(&[cell.clone(), cell], 4, 1, [255, 255, 255]);
        assert_eq!((out.width, out.height), (2 * 5 + 3, 5 + 2));
        assert_eq!(grid(&[], 3, 2, [0, 0, 0]).pixels.len(), 0);
    }

    #[test]
    fn caption_goes_under_the_image_in_contrasting_ink() {
        let image = Image::new(120, 50, [255, 255, 255]);
        let captioned = image.with_caption("t = 0.5");
        assert_eq!(captioned.width, 120);
        assert!(captioned.height > 50);
        assert!(captioned.pixels[..120 * 50].iter().all(|&p| p == [255, 255, 255]));
        let ink: Vec<_> =
            captioned.pixels[120 * 50..].iter().filter(|&&p| p != [255, 255, 255]).collect();
        assert!(!ink.is_empty());
        assert!(ink.iter().all(|&&p| p == [0, 0, 0]));
        // A caption wider than the image widens it instead of being cut.
        let narrow = Image::new(10, 10, [0, 0, 0]).with_caption("a long caption");
        assert!(narrow.width >= text_size("a long caption", 1).0);
        assert!(narrow.pixels.contains(&[255, 255, 255]));
    }

    proptest! {
        #[test]
        fn any_small_image_round_trips(width in 1u32..20, height in 1u32..20, seed in any::<u64>()) {
            let mut image = Image::new(width, height, [0, 0, 0]);
            let mut state = seed;
            for pixel in &mut image.pixels {
                // A 64-bit LCG (Knuth's MMIX constants) is enough for arbitrary bytes.
                state = state.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
                let bytes = (state >> 16).to_le_bytes();
                *pixel = [bytes[0], bytes[1], bytes[2]];
            }
            prop_assert_eq!(decode(&image.encode_png().unwrap()), image);
        }
    }
}
