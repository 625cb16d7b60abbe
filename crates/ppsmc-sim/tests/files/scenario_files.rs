//! Scenario files: the shipped files run; a file-composed controller is the Rust-built one bit
//! for bit; streaming equals memory; the documented examples parse.

use ppsmc::controller::Controller;
use ppsmc::model::two_link::TwoLink;
use ppsmc::{ExponentialPpf, JointState, PaperConfig, Ppsmc, Reference};
use ppsmc_sim::plant::two_link_arm::{TwoLinkArm, TwoLinkArmParams};
use ppsmc_sim::scenario::{RunOptions, Scenario};
use ppsmc_sim::signal::JointSignals;
use ppsmc_sim::{Metrics, PhiRecorder, SimConfig, TraceRecorder, simulate_with};
use std::path::{Path, PathBuf};

fn dir() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../../scenarios")
}

fn scenario(name: &str) -> Scenario {
    Scenario::load(&dir().join(name)).unwrap_or_else(|e| panic!("{e}"))
}

#[test]
fn every_shipped_file_loads_and_runs() {
    let mut seen = 0;
    for entry in std::fs::read_dir(dir()).unwrap() {
        let p = entry.unwrap().path();
        if p.extension().is_none_or(|e| e != "toml") {
            continue;
        }
        let s = Scenario::load(&p).unwrap_or_else(|e| panic!("{e}"));
        // A short run of each (sweep files: their nominal scenario).
        let s = s.with("sim.duration", 0.5).unwrap_or_else(|e| panic!("{e}"));
        let run = s.run().unwrap_or_else(|e| panic!("{}: {e}", p.display()));
        assert!(!run.outcome.diverged(), "{}: {:?}", p.display(), run.outcome);
        assert_eq!(run.metrics.rmse.len(), s.joints(), "{}", p.display());
        seen += 1;
    }
    assert!(seen >= 10, "{seen} files");
}

#[test]
fn the_urdf_files_decide_the_joint_count_and_take_the_effort_limits() {
    for (file, joints, limit0) in [("panda.toml", 7, 87.0), ("baxter.toml", 7, 50.0), ("seven_dof.toml", 7, 120.0)] {
        let s = scenario(file);
        assert_eq!(s.joints(), joints, "{file}");
        assert_eq!(s.spec::<7>().unwrap().torque_limit[0], limit0, "{file}");
    }
    let twin = scenario("dual_motor_twin.toml");
    assert_eq!((twin.joints(), twin.coordinates()), (2, 4));
}

/// The paper's arm and controller by hand (the file's plant, signals and parts).
fn by_hand(duration: f64) -> (ppsmc_sim::Outcome, ppsmc_sim::Trace<2>) {
    let s = scenario("paper_rmse_match.toml");
    let spec = s.spec::<2>().unwrap();
    let plant = TwoLinkArm::new(
        TwoLinkArmParams::default(),
        ppsmc_sim::scenario::ScaledSignals { signals: JointSignals(spec.disturbance.clone()), scale: [1.0; 2] },
    )
    .unwrap();
    let mut c = Ppsmc::paper(plant.links(), &PaperConfig::default()).unwrap();
    let mut rec = (TraceRecorder::new(), PhiRecorder::new(plant.links()));
    let cfg = SimConfig { duration, ..SimConfig::default() };
    let reference = JointSignals(spec.reference.clone());
    let outcome =
        simulate_with(&plant, &mut c, &reference, spec.initial, &cfg, &mut ppsmc_sim::IdealIo, &mut rec).unwrap();
    (outcome, rec.0.into_trace().with_signal("phi", rec.1.into_phi()))
}

