//! Shared fixtures for the `robot` tests: inline MJCF models that follow the scene naming
//! convention, seeded random states, and error measures.
#![allow(dead_code)]

use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;

/// Three arms and a free object, no geoms (so no contacts):
/// - `a0`: UR5e-class 6-joint arm (menagerie-like masses and inertias) on a rotated, raised
///   pedestal; non-zero `ipos`/`iquat`, off-axis joint anchors, a tilted joint axis, a joint
///   `ref`, armature and damping on every joint, an actuator adding armature and damping
///   through gear 2, and a jointless tool body under the last link (lumped by the builder);
/// - `a1`: a 3-joint planar arm in the x-z plane (hinges about y);
/// - `a2`: a 7-joint redundant arm (Panda-like geometry and masses);
/// - `object`: a free box with an offset, rotated inertial frame.
pub const TEAM_XML: &str = r#"
<mujoco model="robot_team">
  <compiler angle="radian"/>
  <option gravity="0.3 -0.2 -9.81" timestep="0.002"/>
  <worldbody>
    <body name="pedestal0" pos="0.8 0.1 0.2" quat="0.96 0 0 0.28">
      <inertial mass="10" pos="0 0 0" diaginertia="1 1 1"/>
      <body name="a0_base" pos="0 0 0.3" quat="0.99 0.05 -0.03 0.1">
        <inertial mass="4" pos="0 0 0.02" diaginertia="0.0044 0.0044 0.0072"/>
        <body name="a0_l1" pos="0 0 0.163">
          <inertial mass="3.761" pos="0 -0.002 -0.01" quat="0.95 0.1 0.2 0.05" diaginertia="0.0102675 0.0102675 0.00666"/>
          <joint name="a0_j1" axis="0 0 1" armature="0.12" damping="1.5" range="-6.28 6.28"/>
          <body name="a0_l2" pos="0 0.138 0" quat="1 0 1 0">
            <inertial mass="8.058" pos="0.002 0.001 0.2125" quat="0.9 0 0.1 0.3" diaginertia="0.133886 0.133886 0.0151074"/>
            <joint name="a0_j2" axis="0 1 0" pos="0 0.01 0.005" armature="0.12" damping="1.5"/>
            <body name="a0_l3" pos="0 -0.131 0.425">
              <inertial mass="2.846" pos="0 0 0.196" quat="0.98 0.1 0 0.1" diaginertia="0.0311796 0.0311796 0.004095"/>
              <joint name="a0_j3" axis="0 1 0.05" armature="0.08" damping="1.0" ref="0.3"/>
              <body name="a0_l4" pos="0 0 0.392" quat="1 0 1 0">
                <inertial mass="1.37" pos="0 0.127 0.003" diaginertia="0.0025599 0.0025599 0.0021942"/>
                <joint name="a0_j4" axis="0 1 0" armature="0.03" damping="0.5"/>
                <body name="a0_l5" pos="0 0.127 0">
                  <inertial mass="1.3" pos="0.001 0 0.1" quat="0.7 0.7 0.1 0" diaginertia="0.0025599 0.0025599 0.0021942"/>
                  <joint name="a0_j5" axis="0 0 1" pos="0.002 0 0" armature="0.03" damping="0.5"/>
                  <body name="a0_l6" pos="0 0 0.1">
                    <inertial mass="0.365" pos="0 0.0771 0" quat="1 0 0 1" diaginertia="0.000132134 9.90863e-05 0.000132134"/>
                    <joint name="a0_j6" axis="0 1 0" armature="0.03" damping="0.5"/>
                    <site name="a0_ee" pos="0.01 0.13 -0.005" quat="0.5 -0.5 0.5 0.5"/>
                    <body name="a0_tool" pos="0 0.1 0" quat="0.7 0.7 0 0">
                      <inertial mass="0.4" pos="0.01 0 0.03" quat="0.9 0.2 0.1 0.3" diaginertia="0.001 0.0008 0.0005"/>
                    </body>
                  </body>
                </body>
              </body>
            </body>
          </body>
        </body>
      </body>
    </body>

    <body name="a1_base" pos="-0.7 0.4 0.3">
      <inertial mass="2" pos="0 0 0" diaginertia="0.01 0.01 0.01"/>
      <body name="a1_l1" pos="0 0 0.1">
        <inertial mass="2.0" pos="0.2 0 0.005" quat="0.95 0 0.3 0" diaginertia="0.03 0.028 0.004"/>
        <joint name="a1_j1" axis="0 1 0" armature="0.05" damping="0.8"/>
        <body name="a1_l2" pos="0.4 0 0">
          <inertial mass="1.5" pos="0.18 0.01 0" diaginertia="0.02 0.02 0.002"/>
          <joint name="a1_j2" axis="0 1 0" armature="0.05" damping="0.8"/>
          <body name="a1_l3" pos="0.35 0 0">
            <inertial mass="0.8" pos="0.08 0 0.01" diaginertia="0.004 0.004 0.001"/>
            <joint name="a1_j3" axis="0 1 0" armature="0.02" damping="0.3"/>
            <site name="a1_ee" pos="0.15 0 0"/>
          </body>
        </body>
      </body>
    </body>

    <body name="a2_base" pos="0 -0.8 0.1" quat="0.7071068 0 0 0.7071068">
      <inertial mass="5" pos="0 0 0" diaginertia="0.03 0.03 0.03"/>
      <body name="a2_l1" pos="0 0 0.333">
        <inertial mass="4.970684" pos="0.003875 0.002081 -0.04762" quat="0.99 0.05 0.05 0.1" diaginertia="0.70337 0.70661 0.009117"/>
        <joint name="a2_j1" axis="0 0 1" armature="0.1" damping="1" range="-2.9 2.9"/>
        <body name="a2_l2" quat="1 -1 0 0">
          <inertial mass="0.646926" pos="-0.003141 -0.02872 0.003495" diaginertia="0.007962 0.02811 0.025995"/>
          <joint name="a2_j2" axis="0 0 1" armature="0.1" damping="1" range="-1.76 1.76"/>
          <body name="a2_l3" pos="0 -0.316 0" quat="1 1 0 0">
            <inertial mass="3.228604" pos="0.027518 0.039252 -0.066502" quat="0.9 0.3 0.1 0.2" diaginertia="0.037242 0.036155 0.01083"/>
            <joint name="a2_j3" axis="0 0 1" armature="0.1" damping="1" range="-2.9 2.9"/>
            <body name="a2_l4" pos="0.0825 0 0" quat="1 1 0 0">
              <inertial mass="3.587895" pos="-0.05317 0.104419 0.027454" diaginertia="0.025853 0.019552 0.028323"/>
              <joint name="a2_j4" axis="0 0 1" armature="0.1" damping="1" range="-3.07 -0.07"/>
              <body name="a2_l5" pos="-0.0825 0.384 0" quat="1 -1 0 0">
                <inertial mass="1.225946" pos="-0.011953 0.041065 -0.038437" quat="0.95 0 0.3 0.1" diaginertia="0.035549 0.029474 0.008627"/>
                <joint name="a2_j5" axis="0 0 1" armature="0.05" damping="0.5" range="-2.9 2.9"/>
                <body name="a2_l6" quat="1 1 0 0">
                  <inertial mass="1.666555" pos="0.060149 -0.014117 -0.010517" diaginertia="0.001964 0.004354 0.005433"/>
                  <joint name="a2_j6" axis="0 0 1" armature="0.05" damping="0.5" range="-0.02 3.75"/>
                  <body name="a2_l7" pos="0.088 0 0" quat="1 1 0 0">
                    <inertial mass="0.735522" pos="0.010517 -0.004252 0.061597" quat="0.8 0.1 0.5 0.2" diaginertia="0.012516 0.010027 0.004815"/>
                    <joint name="a2_j7" axis="0 0 1" armature="0.05" damping="0.5" range="-2.9 2.9"/>
                    <site name="a2_ee" pos="0 0 0.207" quat="0.92388 0 0 -0.382683"/>
                  </body>
                </body>
              </body>
            </body>
          </body>
        </body>
      </body>
    </body>

    <body name="object" pos="0.1 0.2 0.9" quat="0.9 0.1 0.3 0.2">
      <freejoint name="object_free"/>
      <inertial mass="2.0" pos="0.03 -0.02 0.01" quat="0.8 0.2 0.1 0.4" diaginertia="0.02 0.015 0.01"/>
    </body>
  </worldbody>
  <actuator>
    <motor name="a0_m1" joint="a0_j1"/>
    <motor name="a0_m2" joint="a0_j2" gear="2" armature="0.05" damping="0.2"/>
    <motor name="a0_m3" joint="a0_j3"/>
    <motor name="a0_m4" joint="a0_j4"/>
    <motor name="a0_m5" joint="a0_j5"/>
    <motor name="a0_m6" joint="a0_j6"/>
  </actuator>
