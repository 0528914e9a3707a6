//! Reading frames from files: decode to packed RGB24 (or grey) in memory.

use anyhow::{Context, Result};
use laserline_kernel::PixelFormat;
use std::path::{Path, PathBuf};

/// A decoded frame: packed rows, no padding.
#[derive(Clone)]
pub struct Frame {
    pub width: u32,
    pub height: u32,
    pub format: PixelFormat,
    pub data: Vec<u8>,
}

impl Frame {
    pub fn stride(&self) -> usize {
        self.format.row_bytes(self.width as usize)
    }
}

const EXTENSIONS: &[&str] = &["png", "jpg", "jpeg", "ppm", "pgm", "pnm"];

fn is_image(p: &Path) -> bool {
    p.extension()
        .and_then(|e| e.to_str())
        .is_some_and(|e| EXTENSIONS.contains(&e.to_ascii_lowercase().as_str()))
}

/// Expands files and folders into a sorted list of image files. Files named
/// explicitly are kept whatever their extension (so a bad one is reported);
/// inside folders only image extensions are taken.
pub fn expand(paths: &[PathBuf]) -> Result<Vec<PathBuf>> {
    let mut out = Vec::new();
    for p in paths {
        if p.is_dir() {
            let mut v: Vec<PathBuf> = std::fs::read_dir(p)
                .with_context(|| format!("{}: cannot read folder", p.display()))?
                .filter_map(|e| e.ok().map(|e| e.path()))
                .filter(|p| p.is_file() && is_image(p))
                .collect();
            v.sort();
            out.extend(v);
        } else {
            out.push(p.clone());
        }
    }
    Ok(out)
}

/// Decodes one file. Grey images stay grey; everything else becomes RGB24.
pub fn load(path: &Path) -> Result<Frame> {
    let bytes = std::fs::read(path).with_context(|| format!("{}: cannot open", path.display()))?;
    decode(&bytes).with_context(|| path.display().to_string())
}

/// Decodes an image file held in memory (PNG, JPEG, PPM/PGM, by content,
/// not by name). Grey images stay grey; everything else becomes RGB24.
///
/// JPEGs are decoded strictly: the `image` crate's JPEG decoder is lenient
/// and turns a corrupt or truncated body into grey pixels without an error,
/// which would give a verdict for a frame that was never read.
pub fn decode(bytes: &[u8]) -> Result<Frame> {
    if bytes.is_empty() {
        anyhow::bail!("empty file");
    }
    let format = image::guess_format(bytes).context("not a PNG, JPEG or PPM/PGM image")?;
    if format == image::ImageFormat::Jpeg {
        return decode_jpeg_strict(bytes);
    }
    if format == image::ImageFormat::Png {
        check_png_palettes(bytes)?;
    }
    let img = image::load_from_memory_with_format(bytes, format).context("cannot decode image")?;
    let (width, height) = (img.width(), img.height());
    if width == 0 || height == 0 {
        anyhow::bail!("image has no pixels");
    }
    let (format, data) = match img {
        image::DynamicImage::ImageLuma8(g) => (PixelFormat::Gray8, g.into_raw()),
        other => (PixelFormat::Rgb24, other.into_rgb8().into_raw()),
    };
    Ok(Frame {
        width,
        height,
        format,
        data,
    })
}

/// Refuses a PNG whose palette (`PLTE`) is not whole 3-byte entries, at
/// most 256 of them, as the PNG specification requires: the `png` crate
/// (0.18) does not check it and panics expanding such a palette (found by
/// the `app_parsers` fuzz target). Walks the chunks up to `IEND` or the end
/// of the bytes; anything else wrong is left to the decoder.
fn check_png_palettes(bytes: &[u8]) -> Result<()> {
    let mut at = 8; // the signature
    while let Some(head) = bytes.get(at..at + 8) {
        let len = u32::from_be_bytes([head[0], head[1], head[2], head[3]]) as usize;
        match &head[4..8] {
            b"IEND" => break,
            b"PLTE" if len == 0 || !len.is_multiple_of(3) || len > 3 * 256 => anyhow::bail!(
                "cannot decode image: PNG: a palette of {len} bytes (whole 3-byte entries, 1 to 256 of them)"
            ),
            _ => {}
        }
        at = at.saturating_add(12).saturating_add(len);
    }
    Ok(())
}

/// Largest decoded frame accepted, as the `image` crate's default limit.
const MAX_DECODED_BYTES: usize = 512 << 20;

