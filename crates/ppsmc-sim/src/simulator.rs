//! The sampled-data loop. The simulator owns time: it asks the controller for its period `Ts`,
//! samples the plant at `t_k = k Ts`, runs the controller, holds its torque (zero-order hold)
//! and integrates the plant with fixed-step RK4 over `[t_k, t_{k+1})` at a finer step. Sensor
//! and drive imperfections sit between plant and controller ([`SampledIo`]); what is recorded is
//! the caller's choice ([`Recorder`]).

use crate::io::{IdealIo, SampledIo};
use crate::plant::{Plant, StateVector, rk4_step, rk4_step_with};
use crate::recorder::{RecordError, Recorder, Sample, TraceRecorder};
use crate::trace::Trace;
use crate::trajectory::Trajectory;
use ppsmc::controller::Controller;
use ppsmc::error::ControlError;
use std::fmt;

/// Longest run, in control samples (2⁴⁰ ≈ 35 years at 1 kHz): a larger `duration / Ts` is refused.
pub const MAX_SAMPLES: u64 = 1 << 40;

/// Timing of a run. The control period is not here: it is the controller's
/// ([`Controller::period`]), the one source of time.
#[derive(Clone, Copy, Debug, PartialEq)]
#[cfg_attr(feature = "scenario", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(feature = "scenario", serde(deny_unknown_fields, default))]
pub struct SimConfig {
    /// Recorded duration `T` (s): samples `t_k = k Ts` for `0 ≤ t_k ≤ T`.
    pub duration: f64,
    /// Servo-on time before `t = 0` (s, ≥ 0): the controller starts at the first sample
    /// `t_k ≥ −preroll` and the loop runs, but nothing is recorded before `t = 0` (e.g. a
    /// dual-motor preload building up before an experiment).
    pub preroll: f64,
    /// Plant integration step (s); `Ts` must be an integer multiple of it.
    pub plant_dt: f64,
    /// A run is declared diverged when any `|q_i − q_d,i|` exceeds this (rad or m) or the state
    /// becomes non-finite.
    pub divergence_error: f64,
}

impl Default for SimConfig {
    /// 20 s, RK4 at 0.1 ms, divergence at 10 rad, no preroll.
    fn default() -> Self {
        Self { duration: 20.0, preroll: 0.0, plant_dt: 1e-4, divergence_error: 10.0 }
    }
}

/// The sample grid of a run for a controller period `ts`.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Schedule {
    /// First sample index (≤ 0; negative during the preroll).
    pub first: i64,
    /// Last sample index (`t_last = last · Ts ≈ duration`).
    pub last: i64,
    /// Plant steps per control period.
    pub substeps: usize,
}

impl Schedule {
    /// Recorded samples (`t_k ≥ 0`).
    pub fn recorded(&self) -> usize {
        (self.last + 1) as usize
    }
}

impl SimConfig {
    /// Checks the timing against the controller period `ts` and returns the sample grid:
    /// `duration, plant_dt, divergence_error > 0`, `preroll ≥ 0`, `ts / plant_dt` a positive
    /// integer, at most [`MAX_SAMPLES`] samples.
    pub fn schedule(&self, ts: f64) -> Result<Schedule, SimError> {
        let bad =
            |field: &'static str, value: f64, expected: &'static str| Err(SimError::Config { field, value, expected });
        if !(self.duration > 0.0 && self.duration.is_finite()) {
            return bad("duration", self.duration, "a finite value > 0");
        }
        if !(self.preroll >= 0.0 && self.preroll.is_finite()) {
            return bad("preroll", self.preroll, "a finite value >= 0");
        }
        if !(self.plant_dt > 0.0 && self.plant_dt.is_finite()) {
            return bad("plant_dt", self.plant_dt, "a finite value > 0");
        }
        if !(self.divergence_error > 0.0) || self.divergence_error.is_nan() {
            return bad("divergence_error", self.divergence_error, "a value > 0");
        }
        if !(ts > 0.0 && ts.is_finite()) {
            return Err(SimError::ControllerPeriod { ts });
        }
        let r = ts / self.plant_dt;
        if !(r >= 1.0 - 1e-9 && (r - r.round()).abs() < 1e-6 * r.max(1.0)) {
            return Err(SimError::PlantStep { plant_dt: self.plant_dt, ts });
        }
        let (last, pre) = ((self.duration / ts).round(), (self.preroll / ts).round());
        if last + pre + 1.0 > MAX_SAMPLES as f64 {
            return bad("duration", self.duration, "at most 2^40 control samples (duration + preroll) / Ts");
        }
        Ok(Schedule { first: -(pre as i64), last: last as i64, substeps: r.round().max(1.0) as usize })
    }
}

