//! The experiment's `mujoco:` block against MuJoCo itself: every option reaches the compiled
//! model (read back from `mjModel.opt` as MuJoCo's own integer codes), a scene's own
//! `<option>` values are what the run records when the experiment sets nothing, runs with
//! different solvers both complete and differ, the options are in `summary.json` and the MCAP
//! metadata (read with Python's reader), a study can vary them, and the reason `rk4` is
//! refused holds (MuJoCo's `mj_step1`/`mj_step2` integrate RK4 as Euler).
#![cfg(feature = "sim")]

use std::path::{Path, PathBuf};
use std::process::Command;

use coload::experiment::Experiment;
use coload::experiment::mujoco::{Cone, Integrator, Jacobian, MujocoOptions, Solver};
use coload::report::summary::{RunStatus, RunSummary};
use coload::sim::run::{McapObserver, Observer, RunOptions, plan, run};
use mujoco_rs::mujoco_c::{mjtCone, mjtIntegrator, mjtJacobian, mjtSolver};
use mujoco_rs::prelude::*;

use crate::common::{coload, out_dir, python, root};

/// `models/tri_arm.xml` with its `<option .../>` line replaced by `option` (the scene has no
/// relative includes, so a copy anywhere loads).
fn scene_with_option(dir: &Path, option: &str) -> PathBuf {
    let xml = std::fs::read_to_string(root().join("models/tri_arm.xml")).unwrap();
    let line = "<option timestep=\"0.001\" integrator=\"implicitfast\" gravity=\"0 0 -9.81\"/>";
    assert!(xml.contains(line), "models/tri_arm.xml's option line changed; update this test");
    let file = dir.join("tri_arm_opt.xml");
    std::fs::write(&file, xml.replace(line, option)).unwrap();
    file
}

/// An experiment on `scene` with `body` after its head, in `dir`.
fn experiment(dir: &Path, scene: &Path, body: &str) -> Experiment {
    let file = dir.join("opt.yaml");
    std::fs::write(&file, format!("name: opt\nscene: {}\nduration: 0.1\n{body}", scene.display())).unwrap();
    Experiment::load(&file).unwrap_or_else(|e| panic!("{e}"))
}

#[test]
fn every_option_reaches_the_compiled_model() {
    let dir = out_dir("mjopt_reach");
    let body = "mujoco:\n  solver: pgs\n  iterations: 37\n  tolerance: 1.0e-6\n  ls_iterations: 11\n  ls_tolerance: 0.02\n  \
                noslip_iterations: 2\n  noslip_tolerance: 1.0e-5\n  jacobian: sparse\n  integrator: euler\n  cone: elliptic\n  impratio: 3\n";
    let p = plan(experiment(&dir, &root().join("models/tri_arm.xml"), body), Some(&dir.join("out"))).unwrap_or_else(|e| panic!("{e}"));
    // MuJoCo's own fields and codes, not coload's mapping.
    let o = p.scene.model().opt();
    assert_eq!(o.solver, mjtSolver::mjSOL_PGS as i32);
    assert_eq!((o.iterations, o.ls_iterations, o.noslip_iterations), (37, 11, 2));
    assert_eq!((o.tolerance, o.ls_tolerance, o.noslip_tolerance, o.impratio), (1e-6, 0.02, 1e-5, 3.0));
    assert_eq!(o.jacobian, mjtJacobian::mjJAC_SPARSE as i32);
    assert_eq!(o.integrator, mjtIntegrator::mjINT_EULER as i32);
    assert_eq!(o.cone, mjtCone::mjCONE_ELLIPTIC as i32);
    assert_eq!(o.timestep, 0.001);
    // What the run records is what the model holds.
    let want = MujocoOptions {
        timestep_s: 0.001,
        solver: Solver::Pgs,
        iterations: 37,
        tolerance: 1e-6,
        ls_iterations: 11,
        ls_tolerance: 0.02,
        noslip_iterations: 2,
        noslip_tolerance: 1e-5,
        jacobian: Jacobian::Sparse,
        integrator: Integrator::Euler,
        cone: Cone::Elliptic,
        impratio: 3.0,
    };
    assert_eq!(p.mujoco, want);
    let s = run(&p, None, RunOptions::default()).unwrap();
    assert_eq!(s.status, RunStatus::Completed, "{:?}", s.reason);
    assert_eq!(s.mujoco, want);
}

