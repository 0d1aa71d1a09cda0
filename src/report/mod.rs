//! Reports for people: plain-text tables (and, later, comparison plots), and the summary of a
//! run with the accumulators that build it.

pub mod accumulate;
pub mod study;
pub mod summary;
pub mod table;
pub mod warnings;

pub use table::distribution_table;
