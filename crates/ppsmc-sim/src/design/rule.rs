//! The design rule: every gain of the funnel law (Berger–Lê–Reis form on an extended-state
//! observer, `docs/funnel_control.md` §1.4) and of the LADRC it is compared with, from the
//! bounds of the robot and the statement (`docs/design.md` §3). No number here belongs to one
//! robot: each is a ratio to a bound, the period or the funnel.

use super::statement::Statement;
use crate::feasibility::Derived;
use ppsmc::controller::funnel::{FunnelForm, FunnelParams, VelocitySource, stiffness_window};
use ppsmc::controller::ladrc::LadrcParams;
use ppsmc::{Drive, PpfParams};

/// The share of F0's `a_max` the commanded acceleration is limited to.
pub const ACCEL_SHARE: f64 = 0.5;
/// The position stage's rate as a multiple of the funnel's rate `a`: the error converges this
/// much faster than the funnel closes.
pub const ALPHA_PER_A: f64 = 5.0;
/// `ω_o Ts` at most (the discrete ESO with one sample of delay; `docs/design.md` §3.2).
pub const ESO_OMEGA_TS: f64 = 0.2;
/// The observer must follow a jump of Φ within `1/a`: `3/ω_o ≤ 1/a`.
pub const ESO_CATCH_UP: f64 = 3.0;
/// The share of the torque-roughness target the observer's noise may take.
pub const NOISE_SHARE: f64 = 0.5;
/// The smallest loop gain of the sampled barrier over `γ`, in units of `T P / W`: `min_x x(1 +
/// v²)/(1 − v²)²` with `v = 2/(x + √(x² + 4))`, `x = γ/P` (at `x = 1.574`; `docs/design.md` §3.3).
pub const LOOP_GAIN_MIN: f64 = 3.3302;
/// Where that minimum lies: `γ = 1.574 P`.
pub const LOOP_GAIN_ARGMIN: f64 = 1.574;
/// The gain margin `γ` keeps on the sampled barrier loop: loop gain ≤ `c_max / GAIN_MARGIN`.
pub const GAIN_MARGIN: f64 = 2.0;
/// The margin on the stiffness window's feasibility: `W = νψ_∞ ≥ WINDOW_MARGIN · 3.33 T P / c_max`.
pub const WINDOW_MARGIN: f64 = 1.05;
/// LADRC: `ω_c = ω_o / LADRC_RATIO` (the usual 3–5).
pub const LADRC_RATIO: f64 = 4.0;

/// What the rule chose, and why (one line per choice).
#[derive(Clone, Debug, PartialEq)]
pub struct Choice<const N: usize> {
    /// The funnel law's parameters.
    pub params: FunnelParams<f64, N>,
    /// The ESO bandwidth per joint (rad/s).
    pub omega_o: [f64; N],
    /// The push `P` the barrier must supply while the observer catches up (rad/s²).
    pub push: [f64; N],
    /// The LADRC designed from the same statement.
    pub ladrc: LadrcParams<f64, N>,
    /// Why each number is what it is.
    pub why: Vec<String>,
}

/// The torque roughness per sample the ESO's noise causes at bandwidth `w` (N·m):
/// `m_ii T σ (ω³ + 3γω²/(νψ_∞))` (`docs/design.md` §3.2).
fn roughness(m: f64, ts: f64, sigma: f64, w: f64, gamma: f64, width: f64) -> f64 {
    m * ts * sigma * (w * w * w + 3.0 * gamma * w * w / width)
}

