//! The RGB canvas and its drawing primitives. Drawing outside the canvas is clipped
//! silently (a label that runs over the edge loses pixels, never panics).

pub const BLACK: [u8; 3] = [0, 0, 0];
pub const WHITE: [u8; 3] = [255, 255, 255];

/// An RGB image, row-major, 3 bytes per pixel.
#[derive(Debug, Clone, PartialEq)]
pub struct RgbImage {
    pub width: usize,
    pub height: usize,
    pub pixels: Vec<u8>,
}

impl RgbImage {
    /// A `width` × `height` image filled with `colour`.
    pub fn filled(width: usize, height: usize, colour: [u8; 3]) -> Self {
        let pixels = std::iter::repeat_n(colour, width * height).flatten().collect();
        RgbImage { width, height, pixels }
    }

    /// The pixel at (x, y). Panics outside the image, like slice indexing; use
    /// [`RgbImage::get`] for a checked read.
    pub fn pixel(&self, x: usize, y: usize) -> [u8; 3] {
        let o = 3 * (y * self.width + x);
        [self.pixels[o], self.pixels[o + 1], self.pixels[o + 2]]
    }

    /// The pixel at (x, y), or `None` outside the image.
    pub fn get(&self, x: i64, y: i64) -> Option<[u8; 3]> {
        self.contains(x, y).then(|| self.pixel(x as usize, y as usize))
    }

    pub fn contains(&self, x: i64, y: i64) -> bool {
        x >= 0 && y >= 0 && (x as usize) < self.width && (y as usize) < self.height
    }

    /// Sets (x, y) to `c`; outside the image nothing happens.
    pub fn set(&mut self, x: i64, y: i64, c: [u8; 3]) {
        if self.contains(x, y) {
            let o = 3 * (y as usize * self.width + x as usize);
            self.pixels[o..o + 3].copy_from_slice(&c);
        }
    }

    /// Fills the rectangle [x, x + w) × [y, y + h), clipped.
    pub fn fill_rect(&mut self, x: i64, y: i64, w: i64, h: i64, c: [u8; 3]) {
        let (x0, x1) = (x.max(0), (x + w).min(self.width as i64));
        let (y0, y1) = (y.max(0), (y + h).min(self.height as i64));
        for yy in y0..y1 {
            for xx in x0..x1 {
                self.set(xx, yy, c);
            }
        }
    }

    /// The outline of the rectangle [x, x + w) × [y, y + h), one pixel wide.
    pub fn stroke_rect(&mut self, x: i64, y: i64, w: i64, h: i64, c: [u8; 3]) {
        if w <= 0 || h <= 0 {
            return;
        }
        self.fill_rect(x, y, w, 1, c);
        self.fill_rect(x, y + h - 1, w, 1, c);
        self.fill_rect(x, y, 1, h, c);
        self.fill_rect(x + w - 1, y, 1, h, c);
    }

    /// A straight line from (x0, y0) to (x1, y1), both ends included (Bresenham).
    pub fn line(&mut self, (x0, y0): (i64, i64), (x1, y1): (i64, i64), c: [u8; 3]) {
        let (dx, dy) = ((x1 - x0).abs(), -(y1 - y0).abs());
        let (sx, sy) = ((x1 - x0).signum(), (y1 - y0).signum());
        let (mut x, mut y, mut err) = (x0, y0, dx + dy);
        loop {
            self.set(x, y, c);
            if x == x1 && y == y1 {
                break;
            }
            let e2 = 2 * err;
            if e2 >= dy {
                err += dy;
                x += sx;
            }
            if e2 <= dx {
                err += dx;
                y += sy;
            }
        }
    }

    /// Copies `src` with its top-left corner at (x, y), clipped.
    pub fn blit(&mut self, src: &RgbImage, x: i64, y: i64) {
        for sy in 0..src.height {
            for sx in 0..src.width {
                self.set(x + sx as i64, y + sy as i64, src.pixel(sx, sy));
            }
        }
    }
}

/// Stacks images top to bottom, left-aligned, on black, with a 4-pixel gap.
pub fn stack_vertically(rows: &[RgbImage]) -> RgbImage {
    stack(rows, true, BLACK)
}

