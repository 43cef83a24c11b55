//! A small RGB raster with antialiased lines, filled polygons and 8×8 bitmap text, encoded as PNG.
//! Enough for radar charts without a plotting stack or system fonts.

use font8x8::legacy::BASIC_LEGACY;

pub type Rgb = [u8; 3];

pub struct Canvas {
    pub width: u32,
    pub height: u32,
    pixels: Vec<u8>,
}

impl Canvas {
    pub fn new(width: u32, height: u32, background: Rgb) -> Canvas {
        Canvas {
            width,
            height,
            pixels: background.repeat((width * height) as usize),
        }
    }

    /// Blends `color` into pixel (x, y) with opacity `alpha` (0..=1); outside pixels are ignored.
    fn blend(&mut self, x: i64, y: i64, color: Rgb, alpha: f64) {
        if x < 0 || y < 0 || x >= i64::from(self.width) || y >= i64::from(self.height) || alpha <= 0.0 {
            return;
        }
        let a = alpha.min(1.0);
        let i = ((y as u32 * self.width + x as u32) * 3) as usize;
        for (c, &target) in self.pixels[i..i + 3].iter_mut().zip(&color) {
            *c = (f64::from(*c) * (1.0 - a) + f64::from(target) * a).round() as u8;
        }
    }

    /// A segment of `width` pixels, antialiased by each pixel's distance to it.
    pub fn line(&mut self, from: (f64, f64), to: (f64, f64), width: f64, color: Rgb) {
        let r = width / 2.0;
        let (x0, x1) = (
            (from.0.min(to.0) - r - 1.0).floor(),
            (from.0.max(to.0) + r + 1.0).ceil(),
        );
        let (y0, y1) = (
            (from.1.min(to.1) - r - 1.0).floor(),
            (from.1.max(to.1) + r + 1.0).ceil(),
        );
        for y in y0 as i64..=y1 as i64 {
            for x in x0 as i64..=x1 as i64 {
                let d = distance_to_segment((x as f64 + 0.5, y as f64 + 0.5), from, to);
                self.blend(x, y, color, (r + 0.5 - d).clamp(0.0, 1.0));
            }
        }
    }

    /// A closed polygon's outline.
    pub fn polygon_outline(&mut self, points: &[(f64, f64)], width: f64, color: Rgb) {
        for (i, &p) in points.iter().enumerate() {
            self.line(p, points[(i + 1) % points.len()], width, color);
        }
    }

    /// A filled polygon (even-odd rule at pixel centres), blended with `alpha`.
    pub fn fill_polygon(&mut self, points: &[(f64, f64)], color: Rgb, alpha: f64) {
        if points.len() < 3 {
            return;
        }
        let min_y = points.iter().map(|p| p.1).fold(f64::INFINITY, f64::min).floor() as i64;
        let max_y = points.iter().map(|p| p.1).fold(f64::NEG_INFINITY, f64::max).ceil() as i64;
        for y in min_y..=max_y {
            let cy = y as f64 + 0.5;
            let mut crossings: Vec<f64> = Vec::new();
            for (i, &(ax, ay)) in points.iter().enumerate() {
                let (bx, by) = points[(i + 1) % points.len()];
                if (ay <= cy) != (by <= cy) {
                    crossings.push(ax + (cy - ay) / (by - ay) * (bx - ax));
                }
            }
            crossings.sort_by(f64::total_cmp);
            for pair in crossings.chunks_exact(2) {
                for x in (pair[0] - 0.5).ceil() as i64..=(pair[1] - 0.5).floor() as i64 {
                    self.blend(x, y, color, alpha);
                }
            }
        }
    }

    /// ASCII text with its top-left corner at (x, y), each glyph 8 × `scale` pixels; other characters
    /// are drawn as '?'.
    pub fn text(&mut self, x: f64, y: f64, text: &str, scale: u32, color: Rgb) {
        for (n, ch) in text.chars().enumerate() {
            let glyph = BASIC_LEGACY[if ch.is_ascii() { ch as usize } else { '?' as usize }];
            let left = x as i64 + (n as i64) * 8 * i64::from(scale);
            for (row, bits) in glyph.iter().enumerate() {
                for col in 0..8 {
                    if bits & (1 << col) != 0 {
                        for dy in 0..i64::from(scale) {
                            for dx in 0..i64::from(scale) {
                                let px = left + col * i64::from(scale) + dx;
                                let py = y as i64 + row as i64 * i64::from(scale) + dy;
                                self.blend(px, py, color, 1.0);
                            }
                        }
                    }
                }
            }
        }
    }

    /// Text centred horizontally on `cx`.
    pub fn text_centered(&mut self, cx: f64, y: f64, text: &str, scale: u32, color: Rgb) {
        let width = text.chars().count() as f64 * 8.0 * f64::from(scale);
        self.text(cx - width / 2.0, y, text, scale, color);
    }

    pub fn to_png(&self) -> Result<Vec<u8>, png::EncodingError> {
        let mut bytes = Vec::new();
        {
            let mut encoder = png::Encoder::new(&mut bytes, self.width, self.height);
            encoder.set_color(png::ColorType::Rgb);
            encoder.set_depth(png::BitDepth::Eight);
            let mut writer = encoder.write_header()?;
            writer.write_image_data(&self.pixels)?;
        }
        Ok(bytes)
    }
}

fn distance_to_segment(p: (f64, f64), a: (f64, f64), b: (f64, f64)) -> f64 {
    let (dx, dy) = (b.0 - a.0, b.1 - a.1);
    let len2 = dx * dx + dy * dy;
    let t = if len2 == 0.0 {
        0.0
    } else {
        (((p.0 - a.0) * dx + (p.1 - a.1) * dy) / len2).clamp(0.0, 1.0)
    };
    let (qx, qy) = (a.0 + t * dx, a.1 + t * dy);
    ((p.0 - qx).powi(2) + (p.1 - qy).powi(2)).sqrt()
}