#[test]
fn without_a_block_the_scenes_own_options_are_recorded_and_a_block_changes_only_its_keys() {
    let dir = out_dir("mjopt_scene");
    let scene = scene_with_option(
        &dir,
        "<option timestep=\"0.0005\" integrator=\"Euler\" solver=\"CG\" iterations=\"40\" tolerance=\"1e-7\" ls_iterations=\"20\" \
         ls_tolerance=\"0.03\" noslip_iterations=\"1\" noslip_tolerance=\"1e-4\" jacobian=\"dense\" cone=\"elliptic\" impratio=\"2\" gravity=\"0 0 -9.81\"/>",
    );
    let p = plan(experiment(&dir, &scene, ""), Some(&dir.join("a"))).unwrap_or_else(|e| panic!("{e}"));
    let from_scene = MujocoOptions {
        timestep_s: 0.0005,
        solver: Solver::Cg,
        iterations: 40,
        tolerance: 1e-7,
        ls_iterations: 20,
        ls_tolerance: 0.03,
        noslip_iterations: 1,
        noslip_tolerance: 1e-4,
        jacobian: Jacobian::Dense,
        integrator: Integrator::Euler,
        cone: Cone::Elliptic,
        impratio: 2.0,
    };
    assert_eq!(p.mujoco, from_scene);
    let p = plan(experiment(&dir, &scene, "timestep: 0.001\nmujoco: {solver: newton, iterations: 5}\n"), Some(&dir.join("b"))).unwrap();
    assert_eq!(p.mujoco, MujocoOptions { timestep_s: 0.001, solver: Solver::Newton, iterations: 5, ..from_scene });
    assert_eq!((p.scene.model().opt().solver, p.scene.model().opt().iterations), (mjtSolver::mjSOL_NEWTON as i32, 5));
}

fn run_solver(dir: &Path, solver: &str) -> RunSummary {
    let exp = experiment(dir, &root().join("models/tri_arm.xml"), &format!("mujoco: {{solver: {solver}}}\ntrajectory: {{type: circle, radius: 0.02, period: 2, ramp: 0.05}}\n"));
    let out = dir.join(solver);
    let p = plan(exp, Some(&out)).unwrap_or_else(|e| panic!("{e}"));
    std::fs::create_dir_all(&out).unwrap();
    let mut obs = McapObserver::new(out.join("run.mcap"));
    let s = run(&p, Some(&mut obs as &mut dyn Observer), RunOptions::default()).unwrap();
    assert_eq!(s.status, RunStatus::Completed, "{solver}: {:?}", s.reason);
    s
}

