//! The report's figures, one file each: per-arm power against time ([`power`]), the energy
//! cost of the caps against their tightness ([`energy`]), solver time by method
//! ([`solver`]), tracking and wrench agreement against model error ([`belief`]).

pub mod belief;
pub mod energy;
pub mod power;
pub mod solver;
