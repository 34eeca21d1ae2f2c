//! Puts memory.x where cortex-m-rt's link.x looks for it (the linker search path).

use std::{env, fs, path::PathBuf};

fn main() {
    let out = PathBuf::from(env::var_os("OUT_DIR").expect("cargo sets OUT_DIR"));
    fs::copy("memory.x", out.join("memory.x")).expect("memory.x is next to build.rs");
    println!("cargo:rustc-link-search={}", out.display());
    println!("cargo:rerun-if-changed=memory.x");
    println!("cargo:rerun-if-changed=build.rs");
    // The vectors are embedded with include_bytes!; rebuild when they change.
    println!("cargo:rerun-if-changed=vectors");
}