#[test]
fn a_scenario_run_equals_the_hand_built_run_bit_for_bit() {
    let s = scenario("paper_rmse_match.toml").with("sim.duration", 3.0).unwrap();
    let run = s.run().unwrap();
    let (outcome, trace) = by_hand(3.0);
    let funnel = ExponentialPpf::new(PaperConfig::<f64, 2>::default().ppf).unwrap();
    let m = Metrics::of(&trace, &[50.0, 50.0], Some(&funnel), 0.0, outcome.diverged());
    assert_eq!(run.record.scenario, "paper-rmse-match");
    assert_eq!(run.record.controller, "ppsmc");
    // The online scores are Metrics::of's, and the trace is the hand-built one.
    assert_eq!(run.metrics, m);
    assert_eq!(run.trace.as_ref().unwrap().get::<2>().unwrap(), &trace);
}

#[test]
fn a_file_composed_controller_gives_the_torque_of_the_rust_built_one() {
    // Every part chosen in the file, none at its default.
    let text = r#"
[controller]
kind = "ppsmc"
[controller.observer]
kind = "asmdo"
preset = "smoothed"
alpha = 0.6
[controller.funnel]
kind = "exponential"
a = 4.0
mu0 = 0.4
epsilon = [0.8, 0.9]
[controller.surface]
kind = "nftsm"
zeta2 = 4.0
[controller.reaching]
kind = "fast_tsm"
gamma1 = 1.5
[controller.robust]
kind = "surface_boundary_layer"
beta = 0.7
[controller.model]
kind = "two_link"
mass_scale = [0.9, 1.1]
links = { l1 = 0.35, l2 = 0.32, m1 = 2.0, m2 = 0.85, i01 = 0.06125, i02 = 0.02042, g = 9.8 }
"#;
    let s = Scenario::from_toml_str(text).unwrap_or_else(|e| panic!("{e}"));
    let mut from_file = s.typed_controller::<2>().unwrap();
    let mut cfg = PaperConfig::<f64, 2> {
        observer: ppsmc::AsmdoParams { alpha: 0.6, ..ppsmc::AsmdoParams::smoothed() },
        ppf: ppsmc::PpfParams { a: 4.0, mu0: 0.4, epsilon: [0.8, 0.9], ..Default::default() },
        ..Default::default()
    };
    cfg.surface.zeta2 = 4.0;
    cfg.reaching.gamma1 = 1.5;
    cfg.robust = ppsmc::RobustTerm::SurfaceBoundaryLayer { beta: 0.7, eta: 0.05 };
    let links = ppsmc::model::two_link::TwoLinkParams { m1: 2.0 * 0.9, m2: 0.85 * 1.1, ..Default::default() };
    let mut in_rust = Ppsmc::paper(TwoLink::new(&links).unwrap(), &cfg).unwrap();
    let mut y = JointState { q: [1.2, 0.8], dq: [0.0; 2] };
    let r = |t: f64| Reference { q: [t.sin() + 1.0, 0.9], dq: [t.cos(), 0.0], ddq: [-t.sin(), 0.0] };
    from_file.start(0.0, &r(0.0), &y).unwrap();
    in_rust.start(0.0, &r(0.0), &y).unwrap();
    for k in 0..2000 {
        let t = k as f64 * 1e-3;
        let (a, b) = (from_file.update(t, &r(t), &y).unwrap(), in_rust.update(t, &r(t), &y).unwrap());
        assert_eq!(a.map(f64::to_bits), b.map(f64::to_bits), "step {k}");
        // a crude plant so that the state moves
        y.dq = [y.dq[0] + 1e-3 * a[0] / 3.0, y.dq[1] + 1e-3 * a[1]];
        y.q = [y.q[0] + 1e-3 * y.dq[0], y.q[1] + 1e-3 * y.dq[1]];
    }
}

