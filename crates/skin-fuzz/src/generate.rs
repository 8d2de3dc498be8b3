//! Inputs for the bad-input corpus that are generated rather than committed: images whose header
//! claims a size that would take gigabytes (a few bytes each, but made here so the recipe is
//! code), a mesh of a million vertices (tens of megabytes of text), and the small valid images
//! that seed the fuzzer and `examples/write_corpus_images.rs`.

use std::io::Write;

/// A PNG bomb: a valid header (IHDR, with correct CRCs) claiming `width x height` RGB8, then one
/// IDAT chunk holding the start of a zlib stream of 1 KiB of zeros (what a compressed bomb starts
/// with). A decoder that trusts the header allocates `3 * width * height` bytes (30 GB for
/// 100000 x 100000) before it finds out that the data does not follow.
pub fn png_bomb(width: u32, height: u32) -> Vec<u8> {
    // zlib header (deflate, 32 KiB window), then a stored, non-final deflate block of 1024 bytes.
    let mut zlib = vec![0x78, 0x01, 0x00, 0x00, 0x04, 0xFF, 0xFB];
    zlib.extend_from_slice(&[0u8; 1024]);
    let mut bytes = Vec::new();
    {
        let mut encoder = png::Encoder::new(&mut bytes, width, height);
        encoder.set_color(png::ColorType::Rgb);
        encoder.set_depth(png::BitDepth::Eight);
        let mut writer = encoder.write_header().expect("PNG header into memory");
        writer
            .write_chunk(png::chunk::IDAT, &zlib)
            .expect("IDAT into memory");
        // Dropping the writer unfinished appends nothing more that matters.
    }
    bytes
}

/// A baseline JPEG of 8 x 8 pixels whose frame header (SOF0) claims `width x height` (each at
/// most 65535, the format's limit). Its scan data covers 8 x 8 pixels only.
pub fn jpeg_claiming(width: u16, height: u16) -> Vec<u8> {
    let mut bytes = small_jpeg(8, 8, false);
    let sof = bytes
        .windows(2)
        .position(|w| w == [0xFF, 0xC0])
        .expect("a baseline JPEG has an SOF0 marker");
    // FF C0, length (2), precision (1), height (2), width (2).
    bytes[sof + 5..sof + 7].copy_from_slice(&height.to_be_bytes());
    bytes[sof + 7..sof + 9].copy_from_slice(&width.to_be_bytes());
    bytes
}

/// A small valid float EXR (4 x 2 pixels) whose data window is then rewritten to claim
/// `width x height`: the header is all a reader sees before it would allocate the pixels.
pub fn exr_claiming(width: i32, height: i32) -> Vec<u8> {
    let mut bytes = small_exr(4, 2, |_, _| [0.5, 0.5, 0.5, 1.0]);
    for name in [&b"dataWindow\0box2i\0"[..], &b"displayWindow\0box2i\0"[..]] {
        let at = bytes
            .windows(name.len())
            .position(|w| w == name)
            .expect("an EXR header names its windows")
            + name.len()
            + 4; // attribute size (16)
        let window = [0i32, 0, width - 1, height - 1];
        for (k, v) in window.iter().enumerate() {
            bytes[at + 4 * k..at + 4 * k + 4].copy_from_slice(&v.to_le_bytes());
        }
    }
    bytes
}

/// A flat triangle soup of at least `vertices` vertices (each triangle has its own three), laid out
/// on a square grid of cells 100 mm wide with UVs over [0, 1]^2, as OBJ text: `vertices =
/// 1_000_000` is the corpus's million-vertex mesh (333,334 triangles, about 45 MB). A soup rather
/// than a shared grid keeps the file and the frame cheap for the vertex count.
pub fn triangle_soup_obj(vertices: u32) -> Vec<u8> {
    let triangles = vertices.div_ceil(3);
    let side = (triangles as f64).sqrt().ceil() as u32;
    let cell = 1.0 / side as f64;
    let mut out = Vec::with_capacity(triangles as usize * 3 * 40);
    writeln!(
        out,
        "# {triangles} triangles, {} vertices: skin_fuzz::generate::triangle_soup_obj",
        triangles * 3
    )
    .unwrap();
    let corners = |t: u32| {
        let (i, j) = ((t % side) as f64, (t / side) as f64);
        [(i, j), (i + 1.0, j), (i, j + 1.0)].map(|(x, y)| (x * cell, y * cell))
    };
    for t in 0..triangles {
        for (u, v) in corners(t) {
            writeln!(out, "v {:.3} {:.3} 0", (u - 0.5) * 100.0, (v - 0.5) * 100.0).unwrap();
        }
    }
    for t in 0..triangles {
        for (u, v) in corners(t) {
            writeln!(out, "vt {u:.6} {v:.6}").unwrap();
        }
    }
    for t in 0..triangles {
        let a = 3 * t + 1; // OBJ indices start at 1
        writeln!(out, "f {a}/{a} {}/{} {}/{}", a + 1, a + 1, a + 2, a + 2).unwrap();
    }
    out
}

