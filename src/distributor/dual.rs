//! STUB: `dual` (to be written).

use nalgebra::{DefaultAllocator, DimName, allocator::Allocator};

use super::reduced::Reduced;
use super::solution::ReducedSolution;
use super::status::{Settings, Status};

/// STUB.
pub fn dual<D: DimName>(r: &Reduced<D>, _settings: &Settings) -> ReducedSolution<D>
where
    DefaultAllocator: Allocator<D, D> + Allocator<D>,
{
    let _ = r;
    let mut s = ReducedSolution::optimal(Vec::new());
    s.status = Status::IterationLimit;
    s
}
