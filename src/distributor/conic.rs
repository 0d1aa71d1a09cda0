//! STUB: `socp` (to be written).

use nalgebra::{DefaultAllocator, DimName, allocator::Allocator};

use super::problem::Problem;
use super::reduced::Reduced;
use super::solution::ReducedSolution;
use super::status::{Settings, Status};

/// STUB.
pub fn socp<D: DimName>(_problem: &Problem, _r: &Reduced<D>, _settings: &Settings) -> ReducedSolution<D>
where
    DefaultAllocator: Allocator<D, D> + Allocator<D>,
{
    let mut s = ReducedSolution::optimal(Vec::new());
    s.status = Status::IterationLimit;
    s
}
