//! What every `skin` CLI test does: run the `skin` binary cargo built for the tests, check how it
//! exited (the panic message shows both streams), read its JSON, and make a fresh folder for the
//! files it writes. Each test file takes this with `mod common;` and uses a part of it.
#![allow(dead_code)]

use std::ffi::OsStr;
use std::path::{Path, PathBuf};
use std::process::{Command, Output};

use serde_json::Value;

/// The metrics `skin compare --json` reports for two images.
pub const COMPARE_METRICS: [&str; 6] = [
    "rmse",
    "mean_relative_error",
    "max_error",
    "p99_error",
    "flip_mean",
    "flip_p99",
];

/// `skin args`, its output captured.
pub fn skin(args: &[&str]) -> Output {
    skin_with_env(args, &[])
}

/// `skin args` with the environment variables `env` set, its output captured.
pub fn skin_with_env(args: &[&str], env: &[(&str, &OsStr)]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_skin"))
        .args(args)
        .envs(env.iter().copied())
        .output()
        .expect("run skin")
}

/// A finished `skin` run's streams as text.
pub struct Ran {
    pub stdout: String,
    pub stderr: String,
}

/// Asserts that `out` exited with success (the message names `args` and shows both streams) and
/// returns its streams.
pub fn succeeded(args: &[&str], out: &Output) -> Ran {
    let (stdout, stderr) = streams(out);
    assert!(
        out.status.success(),
        "skin {} failed ({}):\n{stdout}\n{stderr}",
        args.join(" "),
        out.status
    );
    Ran { stdout, stderr }
}

/// `skin args`, asserted to succeed; its streams.
pub fn ok(args: &[&str]) -> Ran {
    succeeded(args, &skin(args))
}

/// `skin args` with `env` set, asserted to succeed; its streams.
pub fn ok_with_env(args: &[&str], env: &[(&str, &OsStr)]) -> Ran {
    succeeded(args, &skin_with_env(args, env))
}

/// `skin args`, asserted to succeed; its stdout parsed as one JSON value.
pub fn ok_json(args: &[&str]) -> Value {
    let ran = ok(args);
    serde_json::from_str(&ran.stdout).unwrap_or_else(|e| {
        panic!(
            "skin {}: stdout is not JSON ({e}): {}",
            args.join(" "),
            ran.stdout
        )
    })
}

/// `skin args`, asserted to fail cleanly: a nonzero exit code, not a signal, and no panic (bad
/// input gets an error message, never a panic); its stderr.
pub fn fails(args: &[&str]) -> String {
    let out = skin(args);
    let (stdout, stderr) = streams(&out);
    let cmd = args.join(" ");
    assert!(
        out.status.code().is_some_and(|c| c != 0),
        "skin {cmd} should fail with an exit code ({}):\n{stdout}\n{stderr}",
        out.status
    );
    assert!(
        !stderr.contains("panicked"),
        "skin {cmd} panicked:\n{stderr}"
    );
    stderr
}

/// The JSON file at `path`.
pub fn read_json(path: &Path) -> Value {
    let text = std::fs::read_to_string(path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    serde_json::from_str(&text).unwrap_or_else(|e| panic!("{}: not JSON ({e})", path.display()))
}

/// `v[key]` as a number (panics naming the key and the value otherwise).
pub fn num(v: &Value, key: &str) -> f64 {
    v[key]
        .as_f64()
        .unwrap_or_else(|| panic!("{key} is not a number in {v}"))
}

/// A new empty folder `skin-cli-{tag}-{pid}` in the temporary folder (one left by an earlier run
/// of the same process id is removed first). Tags must differ between the tests of one file.
pub fn temp_dir(tag: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("skin-cli-{tag}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap_or_else(|e| panic!("{}: {e}", dir.display()));
    dir
}

/// `path` as a `&str` argument.
pub fn arg(path: &Path) -> &str {
    path.to_str().expect("temporary paths are UTF-8")
}

fn streams(out: &Output) -> (String, String) {
    (
        String::from_utf8_lossy(&out.stdout).into_owned(),
        String::from_utf8_lossy(&out.stderr).into_owned(),
    )
}
