//! Running a scenario: the closed loop of its plant family (the two-link arm, a serial chain,
//! dual-motor joints on either), recorded by one recorder that keeps or streams the trace
//! (decimated) and scores every sample online.

use super::build::{self, BuiltController, DualParts, PlantN, Rigid, Spec};
use super::error::{Cause, ScenarioError};
use super::joints::{ByCount, Count, Counted, DualVisitor, SpecRefs, TraceRefs, Traces, same};
use super::parts::{DynAntiBacklash, DynController, DynModel, SignalTelemetry};
use super::spec::TraceMode;
use crate::faults::FaultyIo;
use crate::io::{IdealIo, SampledIo};
use crate::metrics::RunMetrics;
use crate::output::RunRecord;
use crate::plant::dual_motor_robot::DualMotorRobot;
use crate::plant::{Disturbance, JointCoordinates, LinkDynamics, Plant};
use crate::recorder::{PhiRecorder, RecordError, Recorder, Sample, TraceRecorder};
use crate::signal::JointSignals;
use crate::simulator::{Outcome, SimError, simulate_with};
use crate::trace::Trace;
use crate::trajectory::Trajectory;
use ppsmc::antibacklash::{Apdmab, DualMotorSample, PreloadMode};
use ppsmc::controller::dual_motor::{DualMotorController, StackedTelemetry};
use ppsmc::controller::{Controller, Telemetry, TelemetrySignals};
use ppsmc::error::ControlError;
use ppsmc::performance::{ExponentialPpf, PerformanceFunction, PpfParams};
use ppsmc::state::{JointState, Reference};
use std::io::Write;

/// The disturbance of a scenario: the per-joint signals times `disturbance_scale`.
#[derive(Clone, Debug)]
pub struct ScaledSignals<const N: usize> {
    /// The signals.
    pub signals: JointSignals<N>,
    /// The factor per joint.
    pub scale: [f64; N],
}

impl<const N: usize> Disturbance<N> for ScaledSignals<N> {
    fn torque(&self, t: f64) -> [f64; N] {
        let d = self.signals.torque(t);
        core::array::from_fn(|i| d[i] * self.scale[i])
    }
}

/// The joint references of dual-motor joints for both motor groups, `[q_d, q_d]` (the
/// dual-motor controller reads the first `N` and makes the auxiliaries' `q_d*` itself).
#[derive(Clone, Debug)]
pub struct BothMotors<const N: usize, const M: usize>(pub JointSignals<N>);

impl<const N: usize, const M: usize> Trajectory<M> for BothMotors<N, M> {
    fn sample(&self, t: f64) -> Reference<f64, M> {
        let r = self.0.sample(t);
        Reference {
            q: core::array::from_fn(|i| r.q[i % N]),
            dq: core::array::from_fn(|i| r.dq[i % N]),
            ddq: core::array::from_fn(|i| r.ddq[i % N]),
        }
    }
}

/// Ideal sensors and drives, or faulty ones.
#[derive(Debug)]
pub(crate) enum ScenarioIo<const N: usize> {
    Ideal(IdealIo),
    Faulty(Box<FaultyIo<N>>),
}

impl<const N: usize> SampledIo<N> for ScenarioIo<N> {
    fn sense(&mut self, k: i64, t: f64, y: &JointState<f64, N>) -> Option<JointState<f64, N>> {
        match self {
            ScenarioIo::Ideal(io) => io.sense(k, t, y),
            ScenarioIo::Faulty(io) => io.sense(k, t, y),
        }
    }
    fn actuate(&mut self, k: i64, t: f64, command: Option<[f64; N]>, held: &[f64; N]) -> [f64; N] {
        match self {
            ScenarioIo::Ideal(io) => io.actuate(k, t, command, held),
            ScenarioIo::Faulty(io) => io.actuate(k, t, command, held),
        }
    }
    fn sample_delay(&mut self, k: i64, substeps: usize) -> usize {
        match self {
            ScenarioIo::Ideal(io) => SampledIo::<N>::sample_delay(io, k, substeps),
            ScenarioIo::Faulty(io) => io.sample_delay(k, substeps),
        }
    }
    fn latches_on_time(&self) -> bool {
        match self {
            ScenarioIo::Ideal(io) => SampledIo::<N>::latches_on_time(io),
            ScenarioIo::Faulty(io) => io.latches_on_time(),
        }
    }
    fn reset(&mut self, ts: f64) {
        match self {
            ScenarioIo::Ideal(io) => SampledIo::<N>::reset(io, ts),
            ScenarioIo::Faulty(io) => io.reset(ts),
        }
    }
}

impl<const N: usize> ScenarioIo<N> {
    fn lost(&self) -> usize {
        match self {
            ScenarioIo::Ideal(_) => 0,
            ScenarioIo::Faulty(io) => io.lost_samples(),
        }
    }
}

/// The scores of [`crate::Metrics::of`], computed sample by sample (the same sums in the same
/// order, so the same numbers) over the coordinates `idx`.
pub(crate) struct MetricsAcc {
    idx: Vec<usize>,
    limit: Vec<f64>,
    funnel: Option<ScoringFunnel>,
    len: usize,
    last_t: f64,
    viol: Vec<usize>,
    ratio: Vec<f64>,
    max_e: Vec<f64>,
    max_t: Vec<f64>,
    dsq: Vec<f64>,
    sat: Vec<usize>,
    prev_tau: Vec<f64>,
    // (t0, t1, sums, count): whole run, steady (t >= 2), horizons 10, 15, 20.
    windows: Vec<(f64, f64, Vec<f64>, usize)>,
}

impl MetricsAcc {
    pub(crate) fn new(idx: Vec<usize>, limit: Vec<f64>, funnel: Option<ScoringFunnel>) -> Self {
        let n = idx.len();
        let w = |t0: f64, t1: f64| (t0, t1, vec![0.0; n], 0usize);
        Self {
            idx,
            limit,
            funnel,
            len: 0,
            last_t: 0.0,
            viol: vec![0; n],
            ratio: vec![0.0; n],
            max_e: vec![0.0; n],
            max_t: vec![0.0; n],
            dsq: vec![0.0; n],
            sat: vec![0; n],
            prev_tau: vec![0.0; n],
            windows: vec![w(0.0, f64::INFINITY), w(2.0, f64::INFINITY), w(0.0, 10.0), w(0.0, 15.0), w(0.0, 20.0)],
        }
    }

