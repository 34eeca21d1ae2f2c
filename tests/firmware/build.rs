//! Puts memory.x where cortex-m-rt's link.x looks for it (the linker search path).

use std::{env, fs, path::PathBuf};

fn main() {
    let out = PathBuf::from(env::var_os("OUT_DIR").expect("cargo sets OUT_DIR"));
    fs::copy("memory.x", out.join("memory.x")).expect("memory.x is next to build.rs");
    // cortex-m-rt's `device` feature includes device.x, where a device crate names its
    // interrupt handlers; these images name none (each main.rs points them all at
    // DefaultHandler).
    fs::write(out.join("device.x"), "/* No device interrupt handlers (each image's main.rs). */\n")
        .expect("OUT_DIR is writable");
    println!("cargo:rustc-link-search={}", out.display());
    println!("cargo:rerun-if-changed=memory.x");
    println!("cargo:rerun-if-changed=build.rs");
    // The vectors are embedded with include_bytes!; rebuild when they change.
    println!("cargo:rerun-if-changed=vectors");
}
