//! PNG screenshots decoded for pixel counts (needs the `png` dev-dependency).

use std::path::Path;

/// A decoded RGB(A) screenshot.
pub struct Image {
    pub width: u32,
    pub height: u32,
    pub channels: usize,
    pub pixels: Vec<u8>,
}

impl Image {
    pub fn load(path: &Path) -> Image {
        let decoder = png::Decoder::new(std::fs::File::open(path).expect("opening the screenshot"));
        let mut reader = decoder.read_info().expect("reading the PNG header");
        let mut buf = vec![0; reader.output_buffer_size()];
        let info = reader.next_frame(&mut buf).expect("decoding the PNG");
        assert_eq!(info.bit_depth, png::BitDepth::Eight, "8-bit PNG expected");
        let channels = match info.color_type {
            png::ColorType::Rgb => 3,
            png::ColorType::Rgba => 4,
            other => panic!("unexpected PNG colour type {other:?}"),
        };
        buf.truncate(info.buffer_size());
        Image {
            width: info.width,
            height: info.height,
            channels,
            pixels: buf,
        }
    }

    pub fn rgb(&self, x: u32, y: u32) -> [u8; 3] {
        let i = (y as usize * self.width as usize + x as usize) * self.channels;
        [self.pixels[i], self.pixels[i + 1], self.pixels[i + 2]]
    }

    /// Pixels of the region (clipped to the image) that differ from `bg` by
    /// more than `tol` (sum of channel differences), and the region's area.
    pub fn count_not(&self, r: [u32; 4], bg: [u8; 3], tol: u32) -> (usize, usize) {
        self.count(r, |p| {
            let d: u32 = (0..3)
                .map(|c| (p[c] as i32 - bg[c] as i32).unsigned_abs())
                .sum();
            d > tol
        })
    }

    /// Pixels of the region satisfying `pred`, and the region's area.
    pub fn count(&self, r: [u32; 4], pred: impl Fn([u8; 3]) -> bool) -> (usize, usize) {
        let (x0, y0) = (r[0].min(self.width), r[1].min(self.height));
        let (x1, y1) = (
            (r[0] + r[2]).min(self.width),
            (r[1] + r[3]).min(self.height),
        );
        let mut n = 0;
        for y in y0..y1 {
            for x in x0..x1 {
                if pred(self.rgb(x, y)) {
                    n += 1;
                }
            }
        }
        (n, ((x1 - x0) * (y1 - y0)) as usize)
    }
}
