//! Build script: when the `sim` feature is on, check that MuJoCo 3.17.0 is installed where
//! `.cargo/config.toml` says (`MUJOCO_DYNAMIC_LINK_DIR`, default `.mujoco/lib`) and embed an
//! rpath to it, so `coload` and the test binaries run without `LD_LIBRARY_PATH`.

use std::env;
use std::path::PathBuf;

fn main() {
    println!("cargo::rerun-if-env-changed=MUJOCO_DYNAMIC_LINK_DIR");
    println!("cargo::rerun-if-changed=build.rs");
    if env::var_os("CARGO_FEATURE_SIM").is_none() {
        return;
    }
    let dir = match env::var("MUJOCO_DYNAMIC_LINK_DIR") {
        Ok(d) => PathBuf::from(d),
        Err(_) => {
            let root = PathBuf::from(env::var("CARGO_MANIFEST_DIR").unwrap_or_default());
            root.join(".mujoco/lib")
        }
    };
    let lib = dir.join("libmujoco.so");
    println!("cargo::rerun-if-changed={}", lib.display());
    if !lib.is_file() {
        panic!(
            "\n\ncoload: MuJoCo 3.17.0 is not installed: {} does not exist.\n\
             Fix: run `scripts/install_mujoco.sh` (downloads the official PyPI wheel and extracts \
             libmujoco into .mujoco/lib/), or build the pure mathematics alone with \
             `cargo build --no-default-features`.\n\n",
            lib.display()
        );
    }
    println!("cargo::rustc-link-arg=-Wl,-rpath,{}", dir.display());
}