</mujoco>
"#;

/// A planar object (slide `object_x`, slide `object_z`, hinge `object_ry`) with an offset
/// inertial frame, and one planar arm.
pub const PLANAR_XML: &str = r#"
<mujoco model="robot_planar">
  <compiler angle="radian"/>
  <option gravity="0 0 -9.81"/>
  <worldbody>
    <body name="a0_base" pos="-0.5 0 0.2">
      <inertial mass="2" pos="0 0 0" diaginertia="0.01 0.01 0.01"/>
      <body name="a0_l1" pos="0 0 0.1">
        <inertial mass="2.0" pos="0.2 0 0" diaginertia="0.03 0.03 0.004"/>
        <joint name="a0_j1" axis="0 1 0" armature="0.05" damping="0.8"/>
        <body name="a0_l2" pos="0.4 0 0">
          <inertial mass="1.5" pos="0.18 0 0" diaginertia="0.02 0.02 0.002"/>
          <joint name="a0_j2" axis="0 1 0" armature="0.05" damping="0.8"/>
          <body name="a0_l3" pos="0.35 0 0">
            <inertial mass="0.8" pos="0.08 0 0" diaginertia="0.004 0.004 0.001"/>
            <joint name="a0_j3" axis="0 1 0" armature="0.02" damping="0.3"/>
            <site name="a0_ee" pos="0.15 0 0"/>
          </body>
        </body>
      </body>
    </body>
    <body name="object" pos="0.2 0.05 0.6">
      <joint name="object_x" type="slide" axis="1 0 0"/>
      <joint name="object_z" type="slide" axis="0 0 1"/>
      <joint name="object_ry" type="hinge" axis="0 1 0"/>
      <inertial mass="1.5" pos="0.04 0.01 -0.02" quat="0.9 0.1 0.3 0.2" diaginertia="0.01 0.02 0.015"/>
    </body>
  </worldbody>
