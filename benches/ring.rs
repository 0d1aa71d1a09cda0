//! Scale in N: the harness against a bare MuJoCo loop on generated rings, side by side, one
//! core: `cargo bench --bench ring` (the figures in README.md, Performance, Scale in N).
//!
//! For each ring of N arms (`scene_gen::ring_scene(N)`: N UR5e-class arms, an N kg disk, 1 ms
//! steps) and each round, interleaved so that a shared machine's drift hits every entry alike:
//!
//! - `bare`: keyframe `grasp`, then `mj_step` replaying the harness's controls of every step
//!   (settle + run; captured once, untimed, through `RunOptions::on_step`): MuJoCo alone on the
//!   same simulation, step for step (the bench checks that the replay ends in the harness's
//!   final state bit for bit), so the ratio counts the harness's own work only;
//! - `bare_held`: the same loop with constant controls (the holding torques of the harness's
//!   first step), the bench's `bare` before 2026-12-22: MuJoCo on a scene that barely moves,
//!   whose constraint solver converges in fewer iterations than on the harness's motion;
//! - `harness`: `coload run` of a Lissajous lift (`experiments/ring8_lift.yaml`'s motion,
//!   `dual`, recording off; the plan, with its reach check, is made once, outside the timing);
//! - `bare_object_last` (with `COLOAD_BENCH_OBJECT_LAST=1`): `bare` on the same ring with the
//!   object body after the arms (`scene_gen::with_object_last`), the order of the generator
//!   before 2026-12-17.
//!
//! It prints, per `control.model` and ring, the median over rounds of the wall time per step (us), the real-time factor
//! (simulated over wall time), the harness over the bare loop (replayed controls: the ratio of
//! the medians, and the median of each round's own ratio, which a shared machine's drift between
//! rounds disturbs less; and over the held-controls loop), and the per-step cost of the
//! largest ring over the smallest. Targets (issue 12): 64 arms at 1x real time or faster,
//! 64/3 per-step ratio at most 25, harness/bare at most 1.3 at 3, 16 and 64 arms.
//!
//! A plain `main`, not criterion: the figures are ratios between entries, which must be
//! measured in the same rounds (interleaved) on this shared 2-core VM, and criterion's
//! minimum of ten samples plus warm-up per entry would take minutes on the larger rings.
//!
//! Environment: `COLOAD_BENCH_ARMS` (default `3,16,64`), `COLOAD_BENCH_SECONDS` (simulated
//! seconds per run, default 2), `COLOAD_BENCH_ROUNDS` (default 5), `COLOAD_BENCH_MODEL` (the
//! controllers' `control.model`s, a comma-separated list: default `native,mujoco`, both models
//! in the same rounds, each against the bare replay of its own controls), `COLOAD_BENCH_RATE_HZ` (the
//! measurement ticks' `record.rate_hz`, default 100, the experiments' default), `COLOAD_BENCH_CLOCK`
//! (`wall`, the default, or `thread`: this thread's CPU time, Linux `CLOCK_THREAD_CPUTIME_ID`;
//! on a shared machine with more runnable threads than cores the wall clock also counts the
//! time other processes held the core, which differs between entries and rounds, the thread
//! clock does not; contention for the caches still counts in both). For one core:
//! `taskset -c 1 cargo bench --bench ring`.
//!
//! With the cargo feature `section-timing` (`cargo bench --bench ring --features
//! section-timing`) it also prints where each step's time goes inside the timed harness runs,
//! section by section (`coload::sim::run::sections`: `mj_step1`, the trajectory, the
//! controller, the distributor, ..., `mj_step2`), as shares of the bare loop's `mj_step`
//! timed with the same clock; the marks (eleven time-stamp reads a step) add about 1 % to
//! every entry, the bare one included.
#![cfg(feature = "sim")]

use std::hint::black_box;
use std::path::{Path, PathBuf};
use std::time::Instant;

use coload::experiment::Experiment;
use coload::sim::run::sections::{self, Section, Totals};
use coload::sim::run::{RunOptions, RunPlan, plan, run};
use coload::sim::scene_gen::{ring_scene, with_object_last};
use mujoco_rs::prelude::*;

// The allocator of the `coload` binary (src/bin/coload/main.rs), so that these runs are the CLI's.
#[global_allocator]
static GLOBAL: mimalloc::MiMalloc = mimalloc::MiMalloc;