/// The rule (`docs/design.md` §3): the law's parameters from the report's derived bounds, the
/// statement, the drive, the funnel the law enforces and `(e(0), ė(0))`.
///
/// ```
/// use ppsmc::model::DiagonalInertia;
/// use ppsmc::{Drive, PpfParams};
/// use ppsmc_sim::design::rule::choose;
/// use ppsmc_sim::design::statement::Statement;
/// use ppsmc_sim::feasibility::{ConfigGrid, FeasibilityInputs, report};
///
/// let m0 = DiagonalInertia([0.2]);
/// let inputs = FeasibilityInputs::new(&m0, ConfigGrid::single([0.0]), Drive::<f64, 1>::default(), PpfParams::default());
/// let d = report(&inputs).derived;
/// let st = Statement::conservative([50.0], 1e-3);
/// let c = choose(&d, &st, &inputs.drive, &inputs.funnel, ([0.0], [0.0]));
/// // Half of F0's a_max, the ESO at most 0.2/Ts, α = 5a.
/// assert!((c.params.accel_limit[0] - 0.5 * d.accel_max[0]).abs() < 1e-9);
/// assert!(c.omega_o[0] <= 0.2 / inputs.drive.ts + 1e-9 && c.params.alpha[0] == 5.0 * inputs.funnel.a);
/// ```
pub fn choose<const N: usize>(
    d: &Derived<N>,
    st: &Statement<N>,
    drive: &Drive<f64, N>,
    funnel: &PpfParams<f64, N>,
    initial: ([f64; N], [f64; N]),
) -> Choice<N> {
    let ts = drive.ts;
    let delay = st.sensors.delay;
    let a = funnel.a;
    let sigma = st.position_error();
    let mut why = Vec::new();
    let mut p = FunnelParams { form: FunnelForm::BergerLeReis, ..FunnelParams::default() };
    let mut push = [0.0; N];
    let mut omega = [0.0; N];
    for i in 0..N {
        let psi_inf = funnel.epsilon[i] * funnel.mu;
        let psi0 = funnel.epsilon[i] * funnel.mu0;
        let m = d.true_abs_max[i][i];
        // 1. The commanded acceleration: what the torque can always produce on this joint.
        // Half the fastest physical acceleration (F0's a_max): beyond it a command only
        // saturates the drive and, through M0's off-diagonal, pushes the other joints.
        let (limit, source) = (ACCEL_SHARE * d.accel_max[i], "½ a_max, F0's fastest physical acceleration");
        p.accel_limit[i] = limit;
        // 2. The push: the largest jump of Φ (a Coulomb reversal or a disturbance step).
        push[i] = d.coulomb_jump[i].max(d.disturbance_jump[i]);
        // 3. The position stage, the velocity stage's width.
        p.alpha[i] = ALPHA_PER_A * a;
        let w0 = (initial.0[i] / psi0).clamp(-0.999, 0.999);
        let k0 = 1.0 / (1.0 - w0 * w0);
        // v(0) = ((ė − w ψ̇)/ψ + α k0 w)/ν with ψ̇(0) = −a ε (μ0 − μ): ν must exceed its numerator.
        let psi_dot0 = -funnel.a * funnel.epsilon[i] * (funnel.mu0 - funnel.mu);
        let v0 = ((initial.1[i] - w0 * psi_dot0) / psi0 + p.alpha[i] * k0 * w0).abs();
        let c_max = if delay > 0 { 1.0 } else { 2.0 };
        let nu_window =
            WINDOW_MARGIN * LOOP_GAIN_MIN * ts * push[i] * (1 + delay.saturating_sub(1)) as f64 / (c_max * psi_inf);
        p.nu[i] = (2.0 * p.alpha[i]).max(1.5 * v0).max(nu_window);
        // 4. γ: the largest gain with a gain margin of GAIN_MARGIN on the sampled barrier loop
        //    (loop gain ≤ c_max / GAIN_MARGIN); in a window too narrow for that margin, its
        //    geometric middle.
        let win = stiffness_window(&p, funnel, drive, &push, delay > 0);
        let loop_gain = |g: f64| {
            let mut q = p;
            q.gamma[i] = g;
            stiffness_window(&q, funnel, drive, &push, delay > 0)[i].loop_gain.lhs
        };
        let target = c_max / GAIN_MARGIN;
        let (gamma, how) = match win[i].gamma_range {
            Some([lo, hi]) => {
                // The loop gain is smallest near γ = 1.574 P and grows above it.
                let bottom = (LOOP_GAIN_ARGMIN * push[i]).clamp(lo, hi);
                if loop_gain(bottom) <= target {
                    let (mut a, mut b) = (bottom, hi);
                    for _ in 0..60 {
                        let m = (a * b).sqrt();
                        if loop_gain(m) <= target { a = m } else { b = m }
                    }
                    (a, "the largest γ with a gain margin of 2 on the sampled barrier loop")
                } else {
                    ((lo * hi).sqrt(), "the middle of the stiffness window (too narrow for a gain margin of 2)")
                }
            }
            None => (0.5 * p.nu[i] * psi_inf / ts, "no stiffness window: half its top"),
        };
        p.gamma[i] = gamma;
        // 5. The observer: as fast as the period allows, as slow as the noise asks, fast enough to
        //    follow a jump within 1/a.
        let w_sample = ESO_OMEGA_TS / (ts * delay.max(1) as f64);
        let w_catch = ESO_CATCH_UP * a;
        let width = p.nu[i] * psi_inf;
        let budget = NOISE_SHARE * st.roughness;
        let mut w_noise = w_sample;
        if sigma > 0.0 && roughness(m, ts, sigma, w_sample, p.gamma[i], width) > budget {
            let (mut lo, mut hi) = (0.0, w_sample);
            for _ in 0..60 {
                let mid = 0.5 * (lo + hi);
                if roughness(m, ts, sigma, mid, p.gamma[i], width) > budget {
                    hi = mid;
                } else {
                    lo = mid;
                }
            }
            w_noise = lo;
        }
        omega[i] = w_sample.min(w_noise).max(w_catch);
        let bind = if omega[i] == w_catch && w_catch > w_sample.min(w_noise) {
            "raised to the catch-up bound (the noise or the period asks for less)"
        } else if w_noise < w_sample {
            "the noise binds"
        } else {
            "the period binds"
        };
        why.push(format!(
            "joint {}: accel_limit = {:.4e} rad/s² ({source}); P = {:.4e} rad/s² \
             (largest jump of Φ); α = {}·a = {:.4e} 1/s; ν = {:.4e} 1/s (max of 2α, 1.5|v(0)|, the window's need {:.4e}); \
             γ = {:.4e} rad/s² ({how}); ω_o = {:.4e} rad/s ({bind}: period {:.4e}, noise {:.4e}, \
             catch-up {:.4e})",
            i + 1,
            p.accel_limit[i],
            push[i],
            ALPHA_PER_A,
            p.alpha[i],
            p.nu[i],
            nu_window,
            p.gamma[i],
            omega[i],
            w_sample,
            w_noise,
            w_catch
        ));
    }
    p.velocity = VelocitySource::Eso { omega_o: omega };
    let ladrc = LadrcParams { omega_c: omega.map(|w| w / LADRC_RATIO), omega_o: omega };
    why.push(format!("LADRC: ω_o as the funnel law's ESO, ω_c = ω_o/{LADRC_RATIO}"));
    Choice { params: p, omega_o: omega, push, ladrc, why }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::feasibility::{ConfigGrid, FeasibilityInputs, report};
    use ppsmc::model::DiagonalInertia;

    #[test]
    fn the_noise_roughness_is_the_formula_of_the_docs() {
        // m T σ (ω³ + 3γω²/W), docs/design.md §3.2, by hand: 0.5·1e-3·1e-5·(1e6 + 3·200·1e4/2).
        assert!((roughness(0.5, 1e-3, 1e-5, 100.0, 200.0, 2.0) - 0.02).abs() < 1e-15);
    }

    #[test]
    fn the_observer_bandwidth_spends_half_the_roughness_on_noise_when_the_noise_binds() {
        let m0 = DiagonalInertia([0.5]);
        let inputs =
            FeasibilityInputs::new(&m0, ConfigGrid::single([0.0]), Drive::<f64, 1>::default(), PpfParams::default());
        let d = report(&inputs).derived;
        let mut st = Statement::conservative([50.0], 1e-3);
        st.sensors.noise = 2e-4; // noisy enough that ω_noise < 0.2/Ts
        let c = choose(&d, &st, &inputs.drive, &inputs.funnel, ([0.0], [0.0]));
        let w = c.omega_o[0];
        assert!(w < ESO_OMEGA_TS / 1e-3 && w > ESO_CATCH_UP * inputs.funnel.a, "ω_o = {w}");
        let width = c.params.nu[0] * inputs.funnel.epsilon[0] * inputs.funnel.mu;
        let r = roughness(d.true_abs_max[0][0], 1e-3, st.position_error(), w, c.params.gamma[0], width);
        assert!((r - NOISE_SHARE * st.roughness).abs() < 1e-9, "{r}");
        // Four times the noise: the bandwidth drops (ω³ dominates: by about 4^(1/3)).
        st.sensors.noise = 8e-4;
        let w4 = choose(&d, &st, &inputs.drive, &inputs.funnel, ([0.0], [0.0])).omega_o[0];
        assert!(w4 < w && w4 > w / 4.0, "{w4} vs {w}");
    }
}