    fn push(&mut self, t: f64, q: &[f64], q_d: &[f64], tau: &[f64]) {
        let bound = self.funnel.as_ref().map(|f| f.bound(t));
        for (j, &i) in self.idx.iter().enumerate() {
            let e = q[i] - q_d[i];
            if let Some(b) = &bound {
                if e.abs() >= b[j] {
                    self.viol[j] += 1;
                }
                self.ratio[j] = self.ratio[j].max(e.abs() / b[j]);
            }
            self.max_e[j] = self.max_e[j].max(e.abs());
            self.max_t[j] = self.max_t[j].max(tau[i].abs());
            if tau[i].abs() >= self.limit[j] * (1.0 - 1e-12) {
                self.sat[j] += 1;
            }
            if self.len > 0 {
                let d = tau[i] - self.prev_tau[j];
                self.dsq[j] += d * d;
            }
            self.prev_tau[j] = tau[i];
        }
        for (t0, t1, acc, n) in &mut self.windows {
            if t < *t0 - 1e-12 || t > *t1 + 1e-12 {
                continue;
            }
            for (j, &i) in self.idx.iter().enumerate() {
                let e = q[i] - q_d[i];
                acc[j] += e * e;
            }
            *n += 1;
        }
        self.len += 1;
        self.last_t = t;
    }

    fn finish(&self, diverged: bool) -> RunMetrics {
        let duration = if self.len == 0 { 0.0 } else { self.last_t };
        let rmse = |w: &(f64, f64, Vec<f64>, usize)| -> Vec<f64> {
            w.2.iter().map(|a| if w.3 == 0 { f64::NAN } else { (a / w.3 as f64).sqrt() }).collect()
        };
        let mut by_h = std::collections::BTreeMap::new();
        for (k, h) in [(2, 10.0), (3, 15.0), (4, 20.0)] {
            if duration >= h - 1e-9 {
                by_h.insert(format!("{h}"), rmse(&self.windows[k]));
            }
        }
        let nd = self.len.saturating_sub(1).max(1) as f64;
        RunMetrics {
            duration_s: duration,
            samples: self.len,
            rmse: rmse(&self.windows[0]),
            rmse_by_horizon: by_h,
            steady_rmse: rmse(&self.windows[1]),
            bound_violations: self.viol.clone(),
            max_bound_ratio: if self.funnel.is_some() { self.ratio.clone() } else { Vec::new() },
            max_abs_error: self.max_e.clone(),
            max_abs_torque: self.max_t.clone(),
            torque_rms_delta: self.dsq.iter().map(|s| (s / nd).sqrt()).collect(),
            saturated_fraction: self.sat.iter().map(|&s| s as f64 / self.len.max(1) as f64).collect(),
            diverged,
        }
    }
}

/// What a plant family adds to the common recording.
pub(crate) trait Probe<const N: usize, P: Plant<N>, Tel> {
    /// Φ at this sample, if recorded.
    fn phi(&mut self, s: &Sample<'_, N, P, Tel>) -> Option<[f64; N]>;
    /// The reference recorded as `q_d` (dual-motor joints: the auxiliaries' `q_d*`).
    fn reference(&self, s: &Sample<'_, N, P, Tel>) -> [f64; N] {
        s.reference.q
    }
    /// Further per-sample statistics.
    fn observe(&mut self, _s: &Sample<'_, N, P, Tel>) {}
}

/// Φ against the controller's model, or nothing.
pub(crate) struct RigidProbe<const N: usize>(pub Option<PhiRecorder<DynModel<N>, N>>);

impl<const N: usize, P: Plant<N>, Tel> Probe<N, P, Tel> for RigidProbe<N>
where
    P::State: JointCoordinates<N>,
{
    fn phi(&mut self, s: &Sample<'_, N, P, Tel>) -> Option<[f64; N]> {
        self.0.as_ref().map(|p| p.phi_of(s.plant, s.t, s.state, s.applied))
    }
}

/// Writes the trace as CSV rows as they come.
struct CsvStream<'w> {
    w: &'w mut dyn Write,
    header: bool,
    error: Option<std::io::Error>,
}

/// The one recorder of scenario runs.
pub(crate) struct ScenarioRecorder<'w, const N: usize, Pr> {
    probe: Pr,
    every: usize,
    mode: TraceMode,
    budget: u64,
    phi_on: bool,
    signals: usize,
    trace: Trace<N>,
    phi: Vec<[f64; N]>,
    stream: Option<CsvStream<'w>>,
    accs: Vec<MetricsAcc>,
}

impl<'w, const N: usize, Pr> ScenarioRecorder<'w, N, Pr> {
    fn write_row<Tel: TelemetrySignals<f64, N>>(
        &mut self,
        t: f64,
        y: &JointState<f64, N>,
        q_d: &[f64; N],
        tau: &[f64; N],
        tel: &Tel,
        phi: Option<[f64; N]>,
    ) {
        let Some(st) = &mut self.stream else { return };
        if st.error.is_some() {
            return;
        }
        let mut line = String::with_capacity(32 * N * 10);
        use std::fmt::Write as _;
        if !st.header {
            line.push('t');
            let mut names: Vec<&'static str> = vec!["q", "qd", "dq", "e", "tau", "est", "bound"];
            tel.for_each_signal(&mut |n, _| names.push(n));
            if phi.is_some() {
                names.push("phi");
            }
            for n in names {
                for j in 1..=N {
                    line.push(',');
                    line.push_str(&crate::csv::column(n, j));
                }
            }
            line.push('\n');
            st.header = true;
        }
        let c = tel.common();
        let e: [f64; N] = core::array::from_fn(|i| y.q[i] - q_d[i]);
        let _ = write!(line, "{t}");
        let mut put = |v: &[f64; N]| {
            for x in v {
                let _ = write!(line, ",{x}");
            }
        };
        for r in [&y.q, q_d, &y.dq, &e, tau, &c.estimate, &c.bound] {
            put(r);
        }
        tel.for_each_signal(&mut |_, v| put(v));
        if let Some(p) = &phi {
            put(p);
        }
        line.push('\n');
        if let Err(e) = st.w.write_all(line.as_bytes()) {
            st.error = Some(e);
        }
    }
}