#[test]
fn a_streamed_trace_is_the_memory_trace_and_scores_the_same() {
    let s = scenario("paper_printed.toml").with("sim.duration", 1.0).unwrap();
    let mem = s.run().unwrap();
    let mut want = Vec::new();
    mem.trace.as_ref().unwrap().write_csv(3, &mut want).unwrap();
    let streamed = s.with("output.trace", "csv").unwrap().with("output.every", 3).unwrap();
    let mut got = Vec::new();
    let run = streamed.run_with(RunOptions { csv: Some(&mut got), ..Default::default() }).unwrap();
    assert!(run.trace.is_none());
    assert_eq!(String::from_utf8(got).unwrap(), String::from_utf8(want).unwrap());
    // Debug prints each f64 in its shortest round-trip form (and NaN as NaN): equal strings, equal bits.
    assert_eq!(format!("{:?}", run.metrics), format!("{:?}", mem.metrics), "scores use every sample whatever is kept");
    // Without a destination a streamed trace is refused before the run.
    assert_eq!(streamed.run().unwrap_err().field.as_deref(), Some("output.trace"));
}

#[test]
fn a_long_run_is_refused_before_it_starts_unless_decimated_or_streamed() {
    let e = Scenario::from_toml_str("[sim]\nduration = 1e6\n").unwrap_err();
    assert_eq!(e.field.as_deref(), Some("sim.duration"), "{e}");
    assert_eq!(e.line, Some((2, 12)), "{e}");
    assert!(e.to_string().contains("every") && e.to_string().contains("csv"), "{e}");
    assert!(Scenario::from_toml_str("[sim]\nduration = 1e6\n[output]\ntrace = \"none\"\n").is_ok());
    assert!(Scenario::from_toml_str("[sim]\nduration = 1e6\n[output]\nevery = 1000\n").is_ok());
    let e = Scenario::from_toml_str("[sim]\nduration = 1e12\n").unwrap_err();
    assert_eq!(e.field.as_deref(), Some("sim.duration"), "{e}");
}

#[test]
fn the_payload_mismatch_file_puts_the_payload_on_the_plant_only() {
    let s = scenario("payload_mismatch.toml");
    let arm = s.two_link_arm().unwrap();
    assert_eq!(arm.params().links.m2, 0.85 + 0.5);
    assert_eq!(arm.params().links.m1, 2.0);
    // The controller's model is the nominal arm: its Φ at rest is what a payload makes.
    let nominal = s.with("plant.payload.mass", 0.0).unwrap().run().unwrap();
    let heavy = s.run().unwrap();
    assert_ne!(nominal.metrics.rmse, heavy.metrics.rmse);
    assert_eq!(s.spec::<2>().unwrap().disturbance[0].steps[0].value, 10.0);
}

#[test]
fn the_documented_examples_parse_and_run() {
    let doc = std::fs::read_to_string(Path::new(env!("CARGO_MANIFEST_DIR")).join("../../docs/scenarios.md")).unwrap();
    let blocks: Vec<&str> = doc.split("```toml\n").skip(1).map(|b| b.split("```").next().unwrap()).collect();
    assert!(blocks.len() >= 4, "one complete example per plant kind");
    let mut kinds = std::collections::BTreeSet::new();
    for b in blocks {
        // The examples live in docs/: relative URDF paths are from the repository root.
        let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("../..");
        let v: toml::Table = toml::from_str(b).unwrap_or_else(|e| panic!("{e}\n{b}"));
        let s = Scenario::from_value(&v, &root, &Default::default()).unwrap_or_else(|e| panic!("{e}\n{b}"));
        let kind = v.get("plant").and_then(|p| p.get("kind")).and_then(|k| k.as_str()).unwrap_or("two_link_arm");
        kinds.insert(kind.to_string());
        let run = s.with("sim.duration", 0.2).unwrap().run().unwrap_or_else(|e| panic!("{e}\n{b}"));
        assert!(!run.outcome.diverged());
    }
    assert_eq!(kinds.into_iter().collect::<Vec<_>>(), ["dual_motor", "two_link_arm", "urdf"]);
}

#[test]
fn an_empty_file_is_the_papers_printed_scenario() {
    let s = Scenario::from_toml_str("").unwrap();
    assert_eq!(s.paper_config::<2>().unwrap(), PaperConfig::<f64, 2>::default());
    let printed = scenario("paper_printed.toml");
    assert_eq!(s.spec::<2>().unwrap().reference, printed.spec::<2>().unwrap().reference);
    assert_eq!(s.spec::<2>().unwrap().disturbance, printed.spec::<2>().unwrap().disturbance);
}

