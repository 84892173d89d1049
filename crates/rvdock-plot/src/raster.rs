//! Encoding RGB buffers: PNG files, and an animated GIF with one global palette.
//!
//! The GIF palette is white (exact, the background) plus 254 colours learned once (NeuQuant)
//! from the non-white pixels of a few sample frames, so that thin lines, trails and text get
//! the palette rather than the background. Every frame is then mapped to the nearest palette
//! entry through a lazily filled 6-bit-per-channel lookup table, and only the pixels that
//! changed since the previous frame are stored (the rest are transparent, disposal "keep"),
//! inside the bounding box of the change. That keeps a few hundred 640×480 frames at a few MB.

use std::fs::File;
use std::io::BufWriter;
use std::path::{Path, PathBuf};

use color_quant::NeuQuant;

use super::PlotError;

fn io_err(path: &Path, e: impl std::fmt::Display) -> PlotError {
    PlotError::Io {
        path: path.to_path_buf(),
        reason: e.to_string(),
    }
}

fn enc_err(path: &Path, e: impl std::fmt::Display) -> PlotError {
    PlotError::Encode {
        path: path.to_path_buf(),
        reason: e.to_string(),
    }
}

/// Writes an 8-bit RGB buffer of `w × h` as a PNG.
pub(crate) fn write_png(path: &Path, rgb: &[u8], w: u32, h: u32) -> Result<(), PlotError> {
    let file = File::create(path).map_err(|e| io_err(path, e))?;
    let mut enc = png::Encoder::new(BufWriter::new(file), w, h);
    enc.set_color(png::ColorType::Rgb);
    enc.set_depth(png::BitDepth::Eight);
    enc.set_compression(png::Compression::Balanced);
    let mut writer = enc.write_header().map_err(|e| enc_err(path, e))?;
    writer.write_image_data(rgb).map_err(|e| enc_err(path, e))?;
    writer.finish().map_err(|e| enc_err(path, e))
}

const WHITE: [u8; 3] = [255, 255, 255];

/// The palette entry (0..=254) nearest to `p`.
fn nearest(palette: &[u8], p: &[u8]) -> u8 {
    let mut best = (u32::MAX, 0u8);
    for (k, c) in palette.chunks_exact(3).take(255).enumerate() {
        let d: u32 = (0..3)
            .map(|i| (c[i] as i32 - p[i] as i32).unsigned_abs().pow(2))
            .sum();
        if d < best.0 {
            best = (d, k as u8);
        }
    }
    best.1
}

/// Palette index reserved for "unchanged since the previous frame".
const TRANSPARENT: u8 = 255;
const LUT_EMPTY: u8 = 255;

/// Streams frames into an animated GIF.
pub(crate) struct GifWriter {
    path: PathBuf,
    enc: gif::Encoder<BufWriter<File>>,
    w: usize,
    h: usize,
    /// 256 RGB entries: 0 is white, 255 the transparent slot.
    palette: Vec<u8>,
    /// RGB quantized to 6 bits per channel → palette index (LUT_EMPTY until first used).
    lut: Vec<u8>,
    prev: Option<Vec<u8>>,
    idx: Vec<u8>,
}

impl GifWriter {
    /// Creates `path` for frames of `w × h`; the palette is learned from `samples` (RGB
    /// buffers of the same size, e.g. the first, middle and last frame).
    pub(crate) fn new(path: &Path, w: u32, h: u32, samples: &[&[u8]]) -> Result<Self, PlotError> {
        let (wu, hu) = (w as usize, h as usize);
        if w == 0 || h == 0 || w > u16::MAX as u32 || h > u16::MAX as u32 {
            return Err(enc_err(path, format!("bad GIF size {w}×{h}")));
        }
        let mut rgba = Vec::new();
        for s in samples {
            if s.len() != wu * hu * 3 {
                return Err(enc_err(path, "sample frame of the wrong size"));
            }
            for p in s.chunks_exact(3) {
                if p != WHITE {
                    rgba.extend_from_slice(&[p[0], p[1], p[2], 255]);
                }
            }
        }
        if rgba.is_empty() {
            rgba.extend_from_slice(&[0, 0, 0, 255]);
        }
        // White, 254 learned colours, the transparent slot.
        let nq = NeuQuant::new(10, 254, &rgba);
        let mut palette = WHITE.to_vec();
        palette.extend(nq.color_map_rgb());
        palette.resize(256 * 3, 255);
        let file = File::create(path).map_err(|e| io_err(path, e))?;
        let mut enc = gif::Encoder::new(BufWriter::new(file), w as u16, h as u16, &palette)
            .map_err(|e| enc_err(path, e))?;
        enc.set_repeat(gif::Repeat::Infinite)
            .map_err(|e| enc_err(path, e))?;
        Ok(Self {
            path: path.to_path_buf(),
            enc,
            w: wu,
            h: hu,
            palette,
            lut: vec![LUT_EMPTY; 1 << 18],
            prev: None,
            idx: vec![0; wu * hu],
        })
    }