impl<'w, const N: usize, P, Tel, Pr> Recorder<N, P, Tel> for ScenarioRecorder<'w, N, Pr>
where
    P: Plant<N>,
    Tel: TelemetrySignals<f64, N>,
    Pr: Probe<N, P, Tel>,
{
    fn begin(&mut self, samples: usize) -> Result<(), RecordError> {
        if self.mode == TraceMode::Memory {
            let kept = samples.div_ceil(self.every);
            let per = TraceRecorder::<N>::bytes_per_sample(self.signals) + if self.phi_on { 8 * N as u64 } else { 0 };
            let bytes = (kept as u64).saturating_mul(per);
            if bytes > self.budget {
                return Err(RecordError::OverBudget { samples: kept, bytes, budget: self.budget });
            }
            self.trace = Trace::with_capacity(kept);
            if self.phi_on {
                self.phi = Vec::with_capacity(kept);
            }
        }
        Ok(())
    }

    fn record(&mut self, s: &Sample<'_, N, P, Tel>) {
        let q_d = self.probe.reference(s);
        for acc in &mut self.accs {
            acc.push(s.t, &s.truth.q, &q_d, s.applied);
        }
        self.probe.observe(s);
        if s.k % self.every != 0 || self.mode == TraceMode::None {
            return;
        }
        let phi = if self.phi_on { self.probe.phi(s) } else { None };
        match self.mode {
            TraceMode::Memory => {
                let tel = s.telemetry.common();
                let tr = &mut self.trace;
                tr.t.push(s.t);
                tr.q.push(s.truth.q);
                tr.dq.push(s.truth.dq);
                tr.q_d.push(q_d);
                tr.tau.push(*s.applied);
                tr.estimate.push(tel.estimate);
                tr.bound.push(tel.bound);
                tr.controlled.push(s.command.is_some());
                let cap = tr.t.capacity();
                let mut i = 0;
                s.telemetry.for_each_signal(&mut |name, v| {
                    if i == tr.signals.len() {
                        tr.signals.push((name, Vec::with_capacity(cap)));
                    }
                    if let Some((_, data)) = tr.signals.get_mut(i) {
                        data.push(*v);
                    }
                    i += 1;
                });
                if let Some(p) = phi {
                    self.phi.push(p);
                }
            }
            TraceMode::Csv => self.write_row(s.t, s.truth, &q_d, s.applied, s.telemetry, phi),
            TraceMode::None => {}
        }
    }
}

/// A trace of any coordinate count: implemented by every [`Trace<N>`].
trait ErasedTrace: Send + Sync + std::fmt::Debug {
    fn typed(&self) -> ByCount<TraceRefs<'_>>;
    fn into_typed(self: Box<Self>) -> ByCount<Traces>;
    fn write_csv(&self, every: usize, w: &mut dyn Write) -> std::io::Result<()>;
    #[cfg(feature = "plot")]
    fn figures(&self, dir: &std::path::Path, tag: &str, label: &str) -> std::io::Result<Vec<std::path::PathBuf>>;
}

impl<const N: usize> ErasedTrace for Trace<N>
where
    Count<N>: Counted<N>,
{
    fn typed(&self) -> ByCount<TraceRefs<'_>> {
        <Count<N> as Counted<N>>::wrap::<TraceRefs<'_>>(self)
    }
    fn into_typed(self: Box<Self>) -> ByCount<Traces> {
        <Count<N> as Counted<N>>::wrap::<Traces>(*self)
    }
    fn write_csv(&self, every: usize, w: &mut dyn Write) -> std::io::Result<()> {
        crate::csv::write_trace_every(self, every, w)
    }
    #[cfg(feature = "plot")]
    fn figures(&self, dir: &std::path::Path, tag: &str, label: &str) -> std::io::Result<Vec<std::path::PathBuf>> {
        crate::figures::standard_figures(dir, tag, &[(label, self)])
    }
}

/// A recorded trace of any joint count.
pub struct RunTrace {
    inner: Box<dyn ErasedTrace>,
}

impl std::fmt::Debug for RunTrace {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "RunTrace {{ coordinates: {} }}", self.coordinates())
    }
}

impl RunTrace {
    fn new<const N: usize>(trace: Trace<N>) -> Self
    where
        Count<N>: Counted<N>,
    {
        Self { inner: Box::new(trace) }
    }

    /// Coordinates per sample (joints, or motors of dual-motor joints).
    pub fn coordinates(&self) -> usize {
        self.inner.typed().count()
    }

    /// The trace, if it has `N` coordinates.
    pub fn get<const N: usize>(&self) -> Option<&Trace<N>>
    where
        Count<N>: Counted<N>,
    {
        <Count<N> as Counted<N>>::unwrap::<TraceRefs<'_>>(self.inner.typed())
    }

    /// The trace of its own coordinate count (match it, or [`ByCount::visit`] it).
    pub fn typed(&self) -> ByCount<TraceRefs<'_>> {
        self.inner.typed()
    }

    /// The trace, if it has `N` coordinates.
    pub fn into_inner<const N: usize>(self) -> Option<Trace<N>>
    where
        Count<N>: Counted<N>,
    {
        <Count<N> as Counted<N>>::unwrap::<Traces>(self.inner.into_typed())
    }

    /// Writes the trace as CSV ([`crate::csv::write_trace_every`]).
    pub fn write_csv(&self, every: usize, w: &mut dyn Write) -> std::io::Result<()> {
        self.inner.write_csv(every, w)
    }

    /// The standard SVG figures of the trace ([`crate::figures::standard_figures`]).
    #[cfg(feature = "plot")]
    pub fn figures(&self, dir: &std::path::Path, tag: &str, label: &str) -> std::io::Result<Vec<std::path::PathBuf>> {
        self.inner.figures(dir, tag, label)
    }
}

/// A finished scenario run, in memory.
#[derive(Debug)]
#[non_exhaustive]
pub struct ScenarioRun {
    /// The `summary.json` entry: scenario, controller label, scores and any further fields.
    pub record: RunRecord,
    /// The scores (also in `record`).
    pub metrics: RunMetrics,
    /// How the run ended.
    pub outcome: Outcome,
    /// The trace (`[output] trace = "memory"`).
    pub trace: Option<RunTrace>,
    /// Samples the faulty fieldbus lost.
    pub lost_samples: usize,
    /// Joints of the plant.
    pub joints: usize,
    /// The funnel `metrics` scored the run against (`bound_violations`, `max_bound_ratio`).
    pub scoring: ScoringFunnel,
}

