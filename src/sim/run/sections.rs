//! Where a step's time goes, section by section, inside the run (a benchmark's instrument):
//! with the cargo feature `section-timing`, [`mark`] adds the time since the previous mark (or
//! [`start`]) to that section's total on this thread; without it every function here is empty
//! and compiles to nothing, so the default build pays nothing.
//!
//! `cargo bench --bench ring --features section-timing` prints, per ring, each section's
//! cycles per step and its share of the bare `mj_step` loop's step (timed with the same
//! clock, `benches/ring.rs`). It answers what an instruction count cannot: how long each
//! part takes *between* MuJoCo's steps, with the caches and predictors as MuJoCo leaves them,
//! and how much slower MuJoCo's own `mj_step1` + `mj_step2` run inside the harness than in
//! the bare loop.
//!
//! The clock is the time-stamp counter (`rdtsc`, x86_64: a few ns a read; its unit is the
//! counter's, not the core's cycles, so read the shares, not the counts) and elsewhere
//! `std::time::Instant` (ns). Eleven reads a step add about 1 % to a 3-arm step.

/// The sections of one step, in the order `step.rs` runs them ([`Section::Bare`]: the bench's
/// bare `mj_step`).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Section {
    /// `mj_step1` (positions, velocities, sensors).
    Step1,
    /// The object's measured state and the trajectory's sample.
    Trajectory,
    /// The feedback law (commanded acceleration), the tracking error and its checks.
    Feedback,
    /// The controller's terms (`J_k`, `Jdot_k qdot_k`, `qddot_k`, `C_k`, `w_obj`) and the problem.
    Controller,
    /// MuJoCo's terms for the model comparison, at recorded ticks only.
    OracleTerms,
    /// The distributor.
    Distributor,
    /// Torques to the actuators, cap feasibility and the step's accounting.
    Accounting,
    /// `mj_step2` (actuation, constraints, integration).
    Step2,
    /// The divergence check and MuJoCo's joint-limit rows.
    Limits,
    /// The measurement against MuJoCo and the observer, at recorded ticks only.
    Measure,
    /// One `mj_step` of the bench's bare loop.
    Bare,
}

impl Section {
    /// Every section, in order.
    pub const ALL: [Section; 11] = [
        Section::Step1,
        Section::Trajectory,
        Section::Feedback,
        Section::Controller,
        Section::OracleTerms,
        Section::Distributor,
        Section::Accounting,
        Section::Step2,
        Section::Limits,
        Section::Measure,
        Section::Bare,
    ];

    /// A short name for a table.
    pub fn name(self) -> &'static str {
        match self {
            Section::Step1 => "mj_step1",
            Section::Trajectory => "state + trajectory",
            Section::Feedback => "feedback",
            Section::Controller => "controller",
            Section::OracleTerms => "oracle terms (ticks)",
            Section::Distributor => "distributor",
            Section::Accounting => "torques + accounting",
            Section::Step2 => "mj_step2",
            Section::Limits => "divergence + limits",
            Section::Measure => "measure (ticks)",
            Section::Bare => "bare mj_step",
        }
    }

    /// Whether the section is MuJoCo's own work.
    pub fn is_mujoco(self) -> bool {
        matches!(self, Section::Step1 | Section::Step2 | Section::Bare)
    }
}

/// The totals of every section (clock units, see the module docs), indexed as [`Section::ALL`].
pub type Totals = [u64; Section::ALL.len()];

/// Totals of nothing.
const ZERO: Totals = [0; Section::ALL.len()];

#[cfg(feature = "section-timing")]
mod imp {
    use std::cell::Cell;

    use super::{Section, Totals, ZERO};

    thread_local! {
        static LAST: Cell<u64> = const { Cell::new(0) };
        static TOTALS: Cell<Totals> = const { Cell::new(ZERO) };
    }

    #[inline(always)]
    fn now() -> u64 {
        #[cfg(target_arch = "x86_64")]
        {
            // SAFETY: `rdtsc` has no preconditions on x86_64.
            unsafe { core::arch::x86_64::_rdtsc() }
        }
        #[cfg(not(target_arch = "x86_64"))]
        {
            static ORIGIN: std::sync::OnceLock<std::time::Instant> = std::sync::OnceLock::new();
            ORIGIN.get_or_init(std::time::Instant::now).elapsed().as_nanos() as u64
        }
    }

    #[inline(always)]
    pub fn start() {
        LAST.set(now());
    }

    #[inline(always)]
    pub fn mark(s: Section) {
        let t = now();
        let dt = t.wrapping_sub(LAST.replace(t));
        TOTALS.with(|c| {
            let mut v = c.get();
            v[s as usize] = v[s as usize].wrapping_add(dt);
            c.set(v);
        });
    }

    pub fn take() -> Totals {
        TOTALS.replace(ZERO)
    }
}

#[cfg(not(feature = "section-timing"))]
mod imp {
    use super::{Section, Totals, ZERO};

    #[inline(always)]
    pub fn start() {}

    #[inline(always)]
    pub fn mark(_: Section) {}

    pub fn take() -> Totals {
        ZERO
    }
}

/// Whether this build times sections (the feature `section-timing`).
pub const ENABLED: bool = cfg!(feature = "section-timing");

/// Start a step: the next [`mark`] counts from here.
#[inline(always)]
pub fn start() {
    imp::start();
}

/// The time since the previous mark (or [`start`]) belongs to `s`.
#[inline(always)]
pub fn mark(s: Section) {
    imp::mark(s);
}

/// This thread's totals since the last call, which clears them (all zero without the feature).
pub fn take() -> Totals {
    imp::take()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn sections_are_listed_in_their_index_order() {
        for (i, s) in Section::ALL.iter().enumerate() {
            assert_eq!(*s as usize, i, "{s:?}");
        }
        assert_eq!(Section::ALL.iter().filter(|s| s.is_mujoco()).count(), 3);
    }

    /// With the feature, time goes to the section marked and nowhere else; without it,
    /// nothing is counted.
    #[test]
    fn a_mark_counts_the_time_since_the_last_into_its_section() {
        take();
        start();
        let mut x = 0u64;
        for i in 0..100_000u64 {
            x = std::hint::black_box(x.wrapping_mul(31).wrapping_add(i));
        }
        mark(Section::Distributor);
        let t = take();
        if ENABLED {
            assert!(t[Section::Distributor as usize] > 0, "{t:?}");
            assert!(t.iter().enumerate().all(|(i, &v)| v == 0 || i == Section::Distributor as usize), "{t:?}");
        } else {
            assert_eq!(t, ZERO);
        }
        assert_eq!(take(), ZERO, "take clears");
    }
}
