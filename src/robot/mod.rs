//! Native kinematics and dynamics of serial arms and the held object (no MuJoCo calls at run
//! time). Built once from a loaded MuJoCo model's arrays (`sim/native.rs`), so that studies can
//! give the controller's model deliberate errors while MuJoCo stays the truth.

pub mod closed_chain;
pub mod dynamics;
pub mod ik;
pub mod kinematics;
pub mod model;
pub mod object;