/// How to run: where a streamed trace goes, and which faults seed to use.
#[derive(Default)]
pub struct RunOptions<'w> {
    /// The destination of `[output] trace = "csv"`.
    pub csv: Option<&'w mut dyn Write>,
    /// Replaces `faults.seed` (a sweep seeds every run's fault streams).
    pub faults_seed: Option<u64>,
}

impl std::fmt::Debug for RunOptions<'_> {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("RunOptions").field("csv", &self.csv.is_some()).finish()
    }
}

fn sim_err(e: SimError) -> ScenarioError {
    match &e {
        SimError::Record(_) => ScenarioError::at(
            "sim.duration",
            Cause::Invalid(format!(
                "{}: {} (set [output] every = K to keep every K-th sample, trace = \"csv\" to stream it to a file, \
                 trace = \"none\" to keep scores only, or raise [output] budget)",
                e,
                std::error::Error::source(&e).map(|s| s.to_string()).unwrap_or_default()
            )),
        ),
        SimError::Start(ControlError::InitialErrorOutsideFunnel { joint, .. }) => {
            let j = *joint;
            ScenarioError::at(format!("initial.q[{j}]"), Cause::Sim(e))
        }
        _ => ScenarioError::new(None, Cause::Sim(e)),
    }
}

fn io_of<const N: usize>(
    spec_faults: &Option<crate::faults::FaultConfig>,
    seed: Option<u64>,
) -> Result<ScenarioIo<N>, ScenarioError> {
    match spec_faults {
        None => Ok(ScenarioIo::Ideal(IdealIo)),
        Some(f) => {
            let f = crate::faults::FaultConfig { seed: seed.unwrap_or(f.seed), ..*f };
            Ok(ScenarioIo::Faulty(Box::new(FaultyIo::new(f).map_err(|e| build::param("faults", e))?)))
        }
    }
}

/// The funnel a run is scored against: `[score] funnel`, else the controller's own, else
/// Table 2 — the exponential funnel of eq 36, `ρ(t) = (μ0 − μ) e^{−a t} + μ`, bound `ε_i ρ(t)`,
/// started at the controller's first sample. Per scored coordinate: the joints (the primaries
/// of dual-motor joints), or all motors (`all_motors`: each joint's ε for both its motors).
#[derive(Clone, Debug, PartialEq)]
pub struct ScoringFunnel {
    /// `a`, `μ0`, `μ` and one `ε` per joint.
    pub params: FunnelParams,
    /// `ε` per scored coordinate.
    pub epsilon: Vec<f64>,
    /// The time `ρ` starts from (s): the controller's first sample (negative with a preroll).
    pub start: f64,
    ppf: ExponentialPpf<f64, 1>,
}

/// An exponential funnel's parameters of any joint count.
#[derive(Clone, Debug, PartialEq)]
pub struct FunnelParams {
    /// Convergence rate `a` (1/s).
    pub a: f64,
    /// Initial radius `μ0`.
    pub mu0: f64,
    /// Steady-state radius `μ`.
    pub mu: f64,
    /// `ε` per joint.
    pub epsilon: Vec<f64>,
}

impl ScoringFunnel {
    fn new<const N: usize>(p: PpfParams<f64, N>, start: f64, all_motors: bool) -> Result<Self, ScenarioError> {
        let ppf = ExponentialPpf::new(PpfParams { a: p.a, mu0: p.mu0, mu: p.mu, epsilon: [1.0] })
            .map_err(|e| build::param("score.funnel", e))?;
        let per_joint = p.epsilon.iter().copied();
        let epsilon = if all_motors { per_joint.clone().chain(per_joint).collect() } else { per_joint.collect() };
        let params = FunnelParams { a: p.a, mu0: p.mu0, mu: p.mu, epsilon: p.epsilon.to_vec() };
        Ok(Self { params, epsilon, start, ppf })
    }

    /// The bound `ε_i ρ(t − start)` per scored coordinate at time `t` (s): a sample counts as a
    /// violation where `|e_i| ≥` this.
    pub fn bound(&self, t: f64) -> Vec<f64> {
        let rho = PerformanceFunction::<f64, 1>::envelope(&self.ppf, t - self.start).rho;
        self.epsilon.iter().map(|e| e * rho).collect()
    }

    /// The same funnel for both motors of every dual-motor joint.
    fn all_motors(&self) -> Self {
        let e = self.params.epsilon.iter().copied();
        Self { epsilon: e.clone().chain(e).collect(), ..self.clone() }
    }
}

/// The funnel parameters a run is scored against.
fn score_funnel<const N: usize>(spec: &Spec<N>, own: Option<PpfParams<f64, N>>) -> PpfParams<f64, N> {
    spec.score.funnel.or(own).unwrap_or_default()
}

/// The funnel a spec's runs are scored against (its controller built for its own funnel).
pub(crate) fn scoring_funnel<const N: usize>(spec: &Spec<N>) -> Result<ScoringFunnel, ScenarioError>
where
    Count<N>: Counted<N>,
{
    let own = if spec.is_dual_motor() {
        build::dual_parts(spec)?.primary.funnel
    } else {
        build::controller(&spec.controller, "controller", &build::Ctl { spec, side: None })?.funnel
    };
    let start = spec.sim.config().schedule(spec.sim.ts).map_err(sim_err)?.first as f64 * spec.sim.ts;
    ScoringFunnel::new(score_funnel(spec, own), start, false)
}

/// The joints' names: the URDF's moving joints base to tip, else `joint1`, `joint2`, ….
pub(crate) fn joint_names<const N: usize>(spec: &Spec<N>) -> Vec<String> {
    let rigid = match &spec.plant {
        PlantN::Rigid(r) | PlantN::DualMotor { load: r, .. } => r,
    };
    match rigid {
        #[cfg(feature = "urdf")]
        Rigid::Urdf(u) => u.joint_names.to_vec(),
        _ => (1..=N).map(|j| format!("joint{j}")).collect(),
    }
}

