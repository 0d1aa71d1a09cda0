//! `RunOptions::on_step`: the hook sees every step of a run (settle included) with the
//! simulation's data after the step, so a run's controls can be replayed in a bare `mj_step`
//! loop (what `benches/ring.rs` does): the replay from the grasp keyframe ends in the run's
//! final state bit for bit.
#![cfg(feature = "sim")]

use std::sync::{Arc, Mutex};

use coload::experiment::Experiment;
use coload::report::summary::RunStatus;
use coload::sim::run::{RunOptions, plan, run};
use mujoco_rs::prelude::*;

use crate::common::{experiment, out_dir};

#[test]
fn on_step_sees_every_step_and_its_controls_replay_the_run() {
    let mut exp = Experiment::load(&experiment("tri_arm_circle")).unwrap();
    exp.spec.duration = 0.2;
    let p = plan(exp, Some(&out_dir("run_hook"))).unwrap();
    let settle = (p.experiment.spec.control.settle / p.dt).round() as usize;
    assert!(settle > 0, "the test needs settle steps");
    // (controls of every step, qpos after every step, times)
    let log = Arc::new(Mutex::new((Vec::new(), Vec::new(), Vec::new())));
    let sink = Arc::clone(&log);
    let opts = RunOptions {
        on_step: Some(Box::new(move |d: &MjData<Box<MjModel>>| {
            let mut g = sink.lock().unwrap();
            g.0.push(d.ctrl().to_vec());
            g.1.push(d.qpos().to_vec());
            g.2.push(d.time());
        })),
        ..RunOptions::default()
    };
    let s = run(&p, None, opts).unwrap();
    assert_eq!(s.status, RunStatus::Completed, "{:?}", s.reason);
    let (ctrl, qpos, time) = std::mem::take(&mut *log.lock().unwrap());
    assert_eq!(ctrl.len(), settle + p.steps, "one call per step, settle included");
    // The run's clock restarts at zero after the settle phase.
    assert!((time[settle - 1] - settle as f64 * p.dt).abs() < 1e-12, "settle ends at {}", time[settle - 1]);
    assert!((time[settle + p.steps - 1] - p.steps as f64 * p.dt).abs() < 1e-9, "run ends at {}", time.last().unwrap());
    // The controls change along the run (a hook that saw one step many times would not).
    assert!(ctrl[settle] != ctrl[settle + p.steps - 1]);
    let model = p.scene.model();
    let mut data = model.make_data();
    data.reset_keyframe(p.scene.layout().grasp_key).unwrap();
    for (i, u) in ctrl.iter().enumerate() {
        data.ctrl_mut().copy_from_slice(u);
        data.step();
        assert!(data.qpos() == qpos[i].as_slice(), "step {i}: the replay left the run's state");
    }
}
