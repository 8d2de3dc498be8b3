//! Writes the corpus's generated million-vertex mesh (or any vertex count) to a file, to try it by
//! hand: `cargo run -p skin-fuzz --example soup_obj -- 1000000 million.obj`.

fn main() {
    let mut args = std::env::args().skip(1);
    let (Some(n), Some(path)) = (args.next().and_then(|s| s.parse::<u32>().ok()), args.next())
    else {
        eprintln!("usage: soup_obj VERTICES OUT.obj");
        std::process::exit(2);
    };
    skin_io::write_atomic(&path, &skin_fuzz::generate::triangle_soup_obj(n.max(3))).unwrap();
    println!("wrote {path}: at least {n} vertices");
}
