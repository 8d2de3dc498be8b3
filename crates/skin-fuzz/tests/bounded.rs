//! The bounded fuzz run of CI: a fixed number of mutated cases per target, from a fixed seed, so a
//! run is reproducible; any panic fails the test and is saved (input and message) under
//! `target/tmp/fuzz-crashes`. `SKIN_FUZZ_CASES` overrides the count. The long run is the `skin-fuzz`
//! binary (README).

use skin_fuzz::{corpus_dir, save_crashes, Fuzzer, Limit, Target};

/// Cases per run: about 30 s on the 2-core test machine in the test profile (see the README).
const CASES: u64 = 1_000_000;

#[test]
fn mutated_corpus_inputs_get_errors_never_panics() {
    let cases = std::env::var("SKIN_FUZZ_CASES")
        .ok()
        .and_then(|v| v.parse().ok())
        .unwrap_or(CASES);
    let mut fuzzer = Fuzzer::new(&corpus_dir(), 0x5EED, &[]).expect("read tests/corpus");
    let counts = fuzzer.seed_counts();
    for t in Target::ALL {
        let n = counts.iter().find(|(c, _)| *c == t).map_or(0, |c| c.1);
        assert!(n >= 3, "only {n} seeds for {}", t.name());
    }
    let (stats, crashes) = fuzzer.run(Limit::Cases(cases), |_| {});
    eprintln!(
        "fuzz: {} cases in {:.1} s ({:.0}/s): {} accepted, {} refused, {} crashes, {} slow (> 2 s); \
         seeds {counts:?}",
        stats.cases,
        stats.elapsed.as_secs_f64(),
        stats.cases as f64 / stats.elapsed.as_secs_f64(),
        stats.accepted,
        stats.refused,
        stats.crashes,
        stats.slow
    );
    if !crashes.is_empty() {
        let dir = std::path::Path::new(env!("CARGO_TARGET_TMPDIR")).join("fuzz-crashes");
        let saved = save_crashes(&dir, &crashes).expect("save the crashing inputs");
        let list: Vec<String> = crashes
            .iter()
            .zip(&saved)
            .map(|(c, p)| format!("{} ({}): {}", p.display(), c.target.name(), c.message))
            .collect();
        panic!("{} crashes:\n{}", crashes.len(), list.join("\n"));
    }
    // Most mutations are refused, and some still parse: both paths ran.
    assert!(
        stats.refused > stats.cases / 10 && stats.accepted > 0,
        "{stats:?}"
    );
}

/// The harness sees a panic: a runner that panics on inputs holding a `#` (every scene seed has a
/// comment) is reported, with its message and input, and the run goes on.
#[test]
fn a_panicking_target_is_reported_as_a_crash_with_its_input() {
    let mut fuzzer = Fuzzer::new(&corpus_dir(), 7, &[Target::Scene]).unwrap();
    let (stats, crashes) = fuzzer.run_with(
        Limit::Cases(200),
        |_, input, _| {
            if input.contains(&b'#') {
                panic!("boom: a # in the input");
            }
            Err("refused".into())
        },
        |_| {},
    );
    assert_eq!(stats.cases, 200);
    assert!(
        stats.crashes > 0 && stats.crashes as usize == crashes.len(),
        "{stats:?}"
    );
    assert_eq!(stats.crashes + stats.refused, 200);
    for c in &crashes {
        assert!(
            c.input.contains(&b'#') && c.message.contains("boom: a # in the input"),
            "{c:?}"
        );
    }
}
