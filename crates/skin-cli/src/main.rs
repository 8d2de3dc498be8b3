//! The `skin` command line: one module per subcommand (`cmd_<name>.rs`). To add a subcommand,
//! add a module, a variant to [`Command`] and a match arm in `main`.

use clap::{Parser, Subcommand};

mod cmd_accuracy;
mod cmd_bench;
mod cmd_bench_accuracy;
mod cmd_compare;
mod cmd_profile;
mod cmd_proof;
mod cmd_render;
mod cmd_soak;
mod cmd_view;
mod render_reference;

#[derive(Parser)]
#[command(name = "skin", version, about = "Real-time skin rendering tools")]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
    /// Diffusion profile of a material or layer stack, and its sum-of-Gaussians fit.
    Profile(cmd_profile::Args),
    /// Proof frame: textured sphere, separable blur, composite through the render graph; GPU times.
    Proof(cmd_proof::Args),
    /// Render a scene (default: the Lee Perry-Smith head scan in assets/) to a linear EXR.
    Render(cmd_render::Args),
    /// Compare a render with a reference: RMSE, relative, max and 99th-percentile error, FLIP.
    Compare(cmd_compare::Args),
    /// Accuracy table: real-time variants against the brute-force reference, with GPU times.
    Accuracy(cmd_accuracy::Args),
    /// Benchmark: fps over resolution x lighting configurations, per-pass GPU times, floors.
    Bench(cmd_bench::Args),
    /// Soak: N frames through the per-frame API (moving camera, deforming mesh); fails if host
    /// or device memory, live objects or frame time grow after the warm-up.
    Soak(cmd_soak::Args),
    /// Look at it: the renderer in a window; mouse and keys change the view (--help lists them).
    View(cmd_view::Args),
}

fn main() -> std::process::ExitCode {
    let result = match Cli::parse().command {
        Command::Profile(args) => cmd_profile::run(args),
        Command::Proof(args) => cmd_proof::run(args),
        Command::Render(args) => cmd_render::run(args),
        Command::Compare(args) => cmd_compare::run(args),
        Command::Bench(args) => cmd_bench::run(args),
        Command::Accuracy(args) => cmd_accuracy::run(args),
        Command::Soak(args) => cmd_soak::run(args),
        Command::View(args) => cmd_view::run(args),
    };
    match result {
        Ok(()) => std::process::ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("error: {}", error_chain(&e));
            std::process::ExitCode::FAILURE
        }
    }
}

/// The error and its causes, `a: b: c`, leaving out a cause whose text the message already holds
/// (most error types here print their source in their own message).
fn error_chain(e: &anyhow::Error) -> String {
    let mut text = e.to_string();
    for cause in e.chain().skip(1) {
        let cause = cause.to_string();
        if !text.contains(&cause) {
            text = format!("{text}: {cause}");
        }
    }
    text
}
