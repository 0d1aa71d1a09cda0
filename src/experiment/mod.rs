//! Experiments: what one run does (scene, object, arms, trajectory, method, control, recording),
//! read from YAML, and the pure parts of the control loop (trajectories, object feedback).
//! Nothing here calls MuJoCo; `sim/run.rs` executes an experiment.