    fn quantize(&mut self, rgb: &[u8]) {
        for (o, p) in self.idx.iter_mut().zip(rgb.chunks_exact(3)) {
            if p == WHITE {
                *o = 0;
                continue;
            }
            let key =
                ((p[0] as usize >> 2) << 12) | ((p[1] as usize >> 2) << 6) | (p[2] as usize >> 2);
            let mut v = self.lut[key];
            if v == LUT_EMPTY {
                v = nearest(&self.palette, p);
                self.lut[key] = v;
            }
            *o = v;
        }
    }

    /// Appends a frame shown for `delay_cs` hundredths of a second.
    pub(crate) fn push(&mut self, rgb: &[u8], delay_cs: u16) -> Result<(), PlotError> {
        if rgb.len() != self.w * self.h * 3 {
            return Err(enc_err(&self.path, "frame of the wrong size"));
        }
        self.quantize(rgb);
        let (w, h) = (self.w, self.h);
        let mut frame = gif::Frame {
            delay: delay_cs,
            dispose: gif::DisposalMethod::Keep,
            ..Default::default()
        };
        match &self.prev {
            None => {
                frame.width = w as u16;
                frame.height = h as u16;
                frame.buffer = std::borrow::Cow::Borrowed(&self.idx);
                self.enc
                    .write_frame(&frame)
                    .map_err(|e| enc_err(&self.path, e))?;
            }
            Some(prev) => {
                let (mut x0, mut y0, mut x1, mut y1) = (w, h, 0usize, 0usize);
                for y in 0..h {
                    let row = &self.idx[y * w..(y + 1) * w];
                    let prow = &prev[y * w..(y + 1) * w];
                    if row == prow {
                        continue;
                    }
                    let first = row.iter().zip(prow).position(|(a, b)| a != b).unwrap_or(0);
                    let last = w
                        - 1
                        - row
                            .iter()
                            .rev()
                            .zip(prow.iter().rev())
                            .position(|(a, b)| a != b)
                            .unwrap_or(0);
                    x0 = x0.min(first);
                    x1 = x1.max(last);
                    y0 = y0.min(y);
                    y1 = y1.max(y);
                }
                if x0 > x1 {
                    // Nothing changed: a 1-pixel transparent frame carries the delay.
                    (x0, y0, x1, y1) = (0, 0, 0, 0);
                }
                let (fw, fh) = (x1 - x0 + 1, y1 - y0 + 1);
                let mut sub = Vec::with_capacity(fw * fh);
                for y in y0..=y1 {
                    for x in x0..=x1 {
                        let k = y * w + x;
                        sub.push(if self.idx[k] == prev[k] {
                            TRANSPARENT
                        } else {
                            self.idx[k]
                        });
                    }
                }
                frame.left = x0 as u16;
                frame.top = y0 as u16;
                frame.width = fw as u16;
                frame.height = fh as u16;
                frame.transparent = Some(TRANSPARENT);
                frame.buffer = std::borrow::Cow::Owned(sub);
                self.enc
                    .write_frame(&frame)
                    .map_err(|e| enc_err(&self.path, e))?;
            }
        }
        match &mut self.prev {
            Some(p) => p.copy_from_slice(&self.idx),
            None => self.prev = Some(self.idx.clone()),
        }
        Ok(())
    }

    /// Flushes and closes the file.
    pub(crate) fn finish(self) -> Result<(), PlotError> {
        let path = self.path;
        let w = self.enc.into_inner().map_err(|e| enc_err(&path, e))?;
        w.into_inner()
            .map_err(|e| io_err(&path, e.error()))?
            .sync_all()
            .map_err(|e| io_err(&path, e))
    }
}
