//! Simulated plants: they hold the truth (full dynamics, friction, disturbances) that a
//! controller never sees. A plant is a continuous-time system `ẋ = f(t, x, u)` with a
//! measurement `y = (q, q̇)`; the simulator ([`crate::simulate`]) owns time and integrates it.
//!
//! Where to add a plant: a new file here with a validated parameter struct and a type that
//! implements [`Plant`]; if it is a rigid load that dual-motor joints can drive, implement
//! [`LinkDynamics`] too and [`dual_motor_robot::DualMotorRobot`] composes it with gear trains.

use ppsmc::state::JointState;

pub mod dual_motor;
pub mod dual_motor_robot;
pub mod friction;
pub mod serial_chain_arm;
pub mod two_link_arm;

/// A state a fixed-step integrator can combine linearly.
pub trait StateVector: Copy {
    /// `self + h · dx`.
    fn add_scaled(&self, h: f64, dx: &Self) -> Self;
    /// `true` if every element is finite.
    fn is_finite(&self) -> bool;
}

impl<const S: usize> StateVector for [f64; S] {
    #[inline]
    fn add_scaled(&self, h: f64, dx: &Self) -> Self {
        let mut out = *self;
        for (o, d) in out.iter_mut().zip(dx) {
            *o += h * d;
        }
        out
    }
    fn is_finite(&self) -> bool {
        self.iter().all(|v| v.is_finite())
    }
}

impl<const N: usize> StateVector for JointState<f64, N> {
    #[inline]
    fn add_scaled(&self, h: f64, dx: &Self) -> Self {
        JointState { q: self.q.add_scaled(h, &dx.q), dq: self.dq.add_scaled(h, &dx.dq) }
    }
    fn is_finite(&self) -> bool {
        StateVector::is_finite(&self.q) && StateVector::is_finite(&self.dq)
    }
}

/// A plant state that holds joint positions and velocities: its time derivative then holds the
/// velocities and accelerations (e.g. what [`crate::PhiRecorder`] reads `q̈` from).
pub trait JointCoordinates<const N: usize>: StateVector {
    /// Joint positions.
    fn q(&self) -> [f64; N];
    /// Joint velocities (in a derivative: accelerations).
    fn dq(&self) -> [f64; N];
}

impl<const N: usize> JointCoordinates<N> for JointState<f64, N> {
    fn q(&self) -> [f64; N] {
        self.q
    }
    fn dq(&self) -> [f64; N] {
        self.dq
    }
}

/// A simulated plant with `N` actuator inputs and `N` measured coordinates.
pub trait Plant<const N: usize> {
    /// Continuous state.
    type State: StateVector;

    /// `ẋ = f(t, x, τ)` with `τ` the applied (held) actuator torques.
    fn derivative(&self, t: f64, x: &Self::State, tau: &[f64; N]) -> Self::State;

    /// What the controller measures at a sample: `q`, `q̇` (sensor models are the simulator's).
    fn measure(&self, x: &Self::State) -> JointState<f64, N>;

    /// Inputs that depend on time only (e.g. the disturbance `τ_d(t)`). The integrator
    /// evaluates them once per distinct stage time and hands them to
    /// [`Plant::derivative_with`]; RK4's two mid-stages and the next step's first stage share
    /// a time, so this halves their cost. Default: none.
    fn exogenous(&self, _t: f64) -> [f64; N] {
        [0.0; N]
    }

    /// `ẋ` with the time-only inputs already evaluated (`exo = self.exogenous(t)`); must equal
    /// `derivative(t, x, τ)`. Default: ignores `exo`.
    fn derivative_with(&self, t: f64, x: &Self::State, tau: &[f64; N], _exo: &[f64; N]) -> Self::State {
        self.derivative(t, x, tau)
    }

    /// Restores, once per control sample, invariants of the state that integration keeps only
    /// approximately (e.g. integrated `sin q`, `cos q` back onto those of `q`). Default: none.
    fn normalize(&self, _x: &mut Self::State) {}

    /// The joint position limits `(lower, upper)` a run must stay within (the simulator ends a
    /// run that leaves them with [`crate::Divergence::OutsideLimits`]). Default: none.
    fn position_limits(&self) -> Option<[(f64, f64); N]> {
        None
    }
}

