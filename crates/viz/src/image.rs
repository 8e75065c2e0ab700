//! RGBA images: pixel access, blitting, box-filter down-sampling (the resolve step of supersampled
//! anti-aliasing), and PNG encoding/decoding through the `png` crate.

use std::io::Cursor;
use std::path::Path;

use crate::colour::Rgb;
use crate::error::{Result, VizError};

/// The largest side accepted for an image, in pixels.
pub const MAX_SIDE: u32 = 16_384;

/// An 8-bit RGBA image, row-major from the top-left corner.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Image {
    width: u32,
    height: u32,
    pixels: Vec<[u8; 4]>,
}

impl Image {
    /// A `width × height` image filled with the opaque colour `fill`; both sides in `1..=MAX_SIDE`.
    pub fn new(width: u32, height: u32, fill: Rgb) -> Result<Self> {
        check_size(width, height)?;
        Ok(Image {
            width,
            height,
            pixels: vec![[fill[0], fill[1], fill[2], 255]; width as usize * height as usize],
        })
    }

    /// Width in pixels.
    pub fn width(&self) -> u32 {
        self.width
    }

    /// Height in pixels.
    pub fn height(&self) -> u32 {
        self.height
    }

    /// The pixels, row-major.
    pub fn pixels(&self) -> &[[u8; 4]] {
        &self.pixels
    }

    /// The pixel at column `x`, row `y` (panics outside the image, like slice indexing).
    pub fn pixel(&self, x: u32, y: u32) -> [u8; 4] {
        self.pixels[self.offset(x, y)]
    }

    /// Sets the pixel at `(x, y)` to the opaque `colour`; ignored outside the image.
    pub fn set_pixel(&mut self, x: i64, y: i64, colour: Rgb) {
        if x >= 0 && y >= 0 && x < self.width as i64 && y < self.height as i64 {
            let i = self.offset(x as u32, y as u32);
            self.pixels[i] = [colour[0], colour[1], colour[2], 255];
        }
    }

    /// Fills the rectangle `[x, x + w) × [y, y + h)`, clipped to the image.
    pub fn fill_rect(&mut self, x: i64, y: i64, w: u32, h: u32, colour: Rgb) {
        for yy in y..y + h as i64 {
            for xx in x..x + w as i64 {
                self.set_pixel(xx, yy, colour);
            }
        }
    }

    /// Copies `src` with its top-left corner at `(x, y)`, clipped to this image.
    pub fn blit(&mut self, src: &Image, x: i64, y: i64) {
        for sy in 0..src.height {
            let ty = y + sy as i64;
            if ty < 0 || ty >= self.height as i64 {
                continue;
            }
            for sx in 0..src.width {
                let tx = x + sx as i64;
                if tx >= 0 && tx < self.width as i64 {
                    let i = self.offset(tx as u32, ty as u32);
                    self.pixels[i] = src.pixel(sx, sy);
                }
            }
        }
    }

    /// The image shrunk by an integer `factor` (≥ 1, dividing both sides), each output pixel the mean of
    /// its `factor × factor` block: the resolve of ordered-grid supersampling.
    pub fn downsample(&self, factor: u32) -> Result<Image> {
        if factor == 0 || !self.width.is_multiple_of(factor) || !self.height.is_multiple_of(factor)
        {
            return Err(VizError::invalid(format!(
                "cannot shrink a {}x{} image by {factor}",
                self.width, self.height
            )));
        }
        let (w, h) = (self.width / factor, self.height / factor);
        let n = factor * factor;
        let mut pixels = Vec::with_capacity(w as usize * h as usize);
        for y in 0..h {
            for x in 0..w {
                let mut sum = [0u32; 4];
                for dy in 0..factor {
                    for dx in 0..factor {
                        let p = self.pixel(x * factor + dx, y * factor + dy);
                        for k in 0..4 {
                            sum[k] += p[k] as u32;
                        }
                    }
                }
                pixels.push(sum.map(|s| ((s + n / 2) / n) as u8));
            }
        }
        Ok(Image {
            width: w,
            height: h,
            pixels,
        })
    }

    /// The image as PNG bytes (8-bit RGBA).
    pub fn to_png(&self) -> Result<Vec<u8>> {
        let mut out = Vec::new();
        let fail = |e: png::EncodingError| VizError::Png {
            action: "encoding failed",
            message: e.to_string(),
        };
        {
            let mut encoder = png::Encoder::new(&mut out, self.width, self.height);
            encoder.set_color(png::ColorType::Rgba);
            encoder.set_depth(png::BitDepth::Eight);
            let mut writer = encoder.write_header().map_err(fail)?;
            writer
                .write_image_data(self.pixels.as_flattened())
                .map_err(fail)?;
            writer.finish().map_err(fail)?;
        }
        Ok(out)
    }

