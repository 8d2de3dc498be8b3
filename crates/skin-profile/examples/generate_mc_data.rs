//! Writes the shipped Monte Carlo data without building the renderer (same code as
//! `skin profile --generate-mc-data FILE [--photons N]`):
//! `cargo run --release -p skin-profile --example generate_mc_data -- crates/skin-profile/data/mc-presets.json [photons]`.

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let mut args = std::env::args().skip(1);
    let path = args
        .next()
        .ok_or("usage: generate_mc_data FILE [photons]")?;
    let photons = match args.next() {
        Some(p) => p.parse()?,
        None => skin_profile::mc_data::SHIPPED_PHOTONS,
    };
    let t0 = std::time::Instant::now();
    let data = skin_profile::mc_data::generate(photons, true)?;
    skin_profile::mc_data::write_atomically(
        std::path::Path::new(&path),
        skin_profile::mc_data::to_json(&data).as_bytes(),
    )?;
    println!("wrote {path} in {:.1} s", t0.elapsed().as_secs_f64());
    for p in &data.presets {
        println!(
            "  {:<8} Rd {:.5?} +- {:.5?}",
            p.name, p.profile.rd, p.profile.rd_err
        );
    }
    Ok(())
}
