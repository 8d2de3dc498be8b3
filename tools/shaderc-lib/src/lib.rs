//! Empty: this crate exists only so that cargo builds `shaderc-sys` from source (see Cargo.toml).