/// Why a run could not be made (nothing was simulated).
#[derive(Clone, Debug, PartialEq)]
#[non_exhaustive]
pub enum SimError {
    /// A timing field outside its range.
    Config {
        /// The field of [`SimConfig`].
        field: &'static str,
        /// Its value.
        value: f64,
        /// The valid range.
        expected: &'static str,
    },
    /// The controller reports a period that is not finite and positive.
    ControllerPeriod {
        /// The controller's period.
        ts: f64,
    },
    /// The plant step does not divide the controller's period.
    PlantStep {
        /// The plant step.
        plant_dt: f64,
        /// The controller's period.
        ts: f64,
    },
    /// The controller refused to start (e.g. the initial error is outside its funnel).
    Start(ControlError),
    /// A recorder refused the run before it started (e.g. its memory budget).
    Record(RecordError),
}

impl fmt::Display for SimError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            SimError::Config { field, value, expected } => {
                write!(f, "simulation `{field}` = {value}: expected {expected}")
            }
            SimError::ControllerPeriod { ts } => {
                write!(f, "the controller's period Ts = {ts} s is not a finite value > 0")
            }
            SimError::PlantStep { plant_dt, ts } => write!(
                f,
                "simulation `plant_dt` = {plant_dt} s does not divide the controller's period Ts = {ts} s \
                 (Ts / plant_dt must be a positive integer)"
            ),
            SimError::Start(_) => write!(f, "the controller refused to start"),
            SimError::Record(_) => write!(f, "a recorder refused the run"),
        }
    }
}

impl std::error::Error for SimError {
    fn source(&self) -> Option<&(dyn std::error::Error + 'static)> {
        match self {
            SimError::Start(e) => Some(e),
            SimError::Record(e) => Some(e),
            _ => None,
        }
    }
}

/// Why a run stopped before its end.
#[derive(Clone, Copy, Debug, PartialEq)]
#[non_exhaustive]
pub enum Divergence {
    /// The plant state became NaN or infinite.
    NonFiniteState,
    /// A joint's tracking error exceeded [`SimConfig::divergence_error`].
    ErrorLimit {
        /// 0-based joint index.
        joint: usize,
        /// The error `q_i − q_d,i`.
        error: f64,
    },
    /// The controller refused a step.
    Refused(ControlError),
    /// A joint left the plant's position limits ([`Plant::position_limits`]).
    OutsideLimits {
        /// 0-based joint index.
        joint: usize,
        /// Its position (rad or m).
        q: f64,
        /// The limit it crossed.
        limit: f64,
    },
}

impl fmt::Display for Divergence {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Divergence::NonFiniteState => write!(f, "the plant state became non-finite"),
            Divergence::ErrorLimit { joint, error } => {
                write!(f, "the tracking error {error} of joint {} exceeded the divergence limit", joint + 1)
            }
            Divergence::Refused(e) => write!(f, "the controller refused a step: {e}"),
            Divergence::OutsideLimits { joint, q, limit } => {
                write!(f, "joint {} left its position limits: q = {q} beyond {limit}", joint + 1)
            }
        }
    }
}

/// How a run ended.
#[derive(Clone, Copy, Debug, PartialEq)]
#[non_exhaustive]
pub enum Outcome {
    /// Every sample was simulated.
    Completed,
    /// The run stopped at sample time `t` (nothing recorded from `t` on).
    Diverged {
        /// Time of detection (s).
        t: f64,
        /// What happened.
        cause: Divergence,
    },
}

impl Outcome {
    /// `true` if the run stopped early.
    pub fn diverged(&self) -> bool {
        matches!(self, Outcome::Diverged { .. })
    }

    /// The time the run stopped early, if it did.
    pub fn diverged_at(&self) -> Option<f64> {
        match self {
            Outcome::Diverged { t, .. } => Some(*t),
            Outcome::Completed => None,
        }
    }
}