#[test]
fn a_divergence_under_a_starved_solver_names_the_options_the_experiment_set() {
    let dir = out_dir("starved_solver");
    let starved = |body: &str| {
        let exp = experiment(&dir, &root().join("models/tri_arm.xml"), body);
        let p = plan(exp, Some(&dir.join("out"))).unwrap_or_else(|e| panic!("{e}"));
        run(&p, None, RunOptions::default()).unwrap()
    };
    // One iteration of cg with one line-search step: the welds stay soft and the arms fall.
    let s = starved("mujoco: {solver: cg, iterations: 1, ls_iterations: 1}\n");
    assert_eq!(s.status, RunStatus::Diverged, "{:?}", s.reason);
    let reason = s.reason.unwrap();
    assert!(reason.contains("the experiment sets MuJoCo's solver (solver cg, iterations 1, ls_iterations 1)"), "{reason}");
    assert!(reason.contains("try the scene's values"), "{reason}");
    // The same scene with an option outside the solver's budget runs to the end.
    let s = starved("mujoco: {cone: elliptic}\n");
    assert_eq!(s.status, RunStatus::Completed, "{:?}", s.reason);
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn pgs_and_newton_both_complete_and_differ_and_the_options_are_in_the_mcap_metadata() {
    let dir = out_dir("mjopt_solvers");
    let newton = run_solver(&dir, "newton");
    let pgs = run_solver(&dir, "pgs");
    assert_eq!((newton.mujoco.solver, pgs.mujoco.solver), (Solver::Newton, Solver::Pgs));
    // Both hold the box (the welds converge either way), by different constraint forces.
    let (tn, tp) = (newton.tracking.as_ref().unwrap(), pgs.tracking.as_ref().unwrap());
    assert!(tn.position_max_m < 1e-3 && tp.position_max_m < 1e-3, "{} {}", tn.position_max_m, tp.position_max_m);
    assert_ne!(tn.position_rms_m, tp.position_rms_m);
    let (wn, wp) = (newton.wrench_agreement.as_ref().unwrap(), pgs.wrench_agreement.as_ref().unwrap());
    assert_ne!(wn.rms_rel_error, wp.rms_rel_error);
    // The MCAP metadata holds the options the summary holds, read with Python's reader.
    let script = "import sys, json\nfrom mcap.reader import make_reader\nr = make_reader(open(sys.argv[1], 'rb'))\n\
                  print(json.dumps([dict(m.metadata) for m in r.iter_metadata() if m.name == 'coload']))";
    let py = Command::new(python()).args(["-c", script]).arg(dir.join("pgs/run.mcap")).output().unwrap();
    assert!(py.status.success(), "{}", String::from_utf8_lossy(&py.stderr));
    let py: serde_json::Value = serde_json::from_slice(&py.stdout).unwrap();
    let recorded: serde_json::Value = serde_json::from_str(py[0]["mujoco"].as_str().unwrap()).unwrap();
    assert_eq!(recorded, serde_json::to_value(pgs.mujoco).unwrap());
    assert_eq!(recorded["solver"], "pgs");
}

#[test]
fn an_rk4_scene_is_refused_unless_the_experiment_sets_the_integrator() {
    let dir = out_dir("mjopt_rk4");
    let scene = scene_with_option(&dir, "<option timestep=\"0.001\" integrator=\"RK4\" gravity=\"0 0 -9.81\"/>");
    let err = plan(experiment(&dir, &scene, ""), Some(&dir.join("a"))).unwrap_err().to_string();
    for w in ["tri_arm_opt.xml", "option `integrator`", "RK4", "mj_step2", "mujoco.integrator"] {
        assert!(err.contains(w), "lacks {w:?}: {err}");
    }
    let p = plan(experiment(&dir, &scene, "mujoco: {integrator: implicitfast}\n"), Some(&dir.join("b"))).unwrap();
    assert_eq!(p.mujoco.integrator, Integrator::Implicitfast);
}

#[test]
fn mujoco_integrates_rk4_as_euler_in_a_split_step() {
    // The reason `rk4` is refused, measured: the loop's mj_step1 + mj_step2 of an RK4 model
    // equals Euler's bit for bit, and differs from mj_step's RK4.
    let xml = |integrator: &str| {
        format!(
            "<mujoco><option integrator=\"{integrator}\" timestep=\"0.01\"/><worldbody><body><joint type=\"hinge\" axis=\"0 1 0\" damping=\"0.5\"/>\
             <geom type=\"capsule\" fromto=\"0 0 0 0.3 0 0\" size=\"0.02\"/><body pos=\"0.3 0 0\"><joint type=\"hinge\" axis=\"0 1 0\" damping=\"0.3\"/>\
             <geom type=\"capsule\" fromto=\"0 0 0 0.3 0 0\" size=\"0.02\"/></body></body></worldbody></mujoco>"
        )
    };
    let rk4 = MjModel::from_xml_string(&xml("RK4")).unwrap();
    let euler = MjModel::from_xml_string(&xml("Euler")).unwrap();
    let (mut split, mut full, mut eu) = (rk4.make_data(), rk4.make_data(), euler.make_data());
    for _ in 0..100 {
        split.step1();
        split.step2();
        full.step();
        eu.step();
    }
    assert_eq!(split.qpos(), eu.qpos());
    let gap = split.qpos().iter().zip(full.qpos()).map(|(a, b)| (a - b).abs()).fold(0.0, f64::max);
    assert!(gap > 1e-3, "mj_step's RK4 differs from the split step by only {gap:e}");
}

#[test]
fn a_study_can_vary_the_solver_and_the_iterations() {
    let dir = out_dir("mjopt_study");
    let base = root().join("experiments/tri_arm_capped.yaml");
    let study = dir.join("study.yaml");
    std::fs::write(
        &study,
        format!(
            "description: solver options\nbase: {}\nset:\n  duration: 0.05\nbaseline: none\ngrid:\n  mujoco.solver: [pgs, newton]\n  mujoco.iterations: [3, 50]\n",
            base.display()
        ),
    )
    .unwrap();
    let out = dir.join("out");
    let o = coload().args(["sweep", study.to_str().unwrap(), "--out", out.to_str().unwrap()]).env("CI", "1").output().unwrap();
    assert!(o.status.success(), "{}\n{}", String::from_utf8_lossy(&o.stdout), String::from_utf8_lossy(&o.stderr));
    let mut seen: Vec<(String, u64)> = std::fs::read_dir(out.join("runs"))
        .unwrap()
        .flatten()
        .filter(|e| e.file_name() != ".partial")
        .map(|e| {
            let s: serde_json::Value = serde_json::from_slice(&std::fs::read(e.path().join("summary.json")).unwrap()).unwrap();
            assert_eq!(s["status"], "completed", "{}", e.path().display());
            (s["mujoco"]["solver"].as_str().unwrap().to_owned(), s["mujoco"]["iterations"].as_u64().unwrap())
        })
        .collect();
    seen.sort();
    let want: Vec<(String, u64)> = [("newton", 3), ("newton", 50), ("pgs", 3), ("pgs", 50)].iter().map(|(s, i)| ((*s).to_owned(), *i)).collect();
    assert_eq!(seen, want);
}