#[test]
fn every_part_the_library_offers_is_selectable_from_a_file() {
    let cases = [
        ("[controller]\nkind = \"ppsmc\"\nobserver = { kind = \"momentum\", gain = [40.0, 40.0] }\n", "ppsmc"),
        ("[controller]\nkind = \"ppsmc\"\nobserver = { kind = \"nonlinear_do\", l_o = [50.0, 50.0] }\n", "ppsmc"),
        ("[controller]\nvelocity = { kind = \"backward_difference\" }\n", "ppsmc"),
        ("[controller]\nvelocity = { kind = \"levant\", lipschitz = [200.0, 200.0], filtering = false }\n", "ppsmc"),
        (
            "[controller]\nvelocity = { kind = \"kalman\", jerk_density = [1e4, 1e4], measurement_variance = [1e-10, 1e-10], initial_std = [0.1, 10.0] }\n",
            "ppsmc",
        ),
        ("[controller]\nkind = \"tdesmc\"\n", "tdesmc"),
        ("[controller]\nkind = \"dosmc\"\n", "dosmc"),
        ("[controller]\nkind = \"ladrc\"\nmodel = { kind = \"diagonal\", inertia = [0.2, 0.05] }\n", "ladrc"),
        ("[controller]\nkind = \"funnel_rd2\"\n", "funnel_rd2"),
        ("[controller]\nkind = \"funnel_sampled\"\n", "funnel_sampled"),
        ("[controller]\nkind = \"funnel_constrained\"\n", "funnel_constrained"),
        ("[controller]\nkind = \"funnel_rd2\"\nobserver = { kind = \"momentum\" }\n", "funnel_rd2"),
    ];
    for (text, label) in cases {
        let text = format!("[sim]\nduration = 0.5\n{text}");
        let s = Scenario::from_toml_str(&text).unwrap_or_else(|e| panic!("{e}\n{text}"));
        assert_eq!(s.label(), label);
        let run = s.run().unwrap_or_else(|e| panic!("{e}\n{text}"));
        assert!(!run.outcome.diverged(), "{text}: {:?}", run.outcome);
    }
    // A section of another kind is an error naming it.
    let e =
        Scenario::from_toml_str("[controller]\nkind = \"tdesmc\"\n[controller.observer]\nalpha = 0.5\n").unwrap_err();
    assert_eq!(e.field.as_deref(), Some("controller.observer"), "{e}");
}

#[test]
fn a_file_funnel_controller_is_the_rust_built_one_bit_for_bit() {
    use ppsmc::controller::{Drive, FunnelParams, FunnelRd2, NoObserver};
    let s =
        Scenario::from_toml_str("[controller]\nkind = \"funnel_rd2\"\n[controller.funnel_rd2]\nalpha = [30.0, 30.0]\n")
            .unwrap();
    let mut a = s.typed_controller::<2>().unwrap();
    let p = FunnelParams { alpha: [30.0; 2], ..FunnelParams::default() };
    let ppf = ExponentialPpf::new(ppsmc::PpfParams::default()).unwrap();
    let mut b = FunnelRd2::new(TwoLink::paper(), ppf, NoObserver::new(1e-3).unwrap(), p, Drive::default()).unwrap();
    let mut y = JointState { q: [1.2, 0.8], dq: [0.0; 2] };
    let r = Reference::hold([1.0, 1.0]);
    a.start(0.0, &r, &y).unwrap();
    b.start(0.0, &r, &y).unwrap();
    for k in 0..500 {
        let t = k as f64 * 1e-3;
        let (ta, tb) = (a.update(t, &r, &y).unwrap(), b.update(t, &r, &y).unwrap());
        assert_eq!(ta.map(f64::to_bits), tb.map(f64::to_bits), "step {k}");
        y.dq = [y.dq[0] + 1e-3 * ta[0] / 3.0, y.dq[1] + 1e-3 * ta[1]];
        y.q = [y.q[0] + 1e-3 * y.dq[0], y.q[1] + 1e-3 * y.dq[1]];
    }
}

