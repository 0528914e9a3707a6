//! Reading frames from files: decode to packed RGB24 (or grey) in memory.

use anyhow::{Context, Result};
use laserline_kernel::PixelFormat;
use std::path::{Path, PathBuf};

/// A decoded frame: packed rows, no padding.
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
    let img = image::ImageReader::open(path)
        .with_context(|| format!("{}: cannot open", path.display()))?
        .with_guessed_format()
        .with_context(|| format!("{}: cannot read", path.display()))?
        .decode()
        .with_context(|| format!("{}: cannot decode image", path.display()))?;
    let (width, height) = (img.width(), img.height());
    if width == 0 || height == 0 {
        anyhow::bail!("{}: image has no pixels", path.display());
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