/// Which clock times the entries (`COLOAD_BENCH_CLOCK`).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Clock {
    Wall,
    Thread,
}

#[repr(C)]
struct Timespec {
    tv_sec: i64,
    tv_nsec: i64,
}

unsafe extern "C" {
    fn clock_gettime(clock: i32, tp: *mut Timespec) -> i32;
}

impl Clock {
    fn from_env() -> Clock {
        match std::env::var("COLOAD_BENCH_CLOCK").as_deref() {
            Err(_) | Ok("wall") => Clock::Wall,
            Ok("thread") if cfg!(all(target_os = "linux", target_pointer_width = "64")) => Clock::Thread,
            Ok(other) => panic!("COLOAD_BENCH_CLOCK={other}: use `wall` or `thread` (64-bit Linux only)"),
        }
    }

    /// Seconds since an arbitrary origin.
    fn now(self) -> f64 {
        static ORIGIN: std::sync::OnceLock<Instant> = std::sync::OnceLock::new();
        match self {
            Clock::Wall => ORIGIN.get_or_init(Instant::now).elapsed().as_secs_f64(),
            Clock::Thread => {
                const CLOCK_THREAD_CPUTIME_ID: i32 = 3;
                let mut t = Timespec { tv_sec: 0, tv_nsec: 0 };
                // SAFETY: `t` is a valid, writable timespec (two 64-bit fields on 64-bit Linux,
                // checked in `from_env`); clock 3 is the calling thread's CPU-time clock.
                let rc = unsafe { clock_gettime(CLOCK_THREAD_CPUTIME_ID, &mut t) };
                assert_eq!(rc, 0, "clock_gettime(CLOCK_THREAD_CPUTIME_ID) failed");
                t.tv_sec as f64 + t.tv_nsec as f64 * 1e-9
            }
        }
    }
}

fn env_or<T: std::str::FromStr>(name: &str, default: T) -> T {
    std::env::var(name).ok().and_then(|s| s.parse().ok()).unwrap_or(default)
}

/// The experiment of the harness entry on `scene` (a file name in `dir`).
fn ring_plan(dir: &Path, scene: &str, seconds: f64, rate_hz: f64, model: &str) -> RunPlan {
    let text = format!(
        "name: bench_ring\nscene: {scene}\nduration: {seconds}\nseed: 1\nrecord:\n  rate_hz: {rate_hz}\narms:\n  all:\n    power_cap: 3000.0\n\
         trajectory:\n  type: lissajous\n  amplitude: [0.04, 0.04, 0.05]\n  frequency_hz: [0.25, 0.5, 0.25]\n  phase_deg: [0, 0, 90]\n  ramp: 2.0\n  \
         orientation: {{axis: [1, 0, 0], amplitude_deg: 4.0, period: 4.0}}\ndistributor:\n  method: dual\ncontrol:\n  model: {model}\n"
    );
    let exp = Experiment::parse(&dir.join("bench_ring.yaml"), text).expect("experiment");
    plan(exp, Some(&dir.join("out"))).expect("plan")
}

/// The controls of every step of a run of `p` (settle included; `nu` per step, in order) and
/// its final `qpos`, through `RunOptions::on_step`.
fn captured_controls(p: &RunPlan) -> (Vec<f64>, Vec<f64>) {
    use std::sync::{Arc, Mutex};
    let log = Arc::new(Mutex::new((Vec::new(), Vec::new())));
    let sink = Arc::clone(&log);
    let opts = RunOptions {
        on_step: Some(Box::new(move |d: &MjData<Box<MjModel>>| {
            let mut g = sink.lock().unwrap();
            g.0.extend_from_slice(d.ctrl());
            g.1.clear();
            g.1.extend_from_slice(d.qpos());
        })),
        ..RunOptions::default()
    };
    let s = run(p, None, opts).expect("capture run");
    assert_eq!(s.steps, p.steps, "the capture run stopped early: {:?}", s.status);
    let mut g = log.lock().unwrap();
    std::mem::take(&mut *g)
}

/// Seconds (of `clock`) of bare `mj_step` from keyframe `key`, one step per `nu` controls of
/// `ctrl` (`nu` = the model's); the final `qpos` is returned too.
fn bare(clock: Clock, model: &MjModel, key: usize, ctrl: &[f64]) -> (f64, Vec<f64>) {
    let mut data = model.make_data();
    data.reset_keyframe(key).unwrap();
    let nu = model.nu() as usize;
    let t0 = clock.now();
    for u in ctrl.chunks_exact(nu) {
        data.ctrl_mut().copy_from_slice(u);
        sections::start();
        data.step();
        sections::mark(Section::Bare);
    }
    let t = clock.now() - t0;
    (t, black_box(data.qpos().to_vec()))
}

