//! Pictures side by side: reference | test | difference, optionally a crop of each enlarged with
//! nearest-neighbour pixels (so a speck stays one visible block, not a smear).
//!
//! Images here are tightly packed sRGB8 RGB ([`RgbImage`]); [`crate::flip::display_rgb8`] makes one
//! from a linear image with the same exposure and tone curve FLIP judges.

/// A tightly packed sRGB8 RGB image, row-major, top row first.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct RgbImage {
    pub width: u32,
    pub height: u32,
    pub rgb: Vec<u8>,
}

/// A rectangle of pixels: left, top, width, height.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Crop {
    pub x: u32,
    pub y: u32,
    pub width: u32,
    pub height: u32,
}

impl Crop {
    /// Parses "X,Y,W,H" (pixels).
    pub fn parse(text: &str) -> Result<Crop, String> {
        let parts: Vec<&str> = text.split(',').map(str::trim).collect();
        let bad = || format!("crop \"{text}\" is not X,Y,W,H in whole pixels (e.g. 96,64,48,32)");
        let [x, y, w, h] = parts.as_slice() else {
            return Err(bad());
        };
        let n = |s: &str| s.parse::<u32>().map_err(|_| bad());
        let crop = Crop {
            x: n(x)?,
            y: n(y)?,
            width: n(w)?,
            height: n(h)?,
        };
        if crop.width == 0 || crop.height == 0 {
            return Err(format!(
                "crop \"{text}\": width and height must be at least 1"
            ));
        }
        Ok(crop)
    }
}

/// Grey between panels.
const GAP_RGB: [u8; 3] = [48, 48, 48];

impl RgbImage {
    pub fn new(width: u32, height: u32, rgb: Vec<u8>) -> RgbImage {
        assert_eq!(rgb.len(), width as usize * height as usize * 3, "RGB8 size");
        RgbImage { width, height, rgb }
    }

    fn pixel(&self, x: u32, y: u32) -> [u8; 3] {
        let i = 3 * (y as usize * self.width as usize + x as usize);
        [self.rgb[i], self.rgb[i + 1], self.rgb[i + 2]]
    }

    /// The pixels of `crop`, each repeated `zoom` x `zoom` times; an error names a crop that
    /// leaves the image or a zoom of 0.
    pub fn crop_zoom(&self, crop: Crop, zoom: u32) -> Result<RgbImage, String> {
        if zoom == 0 {
            return Err("zoom must be at least 1".into());
        }
        let (x1, y1) = (
            crop.x as u64 + crop.width as u64,
            crop.y as u64 + crop.height as u64,
        );
        if x1 > self.width as u64 || y1 > self.height as u64 {
            return Err(format!(
                "crop {},{},{},{} leaves the {} x {} image",
                crop.x, crop.y, crop.width, crop.height, self.width, self.height
            ));
        }
        let (w, h) = (crop.width * zoom, crop.height * zoom);
        let mut rgb = Vec::with_capacity(w as usize * h as usize * 3);
        for y in 0..h {
            for x in 0..w {
                rgb.extend(self.pixel(crop.x + x / zoom, crop.y + y / zoom));
            }
        }
        Ok(RgbImage::new(w, h, rgb))
    }
}

/// `panels` left to right, `gap` grey pixels between them, top-aligned (shorter panels padded
/// with grey below).
pub fn side_by_side(panels: &[&RgbImage], gap: u32) -> RgbImage {
    let width =
        panels.iter().map(|p| p.width).sum::<u32>() + gap * (panels.len() as u32).saturating_sub(1);
    let height = panels.iter().map(|p| p.height).max().unwrap_or(0);
    let mut rgb = Vec::with_capacity(width as usize * height as usize * 3);
    for y in 0..height {
        for (k, p) in panels.iter().enumerate() {
            if k > 0 {
                (0..gap).for_each(|_| rgb.extend(GAP_RGB));
            }
            for x in 0..p.width {
                rgb.extend(if y < p.height { p.pixel(x, y) } else { GAP_RGB });
            }
        }
    }
    RgbImage::new(width, height, rgb)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn ramp(w: u32, h: u32, tag: u8) -> RgbImage {
        let rgb = (0..w * h)
            .flat_map(|i| [tag, (i % w) as u8, (i / w) as u8])
            .collect();
        RgbImage::new(w, h, rgb)
    }

    #[test]
    fn panels_land_where_they_belong() {
        let (a, b) = (ramp(3, 2, 1), ramp(2, 3, 2));
        let m = side_by_side(&[&a, &b], 1);
        assert_eq!((m.width, m.height), (6, 3));
        assert_eq!(m.pixel(2, 1), [1, 2, 1]); // a's last column
        assert_eq!(m.pixel(3, 0), GAP_RGB); // the gap
        assert_eq!(m.pixel(5, 2), [2, 1, 2]); // b's bottom-right
        assert_eq!(m.pixel(0, 2), GAP_RGB); // below the shorter a
    }

    #[test]
    fn crop_zoom_repeats_each_pixel() {
        let a = ramp(8, 8, 7);
        let c = a.crop_zoom(Crop::parse("2,3,2,1").unwrap(), 3).unwrap();
        assert_eq!((c.width, c.height), (6, 3));
        assert_eq!(c.pixel(0, 0), [7, 2, 3]);
        assert_eq!(c.pixel(2, 2), [7, 2, 3]);
        assert_eq!(c.pixel(3, 1), [7, 3, 3]);
        assert!(a
            .crop_zoom(Crop::parse("6,0,3,1").unwrap(), 2)
            .unwrap_err()
            .contains("leaves"));
        assert!(a.crop_zoom(Crop::parse("0,0,1,1").unwrap(), 0).is_err());
        assert!(Crop::parse("1,2,3").unwrap_err().contains("X,Y,W,H"));
        assert!(Crop::parse("1,2,0,3").is_err());
    }
}
