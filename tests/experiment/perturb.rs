//! `object.perturb`: the controller's payload belief drawn from the seed. The same seed gives
//! the same belief bit for bit (pinned), different seeds differ, every draw lies within its
//! bounds, and the inertia stays physically valid (positive definite, principal moments that
//! satisfy the triangle inequality; invalid draws are drawn again, and a base on which no
//! draw is valid is refused).

use std::path::Path;

use coload::experiment::Experiment;
use coload::experiment::{MAX_INERTIA_DRAWS, Payload, PerturbError, PerturbSpec, perturb};
use nalgebra::{Matrix3, SymmetricEigen, Vector3};

/// A box-like payload with a tilted principal frame and an off-centre centre of mass.
fn base() -> Payload {
    let q = coload::robot::math::so3_exp(&Vector3::new(0.2, -0.4, 0.7));
    let inertia = q * Matrix3::from_diagonal(&Vector3::new(0.02, 0.03, 0.04)) * q.transpose();
    Payload { mass: 2.0, com: Vector3::new(0.01, -0.02, 0.005), inertia: (inertia + inertia.transpose()) * 0.5 }
}

const SPEC: PerturbSpec = PerturbSpec { mass: 0.1, com: 0.01, inertia: 0.2 };

/// The principal moments of `i` (ascending).
fn moments(i: &Matrix3<f64>) -> [f64; 3] {
    let mut l: Vec<f64> = SymmetricEigen::new(*i).eigenvalues.iter().copied().collect();
    l.sort_by(f64::total_cmp);
    [l[0], l[1], l[2]]
}

#[test]
fn the_same_seed_gives_the_same_belief_bit_for_bit() {
    let a = perturb(&base(), &SPEC, 5).unwrap();
    let b = perturb(&base(), &SPEC, 5).unwrap();
    assert_eq!(a.mass.to_bits(), b.mass.to_bits());
    assert_eq!(a.com.map(f64::to_bits), b.com.map(f64::to_bits));
    assert_eq!(a.inertia.map(f64::to_bits), b.inertia.map(f64::to_bits));
    // Pinned (seed 5): mass and centre of mass are IEEE arithmetic on the draws alone, the same
    // on every machine; the moments go through an eigendecomposition, compared to 1e-15.
    assert_eq!(a.mass, 2.1952417519253644);
    assert_eq!(a.com.as_slice(), [0.016913092975268378, -0.025108062779140614, 0.006163665076428939]);
    let want = [0.020662212986619983, 0.026826702994245853, 0.04673350463452564];
    for (x, w) in moments(&a.inertia).iter().zip(want) {
        assert!((x - w).abs() < 1e-15, "{x} vs {w}");
    }
    let c = perturb(&base(), &SPEC, 6).unwrap();
    assert!(a.mass != c.mass && a.com != c.com && (a.inertia - c.inertia).norm() > 1e-6);
}

#[test]
fn every_draw_lies_within_its_bounds_and_the_inertia_stays_physical() {
    let b = base();
    let eig = SymmetricEigen::new(b.inertia);
    let q = eig.eigenvectors;
    let (mut mass_reach, mut com_reach): (f64, f64) = (0.0, 0.0);
    for seed in 0..500 {
        let p = perturb(&b, &SPEC, seed).unwrap();
        let rel = p.mass / b.mass - 1.0;
        assert!(rel.abs() <= SPEC.mass, "seed {seed}: mass {}", p.mass);
        let d = (p.com - b.com).norm();
        assert!(d <= SPEC.com * (1.0 + 1e-12), "seed {seed}: com moved {d} m");
        mass_reach = mass_reach.max(rel.abs() / SPEC.mass);
        com_reach = com_reach.max(d / SPEC.com);
        // The principal axes are kept: Q^T I' Q is diagonal, each moment within its bound.
        let r = q.transpose() * p.inertia * q;
        let off = r[(0, 1)].abs() + r[(0, 2)].abs() + r[(1, 2)].abs();
        assert!(off < 1e-15, "seed {seed}: the principal axes turned ({off:e})");
        let l = moments(&p.inertia);
        assert!(l[0] > 0.0, "seed {seed}: not positive definite: {l:?}");
        for i in 0..3 {
            let (x, x0) = (r[(i, i)], eig.eigenvalues[i]);
            assert!((x / x0 - 1.0).abs() <= SPEC.inertia * (1.0 + 1e-12), "seed {seed}: moment {i} {x} from {x0}");
        }
        assert!(l[0] + l[1] >= l[2], "seed {seed}: {l:?} breaks the triangle inequality");
        assert!(p.inertia == p.inertia.transpose());
    }
    assert!(mass_reach > 0.99 && com_reach > 0.95, "{mass_reach} {com_reach}");
    // Bounds of 0 leave each quantity exactly as it was.
    let same = perturb(&b, &PerturbSpec::default(), 3).unwrap();
    assert_eq!(same, b);
}

