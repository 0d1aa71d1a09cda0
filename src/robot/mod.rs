//! Native kinematics and dynamics of serial arms and the held object (no MuJoCo calls at run
//! time). Built once from a loaded MuJoCo model's arrays (`sim/native.rs`), so that studies can
//! give the controller's model deliberate errors while MuJoCo stays the truth.
//!
//! Conventions (as everywhere in the crate): twists `[linear; angular]`, wrenches
//! `[force; moment]`, world frame, SI units; quaternions are MuJoCo's `(w, x, y, z)`.
//!
//! - [`math`]: poses, SO(3) exp/log, the SE(3) pose error.
//! - `model`: the arm (a serial chain of rigid links with hinge/slide joints) and its
//!   per-evaluation workspace [`model::ArmState`].
//! - `kinematics`: forward kinematics, point Jacobians, `Jdot qdot`.
//! - `dynamics`: RNEA inverse dynamics and the CRBA mass matrix.
//! - `object`: the held rigid object and its Newton-Euler wrench.
//! - `ik`: damped least-squares inverse kinematics.
//! - [`closed_chain`]: each arm's `q, qdot, qddot` from the object's motion and the grasps.
//! - [`control`]: the control law: object-level SE(3) feedback and each arm's joint
//!   acceleration (null-space damping and joint-limit avoidance for redundant arms).

pub(crate) mod closed_chain;
pub mod control;
pub(crate) mod dynamics;
pub(crate) mod error;
pub(crate) mod ik;
pub(crate) mod kinematics;
pub(crate) mod lu;
pub mod math;
pub(crate) mod model;
pub(crate) mod object;

pub use error::RobotError;
pub use closed_chain::{ArmMotion, ClosedChainOptions, arm_motion, closed_chain};
pub use ik::{IkOptions, IkSolution};
pub use math::Pose;
pub use model::{Arm, ArmState, Joint, JointKind, Link, TaskSpace};
pub use object::{ObjectKind, PlanarMotion, RigidMotion, RigidObject};