</mujoco>
"#;

/// An arm `a0` with slide joints and bodies carrying two joints each (slide then hinge;
/// slide then hinge), tilted axes, anchors off the body origin and a slide `ref`.
pub const SLIDE_XML: &str = r#"
<mujoco model="robot_slide">
  <compiler angle="radian"/>
  <option gravity="0.1 0.2 -9.81"/>
  <worldbody>
    <body name="a0_base" pos="0.2 -0.1 0.3" quat="0.9 0.1 0.2 0.3">
      <body name="a0_l1" pos="0 0 0.1">
        <joint name="a0_j1" type="slide" axis="0 0.3 1" armature="0.5" damping="3" ref="0.05"/>
        <joint name="a0_j2" type="hinge" axis="1 0 0.2" pos="0.02 0.01 0" armature="0.1" damping="0.4"/>
        <inertial mass="3" pos="0.01 0.02 0.1" quat="0.9 0.3 0.1 0.2" diaginertia="0.05 0.04 0.02"/>
        <body name="a0_l2" pos="0.3 0 0.1" quat="0.8 0 0.6 0">
          <joint name="a0_j3" axis="0 1 0" armature="0.05" damping="0.5"/>
          <inertial mass="1.5" pos="0.12 0 0.01" diaginertia="0.02 0.018 0.003"/>
          <body name="a0_l3" pos="0.25 0 0">
            <joint name="a0_j4" type="slide" axis="1 0 0" armature="0.2" damping="1"/>
            <joint name="a0_j5" axis="0 0 1" pos="0 0.03 0" armature="0.02" damping="0.2"/>
            <inertial mass="0.7" pos="0.05 0.01 0" quat="0.7 0.1 0.7 0" diaginertia="0.004 0.003 0.001"/>
            <site name="a0_ee" pos="0.1 0.02 0" quat="0.6 0.8 0 0"/>
          </body>
        </body>
      </body>
    </body>
    <body name="object" pos="0.6 0 0.4"><freejoint name="object_free"/>
      <inertial mass="1" pos="0 0 0" diaginertia="0.01 0.01 0.01"/></body>
  </worldbody>
