//! Seeded random draws of an experiment (`seed`): the same seed gives the same numbers, bit for
//! bit, on any machine. The generator is ChaCha8 (`rand_chacha`) seeded by
//! `SeedableRng::seed_from_u64`, whose output `rand_core` specifies as portable (a change is a
//! breaking change of the crate); the floating-point draws below are built from its `u64`s by
//! this module alone (no library distribution whose algorithm could change).
//!
//! Every use has its own ChaCha stream ([`Stream`]), so that, e.g., the number of random
//! waypoints does not change the payload perturbation drawn from the same seed.

use nalgebra::Vector3;
use rand_chacha::ChaCha8Rng;
use rand_chacha::rand_core::{Rng, SeedableRng};

/// Which quantity the numbers are for; each has its own ChaCha stream.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Stream {
    /// `trajectory: {type: random_waypoints}`.
    Waypoints = 1,
    /// `object.perturb`.
    Payload = 2,
}

/// A seeded source of uniform numbers, balls and directions.
#[derive(Debug, Clone)]
pub struct Draws(ChaCha8Rng);

impl Draws {
    /// The draws of `stream` from `seed`.
    pub fn new(seed: u64, stream: Stream) -> Draws {
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        rng.set_stream(stream as u64);
        Draws(rng)
    }

    /// Uniform on `[0, 1)`: the top 53 bits of the next `u64` times `2^-53`.
    pub fn unit(&mut self) -> f64 {
        (self.0.next_u64() >> 11) as f64 * (1.0 / (1u64 << 53) as f64)
    }

    /// Uniform on `[-1, 1)`.
    pub fn symmetric(&mut self) -> f64 {
        2.0 * self.unit() - 1.0
    }

    /// Uniform in the unit ball `|v| <= 1` (rejection from the cube `[-1, 1)^3`; on average
    /// 1.91 tries of three numbers).
    pub fn in_unit_ball(&mut self) -> Vector3<f64> {
        loop {
            let v = Vector3::new(self.symmetric(), self.symmetric(), self.symmetric());
            if v.norm_squared() <= 1.0 {
                return v;
            }
        }
    }

    /// A direction uniform on the unit sphere (a point of the unit ball, normalised; points
    /// within 1e-3 of the centre are drawn again so that the normalisation is well conditioned).
    pub fn direction(&mut self) -> Vector3<f64> {
        loop {
            let v = self.in_unit_ball();
            let n = v.norm();
            if n > 1e-3 {
                return v / n;
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn draws_stay_in_their_ranges_and_streams_differ() {
        let mut d = Draws::new(3, Stream::Waypoints);
        for _ in 0..10_000 {
            let u = d.unit();
            assert!((0.0..1.0).contains(&u));
            assert!(d.in_unit_ball().norm() <= 1.0);
            assert!((d.direction().norm() - 1.0).abs() < 1e-15);
        }
        let a: Vec<f64> = (0..4).map(|_| Draws::new(3, Stream::Waypoints).unit()).collect();
        assert!(a.windows(2).all(|w| w[0] == w[1]), "the same seed and stream repeat");
        assert_ne!(Draws::new(3, Stream::Waypoints).unit(), Draws::new(3, Stream::Payload).unit());
        assert_ne!(Draws::new(3, Stream::Waypoints).unit(), Draws::new(4, Stream::Waypoints).unit());
    }

    #[test]
    fn the_ball_is_filled_uniformly() {
        // Uniform in the ball: the fraction inside radius 1/2 is 1/8; a coordinate's mean is 0
        // and its variance 1/5. 40,000 draws: standard errors 0.0017, 0.0022 and 0.0009.
        let mut d = Draws::new(11, Stream::Payload);
        let n = 40_000;
        let pts: Vec<Vector3<f64>> = (0..n).map(|_| d.in_unit_ball()).collect();
        let inner = pts.iter().filter(|p| p.norm() < 0.5).count() as f64 / n as f64;
        let mean = pts.iter().map(|p| p.x).sum::<f64>() / n as f64;
        let var = pts.iter().map(|p| p.z * p.z).sum::<f64>() / n as f64;
        assert!((inner - 0.125).abs() < 0.007, "{inner}");
        assert!(mean.abs() < 0.01, "{mean}");
        assert!((var - 0.2).abs() < 0.004, "{var}");
    }
}