fn recorder<'w, const N: usize, Pr>(
    spec_output: &super::spec::OutputSpec,
    phi_on: bool,
    signals: usize,
    probe: Pr,
    csv: Option<&'w mut dyn Write>,
    accs: Vec<MetricsAcc>,
) -> Result<ScenarioRecorder<'w, N, Pr>, ScenarioError> {
    let mode = spec_output.trace;
    let stream = match (mode, csv) {
        (TraceMode::Csv, Some(w)) => Some(CsvStream { w, header: false, error: None }),
        (TraceMode::Csv, None) => {
            return Err(ScenarioError::invalid(
                "output.trace",
                "trace = \"csv\" streams the trace to a file: run with a destination (ppsmc run writes DIR/traces/)",
            ));
        }
        _ => None,
    };
    Ok(ScenarioRecorder {
        probe,
        every: spec_output.every,
        mode,
        budget: spec_output.budget,
        phi_on: phi_on && mode != TraceMode::None,
        signals,
        trace: Trace::default(),
        phi: Vec::new(),
        stream,
        accs,
    })
}

/// Whether a memory trace of this scenario would fit its budget (checked before any run).
pub(crate) fn check_budget<const N: usize>(
    spec: &Spec<N>,
    coords: usize,
    signals: usize,
    phi: bool,
) -> Result<(), ScenarioError> {
    if spec.output.trace != TraceMode::Memory {
        return Ok(());
    }
    let sched = spec.sim.config().schedule(spec.sim.ts).map_err(sim_err)?;
    let kept = sched.recorded().div_ceil(spec.output.every);
    let per = (8 + 1 + 8 * coords * (6 + signals + usize::from(phi))) as u64;
    let bytes = (kept as u64).saturating_mul(per);
    if bytes > spec.output.budget {
        return Err(sim_err(SimError::Record(RecordError::OverBudget {
            samples: kept,
            bytes,
            budget: spec.output.budget,
        })));
    }
    Ok(())
}

fn finish_trace<'w, const N: usize, Pr>(
    rec: ScenarioRecorder<'w, N, Pr>,
) -> Result<(Option<RunTrace>, Vec<MetricsAcc>, Pr), ScenarioError>
where
    Count<N>: Counted<N>,
{
    let ScenarioRecorder { probe, mode, phi_on, mut trace, phi, stream, accs, .. } = rec;
    if let Some(st) = stream {
        if let Some(e) = st.error {
            return Err(ScenarioError::new(Some("output.trace".into()), Cause::Io(e)));
        }
        st.w.flush().map_err(|e| ScenarioError::new(Some("output.trace".into()), Cause::Io(e)))?;
    }
    let tr = if mode == TraceMode::Memory {
        if phi_on && !phi.is_empty() {
            trace.set_signal("phi", phi);
        }
        Some(RunTrace::new(trace))
    } else {
        None
    };
    Ok((tr, accs, probe))
}

/// Builds the plant-independent pieces of a rigid run and runs it on `plant`.
fn run_rigid_on<const N: usize, P>(
    spec: &Spec<N>,
    plant: &P,
    opts: RunOptions<'_>,
) -> Result<ScenarioRun, ScenarioError>
where
    Count<N>: Counted<N>,
    P: Plant<N>,
    P::State: JointCoordinates<N> + From<JointState<f64, N>>,
{
    let built = build::controller(&spec.controller, "controller", &build::Ctl { spec, side: None })?;
    let BuiltController { mut controller, model, funnel } = built;
    let label = build::label_of(&spec.controller, "ppsmc");
    let traj = JointSignals(spec.reference.clone());
    let signals = controller.telemetry().signals();
    let phi_on = spec.output.phi;
    let start = spec.sim.config().schedule(spec.sim.ts).map_err(sim_err)?.first as f64 * spec.sim.ts;
    let scoring = ScoringFunnel::new(score_funnel(spec, funnel), start, false)?;
    let acc = MetricsAcc::new((0..N).collect(), spec.torque_limit.to_vec(), Some(scoring.clone()));
    let probe = RigidProbe(phi_on.then(|| PhiRecorder::new(model)));
    let mut rec = recorder::<N, _>(&spec.output, phi_on, signals, probe, opts.csv, vec![acc])?;
    let mut io = io_of::<N>(&spec.faults, opts.faults_seed)?;
    let outcome = simulate_with(plant, &mut controller, &traj, spec.initial, &spec.sim.config(), &mut io, &mut rec)
        .map_err(sim_err)?;
    let (trace, accs, _) = finish_trace(rec)?;
    let metrics = accs[0].finish(outcome.diverged());
    let record = RunRecord::new(spec.name.clone(), label, metrics.clone());
    Ok(ScenarioRun { record, metrics, outcome, trace, lost_samples: io.lost(), joints: N, scoring })
}

fn disturbance<const N: usize>(spec: &Spec<N>) -> ScaledSignals<N> {
    ScaledSignals { signals: JointSignals(spec.disturbance.clone()), scale: spec.disturbance_scale }
}

/// The rigid two-link arm of a spec (`N = 2`).
pub(crate) fn two_link_plant(
    spec: &Spec<2>,
    s: &super::spec::TwoLinkArmSpec,
) -> Result<crate::plant::two_link_arm::TwoLinkArm<ScaledSignals<2>>, ScenarioError> {
    crate::plant::two_link_arm::TwoLinkArm::new(build::two_link_params(s), disturbance(spec))
        .map_err(|e| build::param("plant", e))
}

/// The rigid serial chain of a spec.
#[cfg(feature = "urdf")]
pub(crate) fn chain_plant<const N: usize>(
    spec: &Spec<N>,
    u: &build::UrdfPlant<N>,
    path: &str,
) -> Result<crate::plant::serial_chain_arm::SerialChainArm<N, ScaledSignals<N>>, ScenarioError> {
    use crate::plant::serial_chain_arm::SerialChainArm;
    let truth = build::truth_chain(u, path)?;
    let mut p = SerialChainArm::new(truth, disturbance(spec));
    if u.spec.check_limits {
        p = p.with_position_limits();
    }
    if let Some(f) = build::urdf_friction(&u.spec.friction, path)? {
        p = p.with_friction(f).map_err(|e| build::param(path, e))?;
    }
    if let Some(c) = &u.spec.payload_change {
        let payload =
            c.mass.map(|mass| build::link_inertial(&super::spec::PayloadSpec { mass, com: c.com, inertia: c.inertia }));
        p = p.with_payload_change(c.time, payload).map_err(|e| build::param(&format!("{path}.payload_change"), e))?;
    }
    Ok(p)
}