/// Seconds (of `clock`) of `steps` bare `mj_step` from keyframe `key` with the constant
/// controls `ctrl`.
fn bare_held(clock: Clock, model: &MjModel, key: usize, ctrl: &[f64], steps: usize) -> f64 {
    let mut data = model.make_data();
    data.reset_keyframe(key).unwrap();
    data.ctrl_mut().copy_from_slice(ctrl);
    let t0 = clock.now();
    for _ in 0..steps {
        data.step();
    }
    black_box(data.qpos()[0]);
    clock.now() - t0
}

fn median(v: &mut [f64]) -> f64 {
    v.sort_by(f64::total_cmp);
    let n = v.len();
    if n % 2 == 1 { v[n / 2] } else { 0.5 * (v[n / 2 - 1] + v[n / 2]) }
}

struct Entry {
    /// The controller's `control.model`.
    model_name: String,
    arms: usize,
    nv: usize,
    steps: usize,
    dt: f64,
    plan: RunPlan,
    model: MjModel,
    last: Option<MjModel>,
    key: usize,
    /// Every step's controls (settle + run), and the run's final `qpos`.
    ctrl: Vec<f64>,
    final_qpos: Vec<f64>,
    hold: Vec<f64>,
    /// bare, harness, bare_held, bare_object_last.
    times: [Vec<f64>; 4],
    /// The sections' totals over the timed bare and harness runs (feature `section-timing`).
    sections: Totals,
}