#[test]
fn a_chain_of_more_joints_than_compiled_in_is_a_named_error() {
    // A planar chain of `n` revolute joints.
    let urdf = |n: usize| {
        let mut s = String::from("<robot name=\"chain\"><link name=\"l0\"/>");
        for i in 1..=n {
            s.push_str(&format!(
                "<link name=\"l{i}\"><inertial><mass value=\"1\"/><origin xyz=\"0.1 0 0\"/>\
                 <inertia ixx=\"0.01\" iyy=\"0.01\" izz=\"0.01\" ixy=\"0\" ixz=\"0\" iyz=\"0\"/></inertial></link>\
                 <joint name=\"j{i}\" type=\"revolute\"><parent link=\"l{}\"/><child link=\"l{i}\"/>\
                 <origin xyz=\"0.2 0 0\"/><axis xyz=\"0 0 1\"/><limit lower=\"-3\" upper=\"3\" effort=\"10\" velocity=\"1\"/></joint>",
                i - 1
            ));
        }
        s + "</robot>"
    };
    let dir = std::env::temp_dir().join(format!("ppsmc-chain-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    for n in [1usize, 3, 7, 8] {
        std::fs::write(dir.join(format!("c{n}.urdf")), urdf(n)).unwrap();
        let text = format!(
            "[sim]\nduration = 0.2\n[plant]\nkind = \"urdf\"\nurdf = \"c{n}.urdf\"\nbase = \"l0\"\ntip = \"l{n}\"\ngravity = [0.0, 0.0, 0.0]\n"
        );
        std::fs::write(dir.join(format!("c{n}.toml")), &text).unwrap();
        let r = Scenario::load(&dir.join(format!("c{n}.toml")));
        if n <= ppsmc_sim::scenario::MAX_JOINTS {
            let s = r.unwrap_or_else(|e| panic!("{e}"));
            assert_eq!(s.joints(), n);
            assert_eq!(s.run().unwrap().metrics.rmse.len(), n);
        } else {
            let e = r.unwrap_err();
            assert!(matches!(*e.cause, ppsmc_sim::scenario::Cause::TooManyJoints { joints: 8, max: 7 }), "{e}");
            assert!(e.to_string().contains("8 joints"), "{e}");
        }
    }
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn check_warns_when_the_files_gains_leave_no_margin_or_no_funnel() {
    use ppsmc_sim::scenario::{WALL, nominal_run_warnings};
    // The paper's law on the UR5 with its Table 2 gains: it keeps the bound only at the wall.
    let ur5 = scenario("design_ur5.toml").with("sim.duration", 2.0).unwrap();
    let w = nominal_run_warnings(&ur5).unwrap();
    assert_eq!(w.len(), 1, "{w:?}");
    assert!(w[0].contains("rides the funnel's wall") && w[0].contains("joint 4 ("), "{w:?}");
    let ratio = ur5.run().unwrap().metrics.max_bound_ratio;
    assert!(ratio.iter().any(|r| *r >= WALL) && ratio.iter().all(|r| *r < 1.0), "{ratio:?}");
    // The designed law on the same file keeps a margin: no warning.
    let d = ppsmc_sim::design::design(&ur5, &ppsmc_sim::design::DesignOptions { search: false }).unwrap();
    let designed = ur5.replacing("controller", toml::Value::Table(d.controller)).unwrap();
    assert!(nominal_run_warnings(&designed).unwrap().is_empty());
    // A torque limit the arm cannot be held with: the run leaves the funnel, and the warning names it.
    let weak = ur5.with("torque_limit", toml::Value::try_from([5.0; 6]).unwrap()).unwrap();
    let w = nominal_run_warnings(&weak).unwrap();
    assert!(w.iter().any(|x| x.contains("leaves the funnel") || x.contains("stopped at t =")), "{w:?}");
}
