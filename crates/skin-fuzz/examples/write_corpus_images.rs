//! Writes the committed binary inputs of `tests/corpus/images` (the recipe for those files; run it
//! again only to change them): `cargo run -p skin-fuzz --example write_corpus_images`.

use std::path::Path;

use skin_fuzz::generate::{
    exr_claiming, jpeg_claiming, png_bomb, small_exr, small_jpeg, small_png, PngKind,
};

fn main() {
    let dir = skin_fuzz::corpus_dir().join("images");
    std::fs::create_dir_all(&dir).unwrap();
    let write = |name: &str, bytes: &[u8]| {
        skin_io::write_atomic(dir.join(name), bytes).unwrap();
        println!(
            "wrote {} ({} bytes)",
            Path::new(name).display(),
            bytes.len()
        );
    };
    let rgb8 = small_png(16, 16, PngKind::Rgb8);
    let jpeg = small_jpeg(32, 32, false);
    let env = small_exr(16, 8, |x, y| {
        [0.1 + 0.02 * x as f32, 0.1 + 0.01 * y as f32, 0.2, 1.0]
    });
    // Valid images of every pixel layout the loader must take.
    write("rgb8.png", &rgb8);
    write("rgb16.png", &small_png(16, 16, PngKind::Rgb16));
    write("grey8.png", &small_png(16, 16, PngKind::Grey8));
    write("grey16.png", &small_png(16, 16, PngKind::Grey16));
    write("grey-alpha8.png", &small_png(16, 16, PngKind::GreyAlpha8));
    write("rgb.jpg", &jpeg);
    write("grey.jpg", &small_jpeg(32, 32, true));
    write("jpeg-named.png", &jpeg); // a JPEG under a .png name: decoded by content
    write("env.exr", &env);
    // Truncated files: half of each.
    write("truncated.png", &rgb8[..rgb8.len() / 2]);
    write("truncated.jpg", &jpeg[..jpeg.len() / 2]);
    write("truncated.exr", &env[..env.len() / 2]);
    // Not images at all.
    write("not-an-image.png", b"this is a text file, not a PNG\n");
    write("not-an-exr.exr", b"this is a text file, not an EXR\n");
    // Headers that claim what would take gigabytes (decompression bombs): refused from the header.
    write("bomb-100000.png", &png_bomb(100_000, 100_000));
    write("bomb-65535.jpg", &jpeg_claiming(65_535, 65_535));
    write("bomb-100000.exr", &exr_claiming(100_000, 100_000));
    // Environment maps with texels that are not radiance.
    let bad = |v: f32| {
        small_exr(8, 4, move |x, y| {
            if (x, y) == (5, 2) {
                [0.2, v, 0.2, 1.0]
            } else {
                [0.2, 0.2, 0.2, 1.0]
            }
        })
    };
    write("env-nan.exr", &bad(f32::NAN));
    write("env-inf.exr", &bad(f32::INFINITY));
    write("env-negative.exr", &bad(-0.5));
}