impl<const N: usize, P: Plant<N> + ?Sized> Plant<N> for &P {
    type State = P::State;
    fn derivative(&self, t: f64, x: &Self::State, tau: &[f64; N]) -> Self::State {
        (**self).derivative(t, x, tau)
    }
    fn measure(&self, x: &Self::State) -> JointState<f64, N> {
        (**self).measure(x)
    }
    fn exogenous(&self, t: f64) -> [f64; N] {
        (**self).exogenous(t)
    }
    fn derivative_with(&self, t: f64, x: &Self::State, tau: &[f64; N], exo: &[f64; N]) -> Self::State {
        (**self).derivative_with(t, x, tau, exo)
    }
    fn normalize(&self, x: &mut Self::State) {
        (**self).normalize(x)
    }
    fn position_limits(&self) -> Option<[(f64, f64); N]> {
        (**self).position_limits()
    }
}

/// Rigid load-side dynamics of an `N`-joint manipulator driven by joint torques: what a
/// dual-motor robot's gear trains drive ([`dual_motor_robot::DualMotorRobot`]).
pub trait LinkDynamics<const N: usize> {
    /// `q̈` under the total transmitted joint torque `tau` at time `t` (friction, disturbance
    /// and every other effect inside). NaN if the state is not finite or the inertia is singular.
    fn acceleration(&self, t: f64, q: &[f64; N], dq: &[f64; N], tau: &[f64; N]) -> [f64; N];
}

/// An external disturbance torque `τ_d(t)` acting on the joints (eq 9).
pub trait Disturbance<const N: usize> {
    /// `τ_d(t)` (N·m).
    fn torque(&self, t: f64) -> [f64; N];
}

impl<const N: usize, D: Disturbance<N> + ?Sized> Disturbance<N> for &D {
    fn torque(&self, t: f64) -> [f64; N] {
        (**self).torque(t)
    }
}

impl<const N: usize, D: Disturbance<N> + ?Sized> Disturbance<N> for Box<D> {
    fn torque(&self, t: f64) -> [f64; N] {
        (**self).torque(t)
    }
}

/// No disturbance.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct NoDisturbance;

impl<const N: usize> Disturbance<N> for NoDisturbance {
    fn torque(&self, _t: f64) -> [f64; N] {
        [0.0; N]
    }
}

/// A disturbance given by a closure.
#[derive(Clone, Copy, Debug)]
pub struct DisturbanceFn<F>(pub F);

impl<const N: usize, F: Fn(f64) -> [f64; N]> Disturbance<N> for DisturbanceFn<F> {
    fn torque(&self, t: f64) -> [f64; N] {
        (self.0)(t)
    }
}

/// One classical RK4 step of `ẋ = f(t, x, τ)` over `[t, t + h]` with `τ` held.
#[inline]
pub fn rk4_step<const N: usize, P: Plant<N> + ?Sized>(
    plant: &P,
    t: f64,
    h: f64,
    x: &P::State,
    tau: &[f64; N],
) -> P::State {
    rk4_step_with(plant, t, h, x, tau, &plant.exogenous(t)).0
}

/// [`rk4_step`] given `exo = plant.exogenous(t)`; also returns `plant.exogenous(t + h)`, the
/// next step's first-stage input, so a loop of steps evaluates time-only inputs twice per step.
#[inline]
pub fn rk4_step_with<const N: usize, P: Plant<N> + ?Sized>(
    plant: &P,
    t: f64,
    h: f64,
    x: &P::State,
    tau: &[f64; N],
    exo: &[f64; N],
) -> (P::State, [f64; N]) {
    let (mid, end) = (plant.exogenous(t + 0.5 * h), plant.exogenous(t + h));
    let k1 = plant.derivative_with(t, x, tau, exo);
    let k2 = plant.derivative_with(t + 0.5 * h, &x.add_scaled(0.5 * h, &k1), tau, &mid);
    let k3 = plant.derivative_with(t + 0.5 * h, &x.add_scaled(0.5 * h, &k2), tau, &mid);
    let k4 = plant.derivative_with(t + h, &x.add_scaled(h, &k3), tau, &end);
    let next = x.add_scaled(h / 6.0, &k1).add_scaled(h / 3.0, &k2).add_scaled(h / 3.0, &k3).add_scaled(h / 6.0, &k4);
    (next, end)
}
