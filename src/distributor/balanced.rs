//! STUB: `balanced` (to be written).

use nalgebra::{DefaultAllocator, DimName, allocator::Allocator};

use super::reduced::Reduced;
use super::solution::ReducedSolution;
use super::status::{Settings, Status};

/// STUB.
pub fn balanced<D: DimName>(r: &Reduced<D>, _settings: &Settings) -> ReducedSolution<D>
where
    DefaultAllocator: Allocator<D, D> + Allocator<D>,
{
    let _ = r;
    let mut s = ReducedSolution::optimal(Vec::new());
    s.status = Status::IterationLimit;
    s
}

/// STUB: `s*`.
pub fn cap_scale<D: DimName>(_r: &Reduced<D>, _settings: &Settings) -> Option<f64>
where
    DefaultAllocator: Allocator<D, D> + Allocator<D>,
{
    None
}