fn main() {
    // `cargo bench` passes `--bench`; a filter argument is not supported (run everything).
    let arms: Vec<usize> = std::env::var("COLOAD_BENCH_ARMS").unwrap_or_else(|_| "3,16,64".into()).split(',').map(|s| s.trim().parse().expect("COLOAD_BENCH_ARMS: a comma-separated list of arm counts")).collect();
    let seconds: f64 = env_or("COLOAD_BENCH_SECONDS", 2.0);
    let rounds: usize = env_or("COLOAD_BENCH_ROUNDS", 5);
    let object_last = std::env::var("COLOAD_BENCH_OBJECT_LAST").is_ok_and(|v| v == "1");
    let rate_hz: f64 = env_or("COLOAD_BENCH_RATE_HZ", 100.0);
    let models: Vec<String> = std::env::var("COLOAD_BENCH_MODEL").unwrap_or_else(|_| "native,mujoco".into()).split(',').map(|s| s.trim().to_owned()).collect();
    assert!(models.iter().all(|m| m == "native" || m == "mujoco"), "COLOAD_BENCH_MODEL: a comma-separated list of `native` and `mujoco`");
    let clock = Clock::from_env();
    let dir: PathBuf = std::env::temp_dir().join(format!("coload_bench_ring_{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let mut entries: Vec<Entry> = models
        .iter()
        .flat_map(|m| arms.iter().map(move |&n| (m.clone(), n)))
        .map(|(model_name, n)| {
            let xml = ring_scene(n).expect("ring");
            let file = format!("ring_{n}.xml");
            std::fs::write(dir.join(&file), &xml).unwrap();
            let plan = ring_plan(&dir, &file, seconds, rate_hz, &model_name);
            let settle = (plan.experiment.spec.control.settle / plan.dt).round() as usize;
            let model = MjModel::from_xml_string(&xml).unwrap();
            let last = object_last.then(|| MjModel::from_xml_string(&with_object_last(&xml).expect("generated text")).unwrap());
            let (ctrl, final_qpos) = captured_controls(&plan);
            let nu = model.nu() as usize;
            assert_eq!(ctrl.len(), (plan.steps + settle) * nu, "one control vector a step");
            let hold = ctrl[..nu].to_vec();
            Entry { model_name, arms: n, nv: model.nv() as usize, steps: plan.steps + settle, dt: plan.dt, key: plan.scene.layout().grasp_key, plan, model, last, ctrl, final_qpos, hold, times: Default::default(), sections: Totals::default() }
        })
        .collect();
    eprintln!("ring bench: arms {arms:?}, control.model {models:?}, {seconds} s simulated per run, {rounds} rounds, {clock:?} clock");
    for r in 0..rounds {
        for e in &mut entries {
            sections::take(); // the capture run's and the previous entry's held loops
            let (t, q) = bare(clock, &e.model, e.key, &e.ctrl);
            e.times[0].push(t);
            assert!(q == e.final_qpos, "{} arms, {}: the bare replay did not end in the harness's final state", e.arms, e.model_name);
            let t0 = clock.now();
            let s = run(&e.plan, None, RunOptions::default()).expect("run");
            e.times[1].push(clock.now() - t0);
            assert_eq!(s.steps, e.plan.steps, "the run stopped early: {:?}", s.status);
            for (a, b) in e.sections.iter_mut().zip(sections::take()) {
                *a += b;
            }
            e.times[2].push(bare_held(clock, &e.model, e.key, &e.hold, e.steps));
            if let Some(last) = &e.last {
                e.times[3].push(bare_held(clock, last, e.key, &e.hold, e.steps));
            }
        }
        eprintln!("round {} of {rounds} done", r + 1);
    }
    println!(
        "| model | arms | nv | bare us/step | harness us/step | harness real-time factor | harness / bare | harness / bare, median of the rounds' ratios | bare, held controls, us/step | harness / bare held |{}",
        if object_last { " bare held, object last, us/step |" } else { "" }
    );
    println!("|---|---|---|---|---|---|---|---|---|---|{}", if object_last { "---|" } else { "" });
    let mut per_step = Vec::new();
    for e in &mut entries {
        let n = e.steps as f64;
        // The round's own harness / bare (the two entries run back to back), before sorting.
        let mut paired: Vec<f64> = e.times[1].iter().zip(&e.times[0]).map(|(h, b)| h / b).collect();
        let paired = median(&mut paired);
        let b = median(&mut e.times[0]) / n * 1e6;
        let h = median(&mut e.times[1]) / n * 1e6;
        let held = median(&mut e.times[2]) / n * 1e6;
        let last = if object_last { format!(" {:.1} |", median(&mut e.times[3]) / n * 1e6) } else { String::new() };
        println!("| {} | {} | {} | {b:.1} | {h:.1} | {:.2} | {:.2} | {paired:.2} | {held:.1} | {:.2} |{last}", e.model_name, e.arms, e.nv, e.dt * 1e6 / h, h / b, h / held);
        per_step.push((e.model_name.clone(), e.arms, b, h));
    }
    // Per model: the largest ring over the smallest.
    for m in &models {
        let of_m: Vec<_> = per_step.iter().filter(|p| &p.0 == m).collect();
        if let (Some(&&(_, n0, b0, h0)), Some(&&(_, n1, b1, h1))) = (of_m.first(), of_m.last())
            && n1 != n0
        {
            println!("per-step ratio {n1}/{n0} arms, {m}: harness {:.1}, bare {:.1}", h1 / h0, b1 / b0);
        }
    }
    if sections::ENABLED {
        print_sections(&entries, rounds);
    }
    let _ = std::fs::remove_dir_all(&dir);
}

/// Per entry, each section's clock units per step (settle included, as in the bare loop) and
/// its share of the bare loop's step; then MuJoCo's two halves inside the harness over its bare
/// step, and the harness's own sections together.
fn print_sections(entries: &[Entry], rounds: usize) {
    println!();
    println!("Sections (feature section-timing), per step, as shares of the bare loop's mj_step (clock: {}):", if cfg!(target_arch = "x86_64") { "rdtsc" } else { "ns" });
    print!("| model | arms |");
    for s in Section::ALL {
        print!(" {} |", s.name());
    }
    println!(" MuJoCo in the harness | the harness's own |");
    println!("|---|---|{}---|---|", "---|".repeat(Section::ALL.len()));
    for e in entries {
        let per_step = |s: Section| e.sections[s as usize] as f64 / (e.steps * rounds) as f64;
        let bare = per_step(Section::Bare);
        print!("| {} | {} |", e.model_name, e.arms);
        for s in Section::ALL {
            print!(" {:.0} ({:.3}) |", per_step(s), per_step(s) / bare);
        }
        let mujoco = (per_step(Section::Step1) + per_step(Section::Step2)) / bare;
        let own: f64 = Section::ALL.iter().filter(|s| !s.is_mujoco()).map(|&s| per_step(s)).sum::<f64>() / bare;
        println!(" {mujoco:.3} | {own:.3} |");
    }
}