</mujoco>
"#;

/// A seeded RNG.
pub fn rng(seed: u64) -> ChaCha8Rng {
    ChaCha8Rng::seed_from_u64(seed)
}

/// Uniform samples in `[-s, s]`.
pub fn uniform(r: &mut ChaCha8Rng, n: usize, s: f64) -> Vec<f64> {
    (0..n).map(|_| r.random_range(-s..s)).collect()
}

/// The crate's one error norm: `max_i |a_i - b_i| / max(1, max_i |b_i|)` (infinite on NaN or
/// a length mismatch).
pub use coload::norms::rel_err;

/// MuJoCo-side helpers (the oracle).
#[cfg(feature = "sim")]
pub mod mj {
    use mujoco_rs::mujoco_c::mj_jacDot;
    use mujoco_rs::prelude::*;
    use rand::RngExt;
    use rand_chacha::ChaCha8Rng;

    /// Load an inline MJCF model (panics with MuJoCo's message in a test).
    pub fn load(xml: &str) -> MjModel {
        MjModel::from_xml_string(xml).expect("test model compiles")
    }

    /// Body id by name.
    pub fn body(m: &MjModel, name: &str) -> usize {
        m.name_to_id(MjtObjBase::mjOBJ_BODY, name).expect("body exists")
    }

    /// Set a random state: hinge/slide positions in `[-qs, qs]`, free joints at a random
    /// position in a 1 m box with a random orientation, all velocities in `[-vs, vs]`;
    /// then `mj_forward`.
    pub fn randomize(m: &MjModel, d: &mut MjData<&MjModel>, r: &mut ChaCha8Rng, qs: f64, vs: f64) {
        for j in 0..m.njnt() as usize {
            let a = m.jnt_qposadr()[j] as usize;
            match m.jnt_type()[j] {
                MjtJoint::mjJNT_FREE => {
                    for k in 0..3 {
                        d.qpos_mut()[a + k] = r.random_range(-0.5..0.5);
                    }
                    let q: Vec<f64> = (0..4).map(|_| r.random_range(-1.0..1.0)).collect();
                    let n = q.iter().map(|x| x * x).sum::<f64>().sqrt();
                    for (k, qk) in q.iter().enumerate() {
                        d.qpos_mut()[a + 3 + k] = qk / n;
                    }
                }
                MjtJoint::mjJNT_BALL => unreachable!("no ball joints in the test models"),
                _ => d.qpos_mut()[a] = r.random_range(-qs..qs),
            }
        }
        for v in d.qvel_mut().iter_mut() {
            *v = r.random_range(-vs..vs);
        }
        d.forward();
    }

    /// Entries `idx` of `v`.
    pub fn gather(v: &[f64], idx: &[usize]) -> Vec<f64> {
        idx.iter().map(|&i| v[i]).collect()
    }

    /// `mj_jac` at a world point on `body`: rows-major 3 x nv `jacp` and `jacr`.
    pub fn jac(d: &MjData<&MjModel>, point: [f64; 3], body: usize) -> (Vec<f64>, Vec<f64>) {
        d.jac(true, true, &point, body)
    }

    /// `mj_jacDot` at a world point on `body` (needs `mj_forward` for `cvel`, `cdof_dot`).
    pub fn jac_dot(m: &MjModel, d: &MjData<&MjModel>, point: [f64; 3], body: usize) -> (Vec<f64>, Vec<f64>) {
        let nv = m.nv() as usize;
        let mut jp = vec![0.0; 3 * nv];
        let mut jr = vec![0.0; 3 * nv];
        // SAFETY: both buffers hold 3 x nv entries; body is a valid id; d belongs to m.
        unsafe { mj_jacDot(m.ffi(), d.ffi(), jp.as_mut_ptr(), jr.as_mut_ptr(), &point, body as i32) };
        (jp, jr)
    }

    /// Columns `cols` of a row-major 3 x nv pair (jacp, jacr), stacked `[jacp; jacr]` as a
    /// row-major 6 x cols.len() list.
    pub fn stack(jp: &[f64], jr: &[f64], nv: usize, cols: &[usize]) -> Vec<f64> {
        let mut out = Vec::new();
        for part in [jp, jr] {
            for r in 0..3 {
                for &c in cols {
                    out.push(part[r * nv + c]);
                }
            }
        }
        out
    }
}
