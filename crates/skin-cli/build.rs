//! Passes the build profile to `skin bench`'s header: cargo sets `PROFILE` ("debug" or "release")
//! and `OPT_LEVEL` for build scripts only, so they are forwarded as compile-time variables.
fn main() {
    for key in ["PROFILE", "OPT_LEVEL"] {
        let value = std::env::var(key).unwrap_or_else(|_| "unknown".into());
        println!("cargo:rustc-env=SKIN_BUILD_{key}={value}");
    }
    println!("cargo:rerun-if-changed=build.rs");
}
