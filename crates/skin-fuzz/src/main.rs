//! `skin-fuzz`: the long fuzz run (the bounded one is `tests/bounded.rs`). See the crate README.
//!
//! ```sh
//! cargo run --release -p skin-fuzz -- --seconds 3600            # an hour, all targets
//! cargo run --release -p skin-fuzz -- --cases 1000000 --target obj --seed 7
//! ```
//! Crashing inputs are written to `--crashes DIR` (default `target/fuzz-crashes`), one `.bin`
//! with its panic message in a `.txt`; the exit status is 1 if there was any.

use std::path::PathBuf;
use std::process::ExitCode;
use std::time::Duration;

use skin_fuzz::{corpus_dir, save_crashes, Fuzzer, Limit, Target};

fn usage() -> ExitCode {
    eprintln!(
        "usage: skin-fuzz [--seconds S | --cases N] [--seed N] [--target scene|obj|texture|exr|layers]... \
         [--corpus DIR] [--crashes DIR]"
    );
    ExitCode::from(2)
}

fn main() -> ExitCode {
    let mut limit = Limit::Time(Duration::from_secs(60));
    let mut seed = 1u64;
    let mut targets = Vec::new();
    let mut corpus = corpus_dir();
    let mut crash_dir = PathBuf::from("target/fuzz-crashes");
    let mut args = std::env::args().skip(1);
    while let Some(flag) = args.next() {
        let Some(value) = args.next() else {
            eprintln!("error: {flag} needs a value");
            return usage();
        };
        let number = |v: &str| {
            v.parse::<u64>()
                .map_err(|_| format!("{flag} {v}: not a number"))
        };
        let parsed = match flag.as_str() {
            "--seconds" => number(&value).map(|s| limit = Limit::Time(Duration::from_secs(s))),
            "--cases" => number(&value).map(|n| limit = Limit::Cases(n)),
            "--seed" => number(&value).map(|n| seed = n),
            "--target" => Target::parse(&value)
                .map(|t| targets.push(t))
                .ok_or(format!(
                    "--target {value}: not one of scene, obj, texture, exr, layers"
                )),
            "--corpus" => {
                corpus = PathBuf::from(&value);
                Ok(())
            }
            "--crashes" => {
                crash_dir = PathBuf::from(&value);
                Ok(())
            }
            _ => Err(format!("unknown flag {flag}")),
        };
        if let Err(e) = parsed {
            eprintln!("error: {e}");
            return usage();
        }
    }
    let mut fuzzer = match Fuzzer::new(&corpus, seed, &targets) {
        Ok(f) => f,
        Err(e) => {
            eprintln!("error: corpus {}: {e}", corpus.display());
            return ExitCode::FAILURE;
        }
    };
    eprintln!(
        "skin-fuzz: seed {seed}, seeds per target {:?}",
        fuzzer.seed_counts()
    );
    let (stats, crashes) = fuzzer.run(limit, |s| {
        eprint!(
            "\rskin-fuzz: {} cases in {:.0} s ({} accepted, {} refused, {} crashes, {} slow)   ",
            s.cases,
            s.elapsed.as_secs_f64(),
            s.accepted,
            s.refused,
            s.crashes,
            s.slow
        );
    });
    eprintln!(
        "\rskin-fuzz: {} cases in {:.1} s ({:.0}/s): {} accepted, {} refused, {} crashes, {} slow; per target {:?}",
        stats.cases,
        stats.elapsed.as_secs_f64(),
        stats.cases as f64 / stats.elapsed.as_secs_f64().max(1e-9),
        stats.accepted,
        stats.refused,
        stats.crashes,
        stats.slow,
        stats.per_target
    );
    if crashes.is_empty() {
        return ExitCode::SUCCESS;
    }
    match save_crashes(&crash_dir, &crashes) {
        Ok(paths) => {
            for (c, p) in crashes.iter().zip(paths) {
                eprintln!(
                    "crash: {} ({}): {}",
                    p.display(),
                    c.target.name(),
                    c.message
                );
            }
        }
        Err(e) => eprintln!("error: cannot save crashes to {}: {e}", crash_dir.display()),
    }
    ExitCode::FAILURE
}
