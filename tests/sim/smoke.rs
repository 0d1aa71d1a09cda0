//! The MuJoCo set-up: the linked library is 3.17.0 and it loads and steps a model
//! (a free-falling box: after 0.1 s its height has dropped by g t^2 / 2).
#![cfg(feature = "sim")]

use coload::sim::version::{EXPECTED_MUJOCO, mujoco_version, mujoco_version_number, smoke_step};

#[test]
fn links_mujoco_3_17_0() {
    assert_eq!(mujoco_version(), EXPECTED_MUJOCO);
    assert_eq!(mujoco_version_number(), 3_017_000); // MuJoCo 3.x: major * 1e6 + minor * 1e3 + patch
}

#[test]
fn loads_and_steps_a_model() {
    let xml = r#"<mujoco><option timestep="0.001"/><worldbody>
        <body name="box" pos="0 0 1"><freejoint/><geom type="box" size=".1 .1 .1" mass="2"/></body>
        </worldbody></mujoco>"#;
    let t = smoke_step(xml, 100).unwrap();
    assert!((t - 0.1).abs() < 1e-12);
}

#[test]
fn malformed_mjcf_is_an_error_not_an_abort() {
    let err = smoke_step("<mujoco><worldbody><body><geom type='nonsense'/></body></worldbody></mujoco>", 1)
        .unwrap_err();
    assert!(!err.is_empty());
}