/// Runs a rigid plant of `N` joints.
pub(crate) fn run_rigid<const N: usize>(spec: &Spec<N>, opts: RunOptions<'_>) -> Result<ScenarioRun, ScenarioError>
where
    Count<N>: Counted<N>,
{
    let PlantN::Rigid(r) = &spec.plant else { unreachable!("rigid plant") };
    match r {
        Rigid::TwoLinkArm(s) => {
            let spec2 = two_joints(spec)?;
            let plant = two_link_plant(spec2, s)?;
            run_rigid_on::<2, _>(spec2, &plant, opts)
        }
        #[cfg(feature = "urdf")]
        Rigid::Urdf(u) => {
            let plant = chain_plant(spec, u, "plant")?;
            run_rigid_on(spec, &plant, opts)
        }
        _ => Err(ScenarioError::invalid("plant.kind", "not a rigid plant")),
    }
}

/// The controller of a rigid spec, alone (for a controller-only API).
pub(crate) fn rigid_controller<const N: usize>(spec: &Spec<N>) -> Result<DynController<N>, ScenarioError>
where
    Count<N>: Counted<N>,
{
    Ok(build::controller(&spec.controller, "controller", &build::Ctl { spec, side: None })?.controller)
}

/// Checks a rigid spec: builds its plant and controller, starts the controller on the initial
/// state and checks the trace budget.
pub(crate) fn check_rigid<const N: usize>(spec: &Spec<N>) -> Result<(), ScenarioError>
where
    Count<N>: Counted<N>,
{
    let PlantN::Rigid(r) = &spec.plant else { unreachable!("rigid plant") };
    match r {
        Rigid::TwoLinkArm(s) => {
            two_link_plant(two_joints(spec)?, s)?;
        }
        #[cfg(feature = "urdf")]
        Rigid::Urdf(u) => {
            chain_plant(spec, u, "plant")?;
            if u.spec.check_limits {
                reference_within_limits(spec, u)?;
            }
        }
        _ => return Err(ScenarioError::invalid("plant.kind", "not a rigid plant")),
    }
    let mut c = rigid_controller(spec)?;
    let signals = c.telemetry().signals();
    let t0 = spec.sim.config().schedule(spec.sim.ts).map_err(sim_err)?.first as f64 * spec.sim.ts;
    let r0 = JointSignals(spec.reference.clone()).sample(t0);
    c.start(t0, &r0, &spec.initial).map_err(|e| start_err(e, N))?;
    check_budget(spec, N, signals, spec.output.phi)
}

/// The reference, sampled at `Ts`, inside the URDF's finite joint position limits and its speed
/// limits (a placeholder speed of 0 or above 100 rad/s is not checked); the error names the
/// joint, the time and the limit, and the opt-out `plant.check_limits = false`.
#[cfg(feature = "urdf")]
fn reference_within_limits<const N: usize>(
    spec: &Spec<N>,
    u: &super::build::UrdfPlant<N>,
) -> Result<(), ScenarioError> {
    let ts = spec.sim.ts;
    let n = (spec.sim.duration / ts).round().max(1.0) as usize;
    let joints = u.chain.joints();
    for (i, sig) in spec.reference.iter().enumerate() {
        let (lo, hi, v) = (joints[i].lower, joints[i].upper, u.velocities[i]);
        for k in 0..=n {
            let t = k as f64 * ts;
            let (q, dq, _) = sig.eval(t);
            let name = &u.joint_names[i];
            let what = if lo.is_finite() && q < lo {
                Some(format!("q_d = {q:.4} rad below the URDF's lower limit {lo:.4} rad"))
            } else if hi.is_finite() && q > hi {
                Some(format!("q_d = {q:.4} rad above the URDF's upper limit {hi:.4} rad"))
            } else if v > 0.0 && v <= build::PLACEHOLDER_SPEED && dq.abs() > v {
                Some(format!("|q̇_d| = {:.4} rad/s above the URDF's velocity limit {v:.4} rad/s", dq.abs()))
            } else {
                None
            };
            if let Some(w) = what {
                return Err(ScenarioError::invalid(
                    format!("reference[{i}]"),
                    format!(
                        "joint `{name}` at t = {t:.4} s: {w} (the robot cannot follow it; \
                         plant.check_limits = false runs it anyway)"
                    ),
                ));
            }
        }
    }
    Ok(())
}

fn start_err(e: ControlError, n: usize) -> ScenarioError {
    match e {
        ControlError::InitialErrorOutsideFunnel { joint, .. } => {
            let j = joint % n;
            ScenarioError::at(
                format!("initial.q[{j}]"),
                Cause::Invalid(format!("{e}; move q(0) closer to q_d(0) or widen controller.funnel")),
            )
        }
        other => ScenarioError::new(Some("controller".into()), Cause::Control(other)),
    }
}

/// The spec of the two-link arm as the `Spec<2>` it is.
fn two_joints<const N: usize>(spec: &Spec<N>) -> Result<&Spec<2>, ScenarioError>
where
    Count<N>: Counted<N>,
{
    same::<SpecRefs<'_>, N, 2>(spec).ok_or_else(|| joint_count("plant", N, 2))
}

/// A plant of a fixed joint count in a spec of another (refused when the file is parsed).
fn joint_count(path: &str, n: usize, fixed: usize) -> ScenarioError {
    ScenarioError::invalid(path, format!("this plant has {fixed} joints, the scenario {n}"))
}

/// `DynLoad<N>`.
struct Loads;
impl super::joints::Family for Loads {
    type Of<const N: usize> = DynLoad<N>;
}

/// Any load of dual-motor joints.
pub(crate) struct DynLoad<const N: usize>(pub Box<dyn LinkDynamics<N>>);

impl<const N: usize> LinkDynamics<N> for DynLoad<N> {
    fn acceleration(&self, t: f64, q: &[f64; N], dq: &[f64; N], tau: &[f64; N]) -> [f64; N] {
        self.0.acceleration(t, q, dq, tau)
    }
}

pub(crate) fn dual_plant<const N: usize>(spec: &Spec<N>) -> Result<DualMotorRobot<DynLoad<N>, N>, ScenarioError>
where
    Count<N>: Counted<N>,
{
    let PlantN::DualMotor { load, gears } = &spec.plant else { unreachable!("dual-motor plant") };
    let load: DynLoad<N> = match load {
        Rigid::TwoLinkArm(s) => {
            let arm = two_link_plant(two_joints(spec)?, s)?;
            same::<Loads, 2, N>(DynLoad(Box::new(arm))).ok_or_else(|| joint_count("plant.load", N, 2))?
        }
        #[cfg(feature = "urdf")]
        Rigid::Urdf(u) => DynLoad(Box::new(chain_plant(spec, u, "plant.load")?)),
        Rigid::Inertia(s) => {
            let one = same::<SpecRefs<'_>, N, 1>(spec).ok_or_else(|| joint_count("plant.load", N, 1))?;
            let l = crate::plant::dual_motor_robot::InertiaLoad::new(s.inertia, s.friction, disturbance(one))
                .map_err(|e| build::param("plant.load", e))?;
            same::<Loads, 1, N>(DynLoad(Box::new(l))).ok_or_else(|| joint_count("plant.load", N, 1))?
        }
        #[cfg(not(feature = "urdf"))]
        _ => return Err(ScenarioError::invalid("plant.load.kind", "URDF loads need feature `urdf`")),
    };
    DualMotorRobot::with_load(load, gears.primary, gears.auxiliary, gears.measurement, gears.engagement)
        .map_err(|e| build::param("plant", e))
}

/// A dual-motor controller that reports its anti-backlash state with its telemetry.
#[derive(Clone, Debug)]
pub(crate) struct DualReporting<const N: usize>(
    pub DualMotorController<f64, N, DynController<N>, DynController<N>, DynAntiBacklash<N>>,
);

/// Telemetry of [`DualReporting`]: both motor groups' and the anti-backlash state.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) struct DualTel<const N: usize, S> {
    pub motors: S,
    pub modes: [PreloadMode; N],
    pub offset: [f64; N],
    pub aux_reference: [f64; N],
    pub last: Option<DualMotorSample<f64, N>>,
}

