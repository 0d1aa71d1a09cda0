//! Build script: when the `sim` feature is on, check that MuJoCo 3.17.0 is installed where
//! `.cargo/config.toml` says (`MUJOCO_DYNAMIC_LINK_DIR`, default `.mujoco/lib`) and embed an
//! rpath to it, so `coload` and the test binaries run without `LD_LIBRARY_PATH`. Always: set
//! `COLOAD_GIT_DESCRIBE` (read by `study::code_version`, recorded in every study's
//! `study.json`) to `git describe --always --dirty` of the checkout, or `unknown` without git.

use std::env;
use std::path::{Path, PathBuf};
use std::process::Command;

fn main() {
    println!("cargo::rerun-if-env-changed=MUJOCO_DYNAMIC_LINK_DIR");
    println!("cargo::rerun-if-changed=build.rs");
    git_describe();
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

/// `COLOAD_GIT_DESCRIBE`: the environment's, when set (a build from a tarball can state its
/// version), else `git describe --always --dirty` (a worktree's `.git` file works too), else
/// `unknown`. Reruns when HEAD moves (a commit, a checkout) or a source file changes (the
/// `-dirty` mark); only paths that exist are watched, as a missing one reruns every build.
fn git_describe() {
    println!("cargo::rerun-if-env-changed=COLOAD_GIT_DESCRIBE");
    let describe = env::var("COLOAD_GIT_DESCRIBE").ok().filter(|s| !s.is_empty()).or_else(|| {
        let root = PathBuf::from(env::var("CARGO_MANIFEST_DIR").ok()?);
        let git = |args: &[&str]| -> Option<String> {
            let o = Command::new("git").arg("-C").arg(&root).args(args).output().ok()?;
            let s = String::from_utf8(o.stdout).ok()?.trim().to_owned();
            (o.status.success() && !s.is_empty()).then_some(s)
        };
        let described = git(&["describe", "--always", "--dirty"])?;
        let mut watch = vec![git(&["rev-parse", "--git-path", "HEAD"]), git(&["rev-parse", "--git-path", "packed-refs"])];
        if let Some(head_ref) = git(&["symbolic-ref", "-q", "HEAD"]) {
            watch.push(git(&["rev-parse", "--git-path", &head_ref]));
        }
        let sources = ["src", "Cargo.toml", "Cargo.lock"].map(|p| Some(root.join(p).to_string_lossy().into_owned()));
        for p in watch.into_iter().chain(sources).flatten() {
            let p = if Path::new(&p).is_absolute() { PathBuf::from(p) } else { root.join(p) };
            if p.exists() {
                println!("cargo::rerun-if-changed={}", p.display());
            }
        }
        Some(described)
    });
    println!("cargo::rustc-env=COLOAD_GIT_DESCRIBE={}", describe.as_deref().unwrap_or("unknown"));
}