/// A run recorded by the default [`TraceRecorder`].
#[derive(Clone, Debug)]
pub struct Run<const N: usize> {
    /// The recorded signals (up to divergence).
    pub trace: Trace<N>,
    /// How the run ended.
    pub outcome: Outcome,
}

/// Runs one closed loop with ideal sensors and drives and records the default [`Trace`].
///
/// # Example
///
/// A damped unit mass under the DOSMC baseline, 1 s at `Ts` = 1 ms (the simulator takes the
/// period from the controller):
///
/// ```
/// use ppsmc::prelude::*;
/// use ppsmc::controller::{Dosmc, DosmcParams};
/// use ppsmc_sim::plant::Plant;
/// use ppsmc_sim::{SimConfig, TrajectoryFn, simulate};
///
/// struct Mass;
/// impl Plant<1> for Mass {
///     type State = JointState<f64, 1>;
///     fn derivative(&self, _t: f64, x: &Self::State, tau: &[f64; 1]) -> Self::State {
///         JointState { q: x.dq, dq: [tau[0] - 0.5 * x.dq[0]] }
///     }
///     fn measure(&self, x: &Self::State) -> JointState<f64, 1> { *x }
/// }
///
/// let mut ctl = Dosmc::new(DiagonalInertia::new([1.0])?, DosmcParams::default(), Drive::new(1e-3, [20.0])?)?;
/// let step = TrajectoryFn(|_t: f64| Reference::hold([0.3]));
/// let cfg = SimConfig { duration: 1.0, ..SimConfig::default() };
/// let run = simulate(&Mass, &mut ctl, &step, JointState::zero(), &cfg)?;
/// assert!(!run.outcome.diverged());
/// assert_eq!(run.trace.len(), 1001);
/// assert!((run.trace.q.last().unwrap()[0] - 0.3).abs() < 1e-2);
/// # Ok::<(), Box<dyn std::error::Error>>(())
/// ```
pub fn simulate<const N: usize, P, C, R>(
    plant: &P,
    controller: &mut C,
    trajectory: &R,
    x0: impl Into<P::State>,
    cfg: &SimConfig,
) -> Result<Run<N>, SimError>
where
    P: Plant<N>,
    C: Controller<f64, N>,
    R: Trajectory<N>,
{
    let mut rec = TraceRecorder::new();
    let outcome = simulate_with(plant, controller, trajectory, x0, cfg, &mut IdealIo, &mut rec)?;
    Ok(Run { trace: rec.into_trace(), outcome })
}