#[test]
fn draws_that_break_the_triangle_inequality_are_drawn_again() {
    // A thin plate: l3 = l1 + l2 exactly, so about half of all draws break the inequality.
    let plate = Payload { mass: 1.0, com: Vector3::zeros(), inertia: Matrix3::from_diagonal(&Vector3::new(0.01, 0.02, 0.03)) };
    let spec = PerturbSpec { mass: 0.0, com: 0.0, inertia: 0.5 };
    for seed in 0..300 {
        let l = moments(&perturb(&plate, &spec, seed).unwrap().inertia);
        assert!(l[0] + l[1] >= l[2] && l.iter().all(|x| *x > 0.0), "seed {seed}: {l:?}");
    }
    // A base no draw can fix (not a rigid body's inertia) is refused, naming the moments.
    let bad = Payload { inertia: Matrix3::from_diagonal(&Vector3::new(1.0, 1.0, 3.0)), ..plate };
    let e = perturb(&bad, &PerturbSpec { inertia: 0.1, ..spec }, 0).unwrap_err();
    assert!(matches!(e, PerturbError::Inertia { draws: MAX_INERTIA_DRAWS, .. }), "{e:?}");
    assert!(e.to_string().contains("triangle inequality") && e.to_string().contains("smaller bound"), "{e}");
}

#[test]
fn the_bounds_are_checked_when_the_experiment_is_read() {
    let text = |p: &str| format!("name: p\nscene: s.xml\nduration: 1\nobject:\n  perturb: {p}\n");
    let e = Experiment::parse(Path::new("p.yaml"), text("{mass: 0.1, com: 0.01, inertia: 0.1}")).unwrap();
    assert_eq!(e.spec.object.perturb, Some(PerturbSpec { mass: 0.1, com: 0.01, inertia: 0.1 }));
    // Every key is optional.
    let e = Experiment::parse(Path::new("p.yaml"), text("{com: 0.02}")).unwrap();
    assert_eq!(e.spec.object.perturb, Some(PerturbSpec { mass: 0.0, com: 0.02, inertia: 0.0 }));
    for (p, field, words) in [
        ("{mass: 1}", "object.perturb.mass", "within [0, 1)"),
        ("{inertia: -0.1}", "object.perturb.inertia", "within [0, 1)"),
        ("{com: -0.01}", "object.perturb.com", "zero or more"),
        ("{com: .inf}", "object.perturb.com", "finite"),
        ("{size: 1}", "object.perturb.size", "unknown field `size`, expected one of `mass`, `com`, `inertia`"),
        ("{mass: lots}", "object.perturb.mass", "a number (relative, in [0, 1))"),
    ] {
        let err = Experiment::parse(Path::new("p.yaml"), text(p)).unwrap_err();
        assert_eq!(err.field(), Some(field), "{p}: {err}");
        assert!(err.to_string().starts_with("p.yaml:5:"), "{p}: {err}");
        assert!(err.to_string().contains(words), "{p}: {err}");
    }
}
