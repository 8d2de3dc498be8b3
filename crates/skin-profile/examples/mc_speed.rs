//! How fast the Monte Carlo solver converges on the presets: per preset, the time to trace N
//! photons per channel (diffuse incidence) and the relative statistical error of Rd it reaches.
//! `cargo run --release -p skin-profile --example mc_speed -- [photons per channel, default 65536]`

use skin_profile::mc::{solve, Incidence, McConfig};
use skin_profile::mc_data::preset_layers;

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let photons: u64 = match std::env::args().nth(1) {
        Some(p) => p.parse()?,
        None => 1 << 16,
    };
    println!(
        "{} threads; {photons} photons per channel, diffuse incidence",
        rayon::current_num_threads()
    );
    println!("| preset | time (3 channels) | Rd (R, G, B) | relative error of Rd (R, G, B) |");
    println!("|---|---|---|---|");
    for (name, layers) in preset_layers() {
        let t0 = std::time::Instant::now();
        let p = solve(&layers, &McConfig::new(photons, Incidence::Diffuse))?;
        let secs = t0.elapsed().as_secs_f64();
        let rel: Vec<String> = (0..3)
            .map(|c| format!("{:.2} %", 100.0 * p.rd_err[c] / p.rd[c]))
            .collect();
        println!(
            "| {name} | {secs:.2} s | {:.4}, {:.4}, {:.4} | {} |",
            p.rd[0],
            p.rd[1],
            p.rd[2],
            rel.join(", ")
        );
    }
    Ok(())
}
