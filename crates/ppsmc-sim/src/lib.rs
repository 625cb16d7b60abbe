//! # ppsmc-sim
//!
//! Sampled-data simulation for the ppsmc controllers. The simulator owns time: it asks the
//! controller for its period `Ts`, samples the plant at `t_k = k Ts`, holds the controller's
//! torque (zero-order hold) and integrates the plant with fixed-step RK4 at a finer step.
//!
//! ```
//! use ppsmc::prelude::*;
//! use ppsmc::model::two_link::TwoLink;
//! use ppsmc_sim::plant::NoDisturbance;
//! use ppsmc_sim::plant::two_link_arm::{TwoLinkArm, TwoLinkArmParams};
//! use ppsmc_sim::{SimConfig, TrajectoryFn, at_rest, simulate};
//!
//! // The paper's arm (Table 1, 15 % inertia error, eq 50 friction) holding a pose under the
//! // paper's controller, which knows only the nominal links M0.
//! let arm = TwoLinkArm::new(TwoLinkArmParams::default(), NoDisturbance)?;
//! let mut ctl = Ppsmc::paper(arm.links(), &PaperConfig::default())?;
//! let hold = TrajectoryFn(|_t: f64| Reference::hold([1.0, 0.9]));
//! let run = simulate(&arm, &mut ctl, &hold, at_rest([1.2, 0.8]), &SimConfig { duration: 2.0, ..Default::default() })?;
//! let e = run.trace.error(run.trace.len() - 1);
//! assert!(!run.outcome.diverged() && e.iter().all(|e| e.abs() < 0.9 * 0.01)); // inside ε μ
//! # Ok::<(), Box<dyn std::error::Error>>(())
//! ```
//!
//! | module | what |
//! |---|---|
//! | [`plant`] | simulated truth: the paper's arm, serial chains, dual-motor joints, friction |
//! | [`simulator`] | the sampled-data loop, [`SimConfig`], [`Outcome`] |
//! | [`io`], [`faults`] | what lies between plant and controller: ideal, or quantised, noisy, delayed, lossy |
//! | [`recorder`], [`trace`] | what is recorded: the [`Trace`], Φ against a nominal model, or nothing |
//! | [`signal`], [`trajectory`] | references and disturbances as sums of simple parts |
//! | [`feasibility`] | the pre-run report: can the torque limit, the period and the bounds keep the funnel? |
//! | [`metrics`], [`csv`], [`figures`] | scores against a funnel definition, CSV traces, SVG figures (`plot`) |
//! | [`scenario`], [`sweep`], [`output`] | TOML scenario files, Monte Carlo sweeps, result files (`scenario`, `parallel`) |
//! | [`tuning`] | fair grid tuning of the baselines |
//!
//! Features (none by default): `scenario` (TOML/JSON, serde), `plot` (SVG figures), `parallel`
//! (rayon sweeps with a progress bar), `urdf` (serial chains from URDF files).

pub mod csv;
#[cfg(feature = "parallel")]
pub mod design;
pub mod faults;
pub mod feasibility;
#[cfg(feature = "plot")]
pub mod figures;
pub mod files;
pub mod io;
pub mod metrics;
#[cfg(feature = "scenario")]
pub mod output;
pub mod plant;
pub mod recorder;
pub mod rng;
#[cfg(feature = "scenario")]
pub mod scenario;
pub mod signal;
pub mod simulator;
#[cfg(feature = "parallel")]
pub mod sweep;
pub mod trace;
pub mod trajectory;
pub mod tuning;

pub use faults::{Dropout, FaultConfig, FaultyIo, JitterMode, OutlierMode, Outliers, Stuck};
pub use io::{IdealIo, SampledIo};
pub use metrics::{Metrics, RunMetrics};
pub use recorder::{NoRecorder, PhiRecorder, RecordError, Recorder, Sample, TraceRecorder};
pub use simulator::{Divergence, Outcome, Run, SimConfig, SimError, simulate, simulate_with};
pub use trace::Trace;
pub use trajectory::{Trajectory, TrajectoryFn};

/// A joint state at rest at `q` (the usual initial state).
pub fn at_rest<const N: usize>(q: [f64; N]) -> ppsmc::state::JointState<f64, N> {
    ppsmc::state::JointState { q, dq: [0.0; N] }
}