/// Runs one closed loop through a sensor/drive channel `io`, recording with `recorder`. The
/// initial state is anything the plant's state converts from (e.g. a `JointState`).
///
/// At each sample `t_k = k Ts`: the true measurement and the reference are taken; the run stops
/// if the state is non-finite or an error exceeds the divergence limit; `io` may delay the task
/// (jitter), drop the sample or corrupt the measurement; the controller runs (started at the
/// first sample); `io` turns the command into the applied torque; the recorder is called (for
/// `t_k ≥ 0`); the plant is integrated over the period with the torque held.
pub fn simulate_with<const N: usize, P, C, R, IO, Rec>(
    plant: &P,
    controller: &mut C,
    trajectory: &R,
    x0: impl Into<P::State>,
    cfg: &SimConfig,
    io: &mut IO,
    recorder: &mut Rec,
) -> Result<Outcome, SimError>
where
    P: Plant<N>,
    C: Controller<f64, N>,
    R: Trajectory<N>,
    IO: SampledIo<N>,
    Rec: Recorder<N, P, C::Telemetry>,
{
    let ts = controller.period();
    let sched = cfg.schedule(ts)?;
    recorder.begin(sched.recorded()).map_err(SimError::Record)?;
    let m = sched.substeps;
    let h = ts / m as f64;
    io.reset(ts);
    let mut x: P::State = x0.into();
    let mut held = [0.0; N];
    let mut started = false;
    let limits = plant.position_limits();
    for k in sched.first..=sched.last {
        let t = k as f64 * ts;
        plant.normalize(&mut x);
        let y_true = plant.measure(&x);
        let r = trajectory.sample(t);
        if !x.is_finite() {
            return Ok(Outcome::Diverged { t, cause: Divergence::NonFiniteState });
        }
        if let Some(joint) = (0..N).find(|&i| !((y_true.q[i] - r.q[i]).abs() <= cfg.divergence_error)) {
            let cause = Divergence::ErrorLimit { joint, error: y_true.q[joint] - r.q[joint] };
            return Ok(Outcome::Diverged { t, cause });
        }
        if let Some(lim) = &limits {
            if let Some(joint) = (0..N).find(|&i| !(y_true.q[i] >= lim[i].0 && y_true.q[i] <= lim[i].1)) {
                let q = y_true.q[joint];
                let limit = if q < lim[joint].0 { lim[joint].0 } else { lim[joint].1 };
                return Ok(Outcome::Diverged { t, cause: Divergence::OutsideLimits { joint, q, limit } });
            }
        }
        // Jitter hook: hold the previous torque for `j` substeps, then sample (0 unless the IO says so).
        let j = if k < sched.last { io.sample_delay(k, m).min(m - 1) } else { 0 };
        let mut x_s = x;
        for jj in 0..j {
            x_s = rk4_step(plant, t + jj as f64 * h, h, &x_s, &held);
        }
        let y = if j == 0 || io.latches_on_time() {
            io.sense(k, t, &y_true)
        } else {
            io.sense(k, t + j as f64 * h, &plant.measure(&x_s))
        };
        let mut command = None;
        if let Some(y) = &y {
            if !started {
                controller.start(t, &r, y).map_err(SimError::Start)?;
                started = true;
            }
            match controller.update(t, &r, y) {
                Ok(tau) => command = Some(tau),
                Err(e) => return Ok(Outcome::Diverged { t, cause: Divergence::Refused(e) }),
            }
        }
        held = io.actuate(k, t, command, &held);
        if k >= 0 {
            let telemetry = controller.telemetry();
            recorder.record(&Sample {
                k: k as usize,
                t,
                plant,
                state: &x,
                truth: &y_true,
                measured: y.as_ref(),
                reference: &r,
                command: command.as_ref(),
                applied: &held,
                telemetry: &telemetry,
            });
        }
        if k < sched.last {
            x = x_s;
            let mut exo = plant.exogenous(t + j as f64 * h);
            for jj in j..m {
                (x, exo) = rk4_step_with(plant, t + jj as f64 * h, h, &x, &held, &exo);
            }
        }
    }
    Ok(Outcome::Completed)
}

#[cfg(test)]
mod tests {
    use super::*;
    use ppsmc::state::JointState;

    /// q̈ = −q: RK4 over one period of 2π must return close to the start.
    struct Oscillator;
    impl Plant<1> for Oscillator {
        type State = JointState<f64, 1>;
        fn derivative(&self, _t: f64, x: &Self::State, tau: &[f64; 1]) -> Self::State {
            JointState { q: x.dq, dq: [-x.q[0] + tau[0]] }
        }
        fn measure(&self, x: &Self::State) -> JointState<f64, 1> {
            *x
        }
    }

    #[test]
    fn rk4_is_fourth_order() {
        let err = |h: f64| {
            let n = (1.0 / h).round() as usize;
            let mut x = JointState { q: [1.0], dq: [0.0] };
            for j in 0..n {
                x = rk4_step(&Oscillator, j as f64 * h, h, &x, &[0.0]);
            }
            (x.q[0] - 1f64.cos()).abs()
        };
        let ratio = err(0.02) / err(0.01);
        assert!(ratio > 14.0 && ratio < 18.0, "ratio {ratio}");
    }

    #[test]
    fn schedule_checks_the_plant_step_against_the_controller_period() {
        let c = SimConfig { plant_dt: 3e-4, ..SimConfig::default() };
        assert!(matches!(c.schedule(1e-3), Err(SimError::PlantStep { .. })));
        let s = SimConfig::default().schedule(1e-3).unwrap();
        assert_eq!((s.first, s.last, s.substeps, s.recorded()), (0, 20000, 10, 20001));
        let p = SimConfig { preroll: 2.0, duration: 7.0, ..SimConfig::default() }.schedule(1e-3).unwrap();
        assert_eq!((p.first, p.last), (-2000, 7000));
        let huge = SimConfig { duration: 1e12, ..SimConfig::default() }.schedule(1e-3);
        assert!(matches!(huge, Err(SimError::Config { field: "duration", .. })), "{huge:?}");
        assert!(matches!(SimConfig::default().schedule(0.0), Err(SimError::ControllerPeriod { .. })));
    }
}