impl<const N: usize, const M: usize, S: TelemetrySignals<f64, M>> TelemetrySignals<f64, M> for DualTel<N, S> {
    fn common(&self) -> Telemetry<f64, M> {
        self.motors.common()
    }
    fn for_each_signal(&self, visit: &mut dyn FnMut(&'static str, &[f64; M])) {
        self.motors.for_each_signal(visit)
    }
}

/// Per-joint statistics of dual-motor joints (the twin's summary fields).
pub(crate) struct DualProbe<const N: usize> {
    startup: f64,
    nominal: [f64; N],
    samples: usize,
    after: usize,
    rmse_j: [f64; N],
    contact: [usize; N],
    fc: [usize; N],
    pre: [f64; N],
    pre_proxy: [f64; N],
    squeeze: [f64; N],
}

impl<const N: usize, const M: usize> Controller<f64, M> for DualReporting<N> {
    type Telemetry = DualTel<N, StackedTelemetry<SignalTelemetry<N>, SignalTelemetry<N>, N>>;
    fn period(&self) -> f64 {
        Controller::<f64, M>::period(&self.0)
    }
    fn start(&mut self, t0: f64, r: &Reference<f64, M>, y0: &JointState<f64, M>) -> Result<(), ControlError> {
        Controller::<f64, M>::start(&mut self.0, t0, r, y0)
    }
    fn update(&mut self, t: f64, r: &Reference<f64, M>, y: &JointState<f64, M>) -> Result<[f64; M], ControlError> {
        Controller::<f64, M>::update(&mut self.0, t, r, y)
    }
    fn reset(&mut self) {
        Controller::<f64, M>::reset(&mut self.0)
    }
    fn telemetry(&self) -> Self::Telemetry {
        DualTel {
            motors: Controller::<f64, M>::telemetry(&self.0),
            modes: self.0.modes(),
            offset: self.0.offset(),
            aux_reference: self.0.auxiliary_reference().q,
            last: self.0.last_sample(),
        }
    }
}

impl<const N: usize, const M: usize, S> Probe<M, DualMotorRobot<DynLoad<N>, N>, DualTel<N, S>> for DualProbe<N> {
    fn phi(&mut self, _s: &Sample<'_, M, DualMotorRobot<DynLoad<N>, N>, DualTel<N, S>>) -> Option<[f64; M]> {
        None
    }
    fn reference(&self, s: &Sample<'_, M, DualMotorRobot<DynLoad<N>, N>, DualTel<N, S>>) -> [f64; M] {
        core::array::from_fn(|i| if i < N { s.reference.q[i] } else { s.telemetry.aux_reference[i - N] })
    }
    fn observe(&mut self, s: &Sample<'_, M, DualMotorRobot<DynLoad<N>, N>, DualTel<N, S>>) {
        let (plant, x, tel) = (s.plant, s.state, s.telemetry);
        let flanks = plant.on_own_flanks(x);
        let (preload, proxy) = match &tel.last {
            Some(d) => {
                (core::array::from_fn(|i| (-d.tau_primary[i]).min(d.tau_auxiliary[i])), Apdmab::<f64, N>::preload(d))
            }
            None => ([0.0; N], [0.0; N]),
        };
        for i in 0..N {
            let ej = x[2 * N + i] - s.reference.q[i];
            self.rmse_j[i] += ej * ej;
            self.squeeze[i] = self.squeeze[i].max((tel.offset[i] - self.nominal[i]).abs());
        }
        self.samples += 1;
        if s.t >= self.startup - 1e-12 {
            self.after += 1;
            for i in 0..N {
                self.contact[i] += flanks[i] as usize;
                self.fc[i] += (tel.modes[i] == PreloadMode::ForceControl) as usize;
                self.pre[i] += preload[i];
                self.pre_proxy[i] += proxy[i];
            }
        }
    }
}

/// Runs dual-motor joints.
pub(crate) fn run_dual<const N: usize>(spec: &Spec<N>, opts: RunOptions<'_>) -> Result<ScenarioRun, ScenarioError>
where
    Count<N>: Counted<N>,
{
    struct Run<'w>(RunOptions<'w>);
    impl DualVisitor for Run<'_> {
        type Output = Result<ScenarioRun, ScenarioError>;
        fn visit<const N: usize, const M: usize>(self, spec: &Spec<N>) -> Self::Output
        where
            Count<N>: Counted<N>,
            Count<M>: Counted<M>,
        {
            run_dual_n::<N, M>(spec, self.0)
        }
    }
    <Count<N> as Counted<N>>::dual(spec, Run(opts))?
}