/// Places images left to right, top-aligned, on `background`, with a 4-pixel gap.
pub fn stack_horizontally(columns: &[RgbImage], background: [u8; 3]) -> RgbImage {
    stack(columns, false, background)
}

fn stack(parts: &[RgbImage], vertical: bool, background: [u8; 3]) -> RgbImage {
    const GAP: usize = 4;
    let gaps = GAP * parts.len().saturating_sub(1);
    let (width, height) = if vertical {
        (parts.iter().map(|r| r.width).max().unwrap_or(0), parts.iter().map(|r| r.height).sum::<usize>() + gaps)
    } else {
        (parts.iter().map(|r| r.width).sum::<usize>() + gaps, parts.iter().map(|r| r.height).max().unwrap_or(0))
    };
    let mut out = RgbImage::filled(width, height, background);
    let mut offset = 0;
    for part in parts {
        if vertical {
            out.blit(part, 0, offset as i64);
            offset += part.height + GAP;
        } else {
            out.blit(part, offset as i64, 0);
            offset += part.width + GAP;
        }
    }
    out
}

/// Enlarges an image by an integer factor (each pixel becomes a factor × factor block).
pub fn upscale(img: &RgbImage, factor: usize) -> RgbImage {
    let factor = factor.max(1);
    let (width, height) = (img.width * factor, img.height * factor);
    let mut pixels = Vec::with_capacity(3 * width * height);
    for y in 0..height {
        for x in 0..width {
            pixels.extend_from_slice(&img.pixel(x / factor, y / factor));
        }
    }
    RgbImage { width, height, pixels }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn stacking_and_upscaling_keep_every_pixel() {
        let a = RgbImage { width: 2, height: 1, pixels: vec![10, 20, 30, 40, 50, 60] };
        let b = RgbImage { width: 1, height: 2, pixels: vec![1, 2, 3, 4, 5, 6] };
        let s = stack_vertically(&[a.clone(), b.clone()]);
        assert_eq!((s.width, s.height), (2, 1 + 4 + 2));
        assert_eq!(
            (s.pixel(1, 0), s.pixel(0, 5), s.pixel(0, 6), s.pixel(1, 5)),
            ([40, 50, 60], [1, 2, 3], [4, 5, 6], [0; 3])
        );
        let u = upscale(&s, 3);
        assert_eq!((u.width, u.height), (6, 21));
        assert_eq!((u.pixel(5, 2), u.pixel(3, 0), u.pixel(0, 20)), ([40, 50, 60], [40, 50, 60], [4, 5, 6]));
        let h = stack_horizontally(&[a, b], WHITE);
        assert_eq!((h.width, h.height), (2 + 4 + 1, 2));
        assert_eq!(
            (h.pixel(1, 0), h.pixel(1, 1), h.pixel(6, 1), h.pixel(3, 0)),
            ([40, 50, 60], WHITE, [4, 5, 6], WHITE)
        );
    }

    #[test]
    fn lines_rectangles_and_clipping() {
        let mut img = RgbImage::filled(10, 8, WHITE);
        img.line((0, 0), (9, 3), BLACK);
        // A shallow line sets exactly one pixel per column, ends included.
        for x in 0..10 {
            let dark = (0..8).filter(|&y| img.pixel(x, y) == BLACK).count();
            assert_eq!(dark, 1, "column {x}");
        }
        assert_eq!((img.pixel(0, 0), img.pixel(9, 3)), (BLACK, BLACK));
        let mut r = RgbImage::filled(6, 6, WHITE);
        r.stroke_rect(1, 1, 4, 3, [9, 9, 9]);
        let count = r.pixels.chunks(3).filter(|p| p == &[9, 9, 9]).count();
        assert_eq!(count, 2 * 4 + 2 * 3 - 4);
        r.fill_rect(-3, -3, 5, 5, BLACK); // clipped to [0, 2)²
        assert_eq!(r.pixels.chunks(3).filter(|p| p == &BLACK).count(), 4);
        r.set(-1, 100, BLACK);
        assert_eq!(r.get(-1, 0), None);
    }
}
