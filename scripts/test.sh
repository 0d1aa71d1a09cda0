#!/usr/bin/env bash
# The whole test suite from a fresh clone: installs MuJoCo 3.17.0 if missing, then runs the pure
# mathematics without MuJoCo (--no-default-features) and everything with it.
set -euo pipefail
cd "$(dirname "${BASH_SOURCE[0]}")/.."
scripts/install_mujoco.sh
# The independent MCAP reader (Python's mcap + jsonschema) used by the recording tests.
scripts/install_pytools.sh
cargo build --locked --no-default-features --lib   # the pure library alone: no MuJoCo, no CLI crates
cargo test --locked --no-default-features --features cli
cargo test --locked
# The section timer of the ring bench (off in every other build): its own unit tests.
cargo test --locked --lib --features section-timing sim::run::sections