/// Checks dual-motor joints.
pub(crate) fn check_dual<const N: usize>(spec: &Spec<N>) -> Result<(), ScenarioError>
where
    Count<N>: Counted<N>,
{
    struct Check;
    impl DualVisitor for Check {
        type Output = Result<(), ScenarioError>;
        fn visit<const N: usize, const M: usize>(self, spec: &Spec<N>) -> Self::Output
        where
            Count<N>: Counted<N>,
            Count<M>: Counted<M>,
        {
            check_dual_n::<N, M>(spec)
        }
    }
    <Count<N> as Counted<N>>::dual(spec, Check)?
}

/// The controller of dual-motor joints, alone.
pub(crate) fn dual_controller<const N: usize>(spec: &Spec<N>) -> Result<Box<dyn super::SliceController>, ScenarioError>
where
    Count<N>: Counted<N>,
{
    struct Alone;
    impl DualVisitor for Alone {
        type Output = Result<Box<dyn super::SliceController>, ScenarioError>;
        fn visit<const N: usize, const M: usize>(self, spec: &Spec<N>) -> Self::Output
        where
            Count<N>: Counted<N>,
            Count<M>: Counted<M>,
        {
            let c = dual_compose::<N>(spec)?.0;
            Ok(Box::new(super::Slice::<M, _>(c)))
        }
    }
    <Count<N> as Counted<N>>::dual(spec, Alone)?
}

fn dual_compose<const N: usize>(spec: &Spec<N>) -> Result<(DualReporting<N>, DualParts<N>), ScenarioError>
where
    Count<N>: Counted<N>,
{
    let parts = build::dual_parts(spec)?;
    let c = DualMotorController::new(
        parts.primary.controller.clone(),
        parts.auxiliary.controller.clone(),
        parts.strategy.clone(),
    )
    .map_err(|e| build::param("controller", e))?;
    Ok((DualReporting(c), parts))
}

fn dual_label<const N: usize>(spec: &Spec<N>) -> String {
    match spec.controller.get("label") {
        Some(toml::Value::String(l)) => l.clone(),
        _ => {
            let p = spec.controller.get("primary").and_then(|v| v.as_table()).cloned().unwrap_or_default();
            build::label_of(&p, "ppsmc")
        }
    }
}

fn check_dual_n<const N: usize, const M: usize>(spec: &Spec<N>) -> Result<(), ScenarioError>
where
    Count<N>: Counted<N>,
{
    let plant = dual_plant(spec)?;
    let (mut c, _) = dual_compose(spec)?;
    let t0 = spec.sim.config().schedule(spec.sim.ts).map_err(sim_err)?.first as f64 * spec.sim.ts;
    let traj = BothMotors::<N, M>(JointSignals(spec.reference.clone()));
    let x0 = plant.rest_state(spec.initial.q);
    let y0 = Plant::<M>::measure(&plant, &x0);
    c.start(t0, &traj.sample(t0), &y0).map_err(|e| start_err(e, N))?;
    let mut signals = 0;
    TelemetrySignals::<f64, M>::for_each_signal(&Controller::<f64, M>::telemetry(&c), &mut |_, _| signals += 1);
    check_budget(spec, M, signals, false)
}

fn run_dual_n<const N: usize, const M: usize>(
    spec: &Spec<N>,
    opts: RunOptions<'_>,
) -> Result<ScenarioRun, ScenarioError>
where
    Count<N>: Counted<N>,
    Count<M>: Counted<M>,
{
    let plant = dual_plant(spec)?;
    let (mut c, parts) = dual_compose(spec)?;
    let PlantN::DualMotor { gears, .. } = &spec.plant else { unreachable!() };
    let nominal: [f64; N] = core::array::from_fn(|i| gears.primary[i].backlash + gears.auxiliary[i].backlash);
    let traj = BothMotors::<N, M>(JointSignals(spec.reference.clone()));
    let sched = spec.sim.config().schedule(spec.sim.ts).map_err(sim_err)?;
    let start = sched.first as f64 * spec.sim.ts;
    let scoring = ScoringFunnel::new(score_funnel(spec, parts.primary.funnel), start, false)?;
    let primaries = MetricsAcc::new((0..N).collect(), spec.torque_limit.to_vec(), Some(scoring.clone()));
    let lim2: Vec<f64> = spec.torque_limit.iter().chain(spec.torque_limit.iter()).copied().collect();
    let all = MetricsAcc::new((0..M).collect(), lim2, Some(scoring.all_motors()));
    let probe = DualProbe::<N> {
        startup: spec.score.startup,
        nominal,
        samples: 0,
        after: 0,
        rmse_j: [0.0; N],
        contact: [0; N],
        fc: [0; N],
        pre: [0.0; N],
        pre_proxy: [0.0; N],
        squeeze: [0.0; N],
    };
    let mut signals = 0;
    TelemetrySignals::<f64, M>::for_each_signal(&Controller::<f64, M>::telemetry(&c), &mut |_, _| signals += 1);
    let mut rec = recorder::<M, _>(&spec.output, false, signals, probe, opts.csv, vec![primaries, all])?;
    let mut io = io_of::<M>(&spec.faults, opts.faults_seed)?;
    let x0 = plant.rest_state(spec.initial.q);
    let outcome = simulate_with(&plant, &mut c, &traj, x0, &spec.sim.config(), &mut io, &mut rec).map_err(sim_err)?;
    let (trace, accs, p) = finish_trace(rec)?;
    let metrics = accs[0].finish(outcome.diverged());
    let all_motors = accs[1].finish(outcome.diverged());
    let n = p.samples.max(1) as f64;
    let na = p.after.max(1) as f64;
    let j = |v: [f64; N]| serde_json::json!(v.to_vec());
    let record = RunRecord::new(spec.name.clone(), dual_label(spec), metrics.clone())
        .with("anti_backlash", parts.preload_target.is_some())
        .with("flank_contact_fraction", j(p.contact.map(|c| c as f64 / na)))
        .with("preload_mean", j(p.pre.map(|x| x / na)))
        .with("preload_mean_eq5", j(p.pre_proxy.map(|x| x / na)))
        .with("preload_target", parts.preload_target.map(j).unwrap_or(serde_json::Value::Null))
        .with("force_control_fraction", j(p.fc.map(|c| c as f64 / na)))
        .with("rmse_joint_side", j(p.rmse_j.map(|s| (s / n).sqrt())))
        .with("max_squeeze", j(p.squeeze))
        .with("all_motors", serde_json::to_value(&all_motors).unwrap_or(serde_json::Value::Null));
    Ok(ScenarioRun { record, metrics, outcome, trace, lost_samples: io.lost(), joints: N, scoring })
}
