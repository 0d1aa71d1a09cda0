//! coload: an evaluation harness for optimal load distribution among N >= 3 cooperating robot
//! arms that rigidly hold one object (Suh et al., see `../shared/paper/THEORY.md`).
//!
//! Conventions everywhere in this API: wrenches `[force; moment]`, twists `[linear; angular]`,
//! world frame, at the object reference point `O`. SI units.
//!
//! - [`distributor`]: the load-distribution mathematics (no MuJoCo).
//! - [`experiment`]: experiment files, trajectories and object feedback (no MuJoCo).
//! - [`norms`]: the error norms (`rel_err`, `worse`, RMS and maximum) of every comparison.
//! - [`record`]: MCAP recording for Foxglove (no MuJoCo).
//! - [`yaml_guard`]: the YAML pre-check of experiment and problem files (depth, tags, anchors,
//!   duplicate keys, one document) and typed parsing that keeps every error's place.
//! - `sim` (feature `sim`): the only code that touches MuJoCo.
//! - `study` (feature `sim`): study files and `coload sweep` (`studies/README.md`).

pub mod distributor;
pub mod experiment;
pub mod norms;
pub mod record;
pub mod report;
pub mod robot;
pub(crate) mod suggest;
pub mod yaml_guard;

#[cfg(feature = "sim")]
pub mod sim;
#[cfg(feature = "sim")]
pub mod study;