/// An RGB gradient PNG, 8 or 16 bits per channel, grey (with or without alpha) or colour.
pub fn small_png(width: u32, height: u32, kind: PngKind) -> Vec<u8> {
    let px = |x: u32, y: u32| {
        [
            (x * 255 / width.max(1)) as u8,
            (y * 255 / height.max(1)) as u8,
            160u8,
        ]
    };
    let img: image::DynamicImage = match kind {
        PngKind::Rgb8 => {
            image::RgbImage::from_fn(width, height, |x, y| image::Rgb(px(x, y))).into()
        }
        PngKind::Rgb16 => {
            image::ImageBuffer::<image::Rgb<u16>, _>::from_fn(width, height, |x, y| {
                image::Rgb(px(x, y).map(|c| c as u16 * 257))
            })
            .into()
        }
        PngKind::Grey8 => {
            image::GrayImage::from_fn(width, height, |x, y| image::Luma([px(x, y)[0]])).into()
        }
        PngKind::Grey16 => {
            image::ImageBuffer::<image::Luma<u16>, _>::from_fn(width, height, |x, y| {
                image::Luma([px(x, y)[0] as u16 * 257])
            })
            .into()
        }
        PngKind::GreyAlpha8 => image::GrayAlphaImage::from_fn(width, height, |x, y| {
            image::LumaA([px(x, y)[0], px(x, y)[1]])
        })
        .into(),
    };
    let mut bytes = Vec::new();
    img.write_to(
        &mut std::io::Cursor::new(&mut bytes),
        image::ImageFormat::Png,
    )
    .expect("PNG into memory");
    bytes
}

/// Which [`small_png`].
#[derive(Clone, Copy, Debug)]
pub enum PngKind {
    Rgb8,
    Rgb16,
    Grey8,
    Grey16,
    GreyAlpha8,
}

/// A baseline JPEG gradient (grey or colour).
pub fn small_jpeg(width: u32, height: u32, grey: bool) -> Vec<u8> {
    let rgb = image::RgbImage::from_fn(width, height, |x, y| {
        image::Rgb([(x * 255 / width) as u8, (y * 255 / height) as u8, 120])
    });
    let img: image::DynamicImage = if grey {
        image::DynamicImage::ImageRgb8(rgb).grayscale()
    } else {
        rgb.into()
    };
    let mut bytes = Vec::new();
    img.write_to(
        &mut std::io::Cursor::new(&mut bytes),
        image::ImageFormat::Jpeg,
    )
    .expect("JPEG into memory");
    bytes
}

/// A float EXR of `width x height` with `texel(x, y)` RGBA, written by `skin_io` (through a
/// temporary file: the writer is file-based).
pub fn small_exr(width: u32, height: u32, texel: impl Fn(u32, u32) -> [f32; 4]) -> Vec<u8> {
    let mut rgba = Vec::new();
    for y in 0..height {
        for x in 0..width {
            rgba.extend_from_slice(&texel(x, y));
        }
    }
    static COUNTER: std::sync::atomic::AtomicU64 = std::sync::atomic::AtomicU64::new(0);
    let n = COUNTER.fetch_add(1, std::sync::atomic::Ordering::Relaxed);
    let path = std::env::temp_dir().join(format!("skin-fuzz-exr-{}-{n}.exr", std::process::id()));
    skin_io::write_exr_rgba(&path, width, height, &rgba, skin_io::Precision::Float)
        .expect("EXR into the temp folder");
    let bytes = std::fs::read(&path).expect("read back the EXR");
    let _ = std::fs::remove_file(&path);
    bytes
}