fn decode_jpeg_strict(bytes: &[u8]) -> Result<Frame> {
    use zune_jpeg::zune_core::{
        bytestream::ZCursor, colorspace::ColorSpace, options::DecoderOptions,
    };
    let opts = DecoderOptions::default()
        .set_strict_mode(true)
        .set_max_width(u16::MAX as usize)
        .set_max_height(u16::MAX as usize);
    let mut d = zune_jpeg::JpegDecoder::new_with_options(ZCursor::new(bytes), opts);
    d.decode_headers()
        .map_err(|e| anyhow::anyhow!("cannot decode image: JPEG: {e:?}"))?;
    let (w, h) = d.dimensions().unwrap_or((0, 0));
    // The same bound the `image` crate's default limits put on other formats:
    // a corrupt header must not make the robot allocate gigabytes.
    if w.saturating_mul(h).saturating_mul(3) > MAX_DECODED_BYTES {
        anyhow::bail!("cannot decode image: JPEG: {w}x{h} is too large");
    }
    let grey = d.input_colorspace() == Some(ColorSpace::Luma);
    let (out, format) = if grey {
        (ColorSpace::Luma, PixelFormat::Gray8)
    } else {
        (ColorSpace::RGB, PixelFormat::Rgb24)
    };
    d.set_options(opts.jpeg_set_out_colorspace(out));
    let data = d
        .decode()
        .map_err(|e| anyhow::anyhow!("cannot decode image: JPEG: {e:?}"))?;
    let (width, height) = (w as u32, h as u32);
    if width == 0 || height == 0 {
        anyhow::bail!("image has no pixels");
    }
    if data.len() != format.row_bytes(w) * h {
        anyhow::bail!(
            "cannot decode image: JPEG: {} bytes decoded for {w}x{h}",
            data.len()
        );
    }
    Ok(Frame {
        width,
        height,
        format,
        data,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    fn jpeg(img: image::DynamicImage) -> Vec<u8> {
        let mut buf = std::io::Cursor::new(Vec::new());
        img.write_to(&mut buf, image::ImageFormat::Jpeg).unwrap();
        buf.into_inner()
    }

    /// The strict JPEG path gives the same pixels as the `image` crate.
    #[test]
    fn strict_jpeg_matches_image_crate() {
        let rgb = image::RgbImage::from_fn(37, 21, |x, y| {
            image::Rgb([(x * 7) as u8, (y * 11) as u8, ((x + y) * 3) as u8])
        });
        let grey = image::GrayImage::from_fn(19, 9, |x, y| image::Luma([(x * y) as u8]));
        for (img, fmt) in [
            (image::DynamicImage::ImageRgb8(rgb), PixelFormat::Rgb24),
            (image::DynamicImage::ImageLuma8(grey), PixelFormat::Gray8),
        ] {
            let bytes = jpeg(img);
            let f = decode(&bytes).unwrap();
            let want = image::load_from_memory(&bytes).unwrap();
            assert_eq!(
                (f.width, f.height, f.format),
                (want.width(), want.height(), fmt)
            );
            let want = match want {
                image::DynamicImage::ImageLuma8(g) => g.into_raw(),
                o => o.into_rgb8().into_raw(),
            };
            assert_eq!(f.data, want);
        }
    }

    /// A palette PNG, 4x2, 8-bit indices, with `palette` as its `PLTE`
    /// bytes whatever their length (the encoder writes them as given).
    fn palette_png(palette: &[u8]) -> Vec<u8> {
        let mut out = Vec::new();
        let mut e = png::Encoder::new(&mut out, 4, 2);
        e.set_color(png::ColorType::Indexed);
        e.set_depth(png::BitDepth::Eight);
        e.set_palette(palette.to_vec());
        let mut w = e.write_header().unwrap();
        w.write_image_data(&[0, 1, 1, 0, 1, 0, 0, 1]).unwrap();
        drop(w);
        out
    }

    /// A palette that is not whole 3-byte entries is an error, not a panic
    /// in the PNG decoder (found by the fuzz target, which builds `png`
    /// without its CRC checks; here with valid CRCs, as a file could have
    /// them); a valid palette still decodes.
    #[test]
    fn a_png_palette_of_partial_entries_is_an_error() {
        let bad = palette_png(&[7u8; 65]);
        let Err(err) = decode(&bad) else {
            panic!("a palette of 65 bytes decoded");
        };
        assert!(
            format!("{err:#}").contains("a palette of 65 bytes"),
            "{err:#}"
        );
        // More than 256 entries: as much an error.
        let Err(err) = decode(&palette_png(&[7u8; 3 * 257])) else {
            panic!("a palette of 257 entries decoded");
        };
        assert!(format!("{err:#}").contains("771 bytes"), "{err:#}");
        let f = decode(&palette_png(&[250, 60, 70, 150, 130, 105])).unwrap();
        assert_eq!((f.width, f.height, f.format), (4, 2, PixelFormat::Rgb24));
        assert_eq!(&f.data[..6], &[250, 60, 70, 150, 130, 105]);
    }

    #[test]
    fn corrupt_and_truncated_jpegs_are_errors() {
        let rgb =
            image::RgbImage::from_fn(64, 48, |x, y| image::Rgb([x as u8 * 4, y as u8 * 5, 9]));
        let bytes = jpeg(image::DynamicImage::ImageRgb8(rgb));
        assert!(decode(&bytes[..bytes.len() / 2]).is_err());
        let mut bad = bytes.clone();
        let n = bad.len();
        for (i, b) in bad[n / 2..n - 2].iter_mut().enumerate() {
            *b = (i * 151 + 7) as u8;
        }
        assert!(decode(&bad).is_err());
        assert!(decode(&[]).is_err());
    }
}