    /// Decodes an 8-bit RGB or RGBA PNG (e.g. a browser screenshot); `source` names it in errors.
    pub fn from_png(bytes: &[u8], source: &str) -> Result<Image> {
        let fail = |message: String| VizError::Png {
            action: "decoding failed",
            message: format!("{source}: {message}"),
        };
        let mut reader = png::Decoder::new(Cursor::new(bytes))
            .read_info()
            .map_err(|e| fail(e.to_string()))?;
        let size = reader
            .output_buffer_size()
            .ok_or_else(|| fail("image too large".into()))?;
        let mut buf = vec![0; size];
        let info = reader
            .next_frame(&mut buf)
            .map_err(|e| fail(e.to_string()))?;
        if info.bit_depth != png::BitDepth::Eight {
            return Err(fail(format!("bit depth {:?}, expected 8", info.bit_depth)));
        }
        let pixels: Vec<[u8; 4]> = match info.color_type {
            png::ColorType::Rgba => buf[..info.buffer_size()]
                .chunks_exact(4)
                .map(|p| [p[0], p[1], p[2], p[3]])
                .collect(),
            png::ColorType::Rgb => buf[..info.buffer_size()]
                .chunks_exact(3)
                .map(|p| [p[0], p[1], p[2], 255])
                .collect(),
            other => return Err(fail(format!("colour type {other:?}, expected RGB or RGBA"))),
        };
        check_size(info.width, info.height)?;
        Ok(Image {
            width: info.width,
            height: info.height,
            pixels,
        })
    }

    /// Writes the image as a PNG file atomically ([`geom::write_atomic`]).
    pub fn write_png(&self, path: &Path) -> Result<()> {
        Ok(geom::write_atomic(path, &self.to_png()?)?)
    }

    fn offset(&self, x: u32, y: u32) -> usize {
        assert!(
            x < self.width && y < self.height,
            "pixel ({x}, {y}) outside the image"
        );
        y as usize * self.width as usize + x as usize
    }
}

/// Refuses sides outside `1..=MAX_SIDE`.
pub(crate) fn check_size(width: u32, height: u32) -> Result<()> {
    if width == 0 || height == 0 || width > MAX_SIDE || height > MAX_SIDE {
        return Err(VizError::invalid(format!(
            "image size {width}x{height}: each side must be 1 to {MAX_SIDE} pixels"
        )));
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    fn checker() -> Image {
        let mut img = Image::new(6, 4, [0, 0, 0]).expect("size");
        for y in 0..4 {
            for x in 0..6 {
                if (x + y) % 2 == 0 {
                    img.set_pixel(x, y, [255, 255, 255]);
                }
            }
        }
        img
    }

    #[test]
    fn png_round_trips_through_the_png_decoder() {
        let mut img = checker();
        img.set_pixel(5, 3, [12, 200, 77]);
        let bytes = img.to_png().expect("encodes");
        // decode with the png crate directly, not through our own reader
        let mut reader = png::Decoder::new(Cursor::new(&bytes))
            .read_info()
            .expect("header");
        let mut buf = vec![0; reader.output_buffer_size().expect("size")];
        let info = reader.next_frame(&mut buf).expect("frame");
        assert_eq!((info.width, info.height), (6, 4));
        assert_eq!(info.color_type, png::ColorType::Rgba);
        assert_eq!(&buf[..info.buffer_size()], img.pixels.as_flattened());
        assert_eq!(Image::from_png(&bytes, "test").expect("decodes"), img);
    }

    #[test]
    fn downsampling_averages_blocks() {
        let img = checker().downsample(2).expect("divides");
        assert_eq!((img.width(), img.height()), (3, 2));
        // every 2x2 block of a checkerboard holds two white and two black pixels
        assert!(img.pixels().iter().all(|p| p[0] == 128 && p[3] == 255));
        assert!(checker().downsample(4).is_err());
    }

    #[test]
    fn bad_sizes_and_bytes_are_refused() {
        assert!(Image::new(0, 10, [0; 3]).is_err());
        assert!(Image::new(10, MAX_SIDE + 1, [0; 3]).is_err());
        let err = Image::from_png(b"not a png", "shot.png").expect_err("garbage");
        assert!(err.to_string().contains("shot.png"), "{err}");
    }

    #[test]
    fn blit_clips_at_the_border() {
        let mut dst = Image::new(4, 4, [0; 3]).expect("size");
        let src = Image::new(3, 3, [9, 9, 9]).expect("size");
        dst.blit(&src, 2, -1);
        let lit = dst.pixels().iter().filter(|p| p[0] == 9).count();
        assert_eq!(lit, 2 * 2);
        assert_eq!(dst.pixel(3, 0)[0], 9);
        assert_eq!(dst.pixel(1, 0)[0], 0);
    }
}
