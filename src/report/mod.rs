//! Reports for people: plain-text tables (and, later, comparison plots).

pub mod summary;
pub mod table;

pub use table::distribution_table;
