//! Variable-step BDF2 for implicit systems F(t, y, ẏ) = 0, with Newton on a dense LU (faer).
//!
//! Why an own stepper: the elastohydrodynamic rod is stiff (its fastest bending mode relaxes at
//! ≈ EI/(ζ Δs⁴), 10⁶–10⁸ s⁻¹ for a sperm flagellum at N = 100) while the beat it carries has a
//! period of ~0.1 s; explicit steps would need ~1e-8 s. The backward differentiation formula of
//! order 2 is A-stable, so the step is set by accuracy alone.
//!
//! * **Formula** (variable step, Hairer, Nørsett & Wanner, *Solving ODEs I*, §III.5): with
//!   ω = hₙ/hₙ₋₁, y_{n+1} − ψ = γ hₙ ẏ_{n+1}, ψ = [(1+ω)² yₙ − ω² yₙ₋₁]/(1+2ω),
//!   γ = (1+ω)/(1+2ω). The first two steps use backward Euler (ψ = yₙ, γ = 1).
//! * **Implicit form**: the system is given as a residual F(t, y, ẏ) (like IDA), so the rod's
//!   drag matrix R(q) never has to be inverted explicitly: R(q) q̇ − Q(q, t) = 0.
//! * **Newton**: on Φ(y) = F(t, y, (y − ψ)/(γh)); the Jacobian is formed by forward finite
//!   differences (n residual evaluations, O(n²) for the O(n) rod residual), factorised by faer's
//!   partial-pivoting LU and reused over steps until γh changes by > 30 % or Newton converges
//!   slowly (modified Newton, as in DASSL/CVODE). Newton iterates until its estimated
//!   remaining error is below [`NEWTON_TOL`] of the error tolerance, so the error test sees the
//!   solution of the implicit step, not a partial Newton iterate.
//! * **Error control**: the corrector is compared with the quadratic extrapolation of the last
//!   three points (linear extrapolation with the consistent derivative during the Euler
//!   start-up). The local error is estimated as r/(C_p − r)·(y_c − y_p), where C_p = h(h+h₁)(h+h₁+h₂)/6
//!   is the predictor's error constant and r the corrector's (−2/9 h³ at constant step, giving the
//!   classical factor 2/11), computed for the actual step ratios. A weighted RMS norm with
//!   weights 1/(atol + rtol |y|) must be ≤ 1; the step then changes by 0.9·err^{−1/3} within
//!   [0.2, 2].
//! * **Failure**: when the step falls below `min_step` the stepper returns
//!   [`Error::Numerical`] naming the time reached.

use crate::error::{Error, Result};
use faer::prelude::*;
use faer::Mat;

/// A system in implicit form F(t, y, ẏ) = 0.
pub trait ImplicitSystem {
    /// Number of unknowns.
    fn dim(&self) -> usize;
    /// Write F(t, y, ẏ) into `out`.
    fn residual(&self, t: f64, y: &[f64], yd: &[f64], out: &mut [f64]);
}

/// Tolerances and step limits (in the system's own time unit).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct BdfOptions {
    /// Relative tolerance of the local error.
    pub rtol: f64,
    /// Absolute tolerance of the local error.
    pub atol: f64,
    /// First step.
    pub initial_step: f64,
    /// Largest step.
    pub max_step: f64,
    /// Smallest step before the stepper gives up.
    pub min_step: f64,
}

impl Default for BdfOptions {
    fn default() -> Self {
        BdfOptions {
            rtol: 1e-4,
            atol: 1e-6,
            initial_step: 1e-6,
            max_step: f64::INFINITY,
            min_step: 1e-14,
        }
    }
}

/// Counters of the work done.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct BdfStats {
    /// Accepted steps.
    pub steps: usize,
    /// Steps rejected by the error test.
    pub error_failures: usize,
    /// Newton failures (each followed by a new Jacobian or a smaller step).
    pub newton_failures: usize,
    /// Jacobian evaluations (each is `dim` residual evaluations plus an LU).
    pub jacobians: usize,
    /// Residual evaluations.
    pub residuals: usize,
}

/// Newton stops when its remaining error — the last correction, times rate/(1 − rate) once
/// the contraction rate is known — is below this fraction of the local-error tolerance
/// (weighted RMS norm; CVODE's `nlscoef`, Hindmarsh et al. 2005, ACM TOMS 31:363).
pub const NEWTON_TOL: f64 = 0.1;

/// The BDF2 stepper and its history.
pub struct Bdf2 {
    opts: BdfOptions,
    n: usize,
    /// Accepted points, newest last: (t, y); at most three are kept.
    hist: Vec<(f64, Vec<f64>)>,
    /// Derivative at the newest point (the BDF derivative of the last step).
    yd: Vec<f64>,
    h: f64,
    lu: Option<(faer::linalg::solvers::PartialPivLu<f64>, f64)>,
    stats: BdfStats,
}

impl Bdf2 {
    /// Start at (t0, y0); the initial derivative is made consistent by solving
    /// ∂F/∂ẏ · ẏ₀ = −F(t0, y0, 0) (F is affine in ẏ for the systems here).
    pub fn new(sys: &dyn ImplicitSystem, t0: f64, y0: Vec<f64>, opts: BdfOptions) -> Result<Self> {
        let n = sys.dim();
        if y0.len() != n {
            return Err(Error::param(
                "y0",
                y0.len(),
                format!("initial state must have {n} entries"),
            ));
        }
        for (field, v) in [
            ("rtol", opts.rtol),
            ("atol", opts.atol),
            ("initial_step", opts.initial_step),
            ("max_step", opts.max_step),
            ("min_step", opts.min_step),
        ] {
            if v.is_nan() || v <= 0.0 {
                return Err(Error::param(field, v, "must be positive"));
            }
        }
        let mut stats = BdfStats::default();
        let zero = vec![0.0; n];
        let mut f0 = vec![0.0; n];
        sys.residual(t0, &y0, &zero, &mut f0);
        let mut b = Mat::<f64>::zeros(n, n);
        let mut col = vec![0.0; n];
        let mut e = vec![0.0; n];
        for j in 0..n {
            e[j] = 1.0;
            sys.residual(t0, &y0, &e, &mut col);
            e[j] = 0.0;
            for i in 0..n {
                b[(i, j)] = col[i] - f0[i];
            }
        }
        stats.residuals += n + 1;
        let rhs = Mat::<f64>::from_fn(n, 1, |i, _| -f0[i]);
        let x = b.partial_piv_lu().solve(&rhs);
        let yd: Vec<f64> = (0..n).map(|i| x[(i, 0)]).collect();
        if yd.iter().any(|v| !v.is_finite()) {
            return Err(Error::Numerical {
                method: "BDF2".into(),
                why: format!("singular mass (drag) matrix at the initial state, t = {t0}"),
            });
        }
        Ok(Bdf2 {
            opts,
            n,
            hist: vec![(t0, y0)],
            yd,
            h: opts.initial_step.min(opts.max_step),
            lu: None,
            stats,
        })
    }

    /// Current time.
    pub fn t(&self) -> f64 {
        self.hist.last().expect("history is never empty").0
    }

    /// Current state.
    pub fn y(&self) -> &[f64] {
        &self.hist.last().expect("history is never empty").1
    }

    /// Derivative at the current point (consistent at the start, then the BDF derivative).
    pub fn yd(&self) -> &[f64] {
        &self.yd
    }

    /// The step the next attempt will use.
    pub fn next_step(&self) -> f64 {
        self.h
    }

    /// Work counters.
    pub fn stats(&self) -> BdfStats {
        self.stats
    }

    /// Quadratic (or, early on, linear) interpolation of the state at `t` between the last
    /// accepted points; `t` should lie within the last step.
    pub fn interpolate(&self, t: f64) -> Vec<f64> {
        let k = self.hist.len();
        let (t2, y2) = &self.hist[k - 1];
        if k == 1 {
            return y2.clone();
        }
        let (t1, y1) = &self.hist[k - 2];
        if k == 2 {
            let w = (t - t1) / (t2 - t1);
            return (0..self.n).map(|i| y1[i] + w * (y2[i] - y1[i])).collect();
        }
        let (t0, y0) = &self.hist[k - 3];
        lagrange3(*t0, y0, *t1, y1, *t2, y2, t)
    }

    fn weights(&self) -> Vec<f64> {
        self.y()
            .iter()
            .map(|v| 1.0 / (self.opts.atol + self.opts.rtol * v.abs()))
            .collect()
    }

    fn form_jacobian(
        &mut self,
        sys: &dyn ImplicitSystem,
        t: f64,
        y: &[f64],
        psi: &[f64],
        gh: f64,
    ) -> Result<()> {
        let n = self.n;
        let mut yd: Vec<f64> = (0..n).map(|i| (y[i] - psi[i]) / gh).collect();
        let mut f0 = vec![0.0; n];
        sys.residual(t, y, &yd, &mut f0);
        let mut jac = Mat::<f64>::zeros(n, n);
        let mut yp = y.to_vec();
        let mut f1 = vec![0.0; n];
        for j in 0..n {
            let d = 1e-7 * y[j].abs().max(1.0);
            yp[j] = y[j] + d;
            let d = yp[j] - y[j];
            yd[j] = (yp[j] - psi[j]) / gh;
            sys.residual(t, &yp, &yd, &mut f1);
            for i in 0..n {
                jac[(i, j)] = (f1[i] - f0[i]) / d;
            }
            yp[j] = y[j];
            yd[j] = (y[j] - psi[j]) / gh;
        }
        self.stats.residuals += n + 1;
        self.stats.jacobians += 1;
        self.lu = Some((jac.partial_piv_lu(), gh));
        Ok(())
    }

    /// Take one accepted step (retrying with smaller steps as needed); returns the step taken.
    pub fn step(&mut self, sys: &dyn ImplicitSystem) -> Result<f64> {
        let n = self.n;
        let w = self.weights();
        let wrms = |v: &[f64]| -> f64 {
            (v.iter().zip(&w).map(|(a, b)| (a * b).powi(2)).sum::<f64>() / n as f64).sqrt()
        };
        let mut fresh_failed = false;
        loop {
            let h = self.h;
            let t = self.t();
            if h < self.opts.min_step || !h.is_finite() {
                return Err(Error::Numerical {
                    method: "BDF2".into(),
                    why: format!(
                        "step size collapsed to {h:e} (minimum {:e}) at t = {t:e}",
                        self.opts.min_step
                    ),
                });
            }
            let t1 = t + h;
            let k = self.hist.len();
            let yn = self.hist[k - 1].1.clone();
            let (psi, gamma, pred, err_factor, order) = if k >= 3 {
                let (tm1, ym1) = &self.hist[k - 2];
                let (tm2, ym2) = &self.hist[k - 3];
                let h1 = t - tm1;
                let h2 = tm1 - tm2;
                let om = h / h1;
                let psi: Vec<f64> = (0..n)
                    .map(|i| ((1.0 + om).powi(2) * yn[i] - om * om * ym1[i]) / (1.0 + 2.0 * om))
                    .collect();
                let gamma = (1.0 + om) / (1.0 + 2.0 * om);
                let pred = lagrange3(*tm2, ym2, *tm1, ym1, t, &yn, t1);
                // Error constants on y = τ³/6 with τ = t − t1 (see the module docs).
                let r = -(((1.0 + om).powi(2) * (-h.powi(3) / 6.0)
                    - om * om * (-(h + h1).powi(3) / 6.0))
                    / (1.0 + 2.0 * om));
                let cp = h * (h + h1) * (h + h1 + h2) / 6.0;
                (psi, gamma, pred, r / (cp - r), 2)
            } else {
                let pred: Vec<f64> = (0..n).map(|i| yn[i] + h * self.yd[i]).collect();
                (yn, 1.0, pred, -0.5, 1)
            };
            let gh = gamma * h;
            let mut fresh = false;
            let stale = match &self.lu {
                None => true,
                Some((_, g)) => (gh / g - 1.0).abs() > 0.3,
            };
            if stale || fresh_failed {
                self.form_jacobian(sys, t1, &pred, &psi, gh)?;
                fresh = true;
            }
            // Newton iterations.
            let mut y = pred.clone();
            let mut yd = vec![0.0; n];
            let mut res = vec![0.0; n];
            let mut converged = false;
            let mut prev = f64::INFINITY;
            let (lu, gh_lu) = self.lu.as_ref().expect("factorised above");
            let _ = gh_lu;
            for _ in 0..6 {
                for i in 0..n {
                    yd[i] = (y[i] - psi[i]) / gh;
                }
                sys.residual(t1, &y, &yd, &mut res);
                self.stats.residuals += 1;
                let rhs = Mat::<f64>::from_fn(n, 1, |i, _| -res[i]);
                let dx = lu.solve(&rhs);
                let dy: Vec<f64> = (0..n).map(|i| dx[(i, 0)]).collect();
                if dy.iter().any(|v| !v.is_finite()) {
                    break;
                }
                for i in 0..n {
                    y[i] += dy[i];
                }
                let nrm = wrms(&dy);
                // The contraction rate is unknown on the first iteration (prev = ∞): there only
                // the size of the correction itself can show convergence.
                let rate = nrm / prev;
                if nrm < NEWTON_TOL
                    || (prev.is_finite() && rate < 0.9 && rate / (1.0 - rate) * nrm < NEWTON_TOL)
                {
                    converged = true;
                    break;
                }
                if rate > 0.9 {
                    break;
                }
                prev = nrm;
            }
            if !converged {
                self.stats.newton_failures += 1;
                if fresh {
                    self.h *= 0.25;
                    fresh_failed = false;
                } else {
                    fresh_failed = true;
                }
                continue;
            }
            fresh_failed = false;
            let est: Vec<f64> = (0..n).map(|i| err_factor * (y[i] - pred[i])).collect();
            let err = wrms(&est);
            let q = 1.0 / (order as f64 + 1.0);
            if err > 1.0 || !err.is_finite() {
                self.stats.error_failures += 1;
                let f = if err.is_finite() {
                    (0.9 * err.powf(-q)).clamp(0.2, 0.9)
                } else {
                    0.25
                };
                self.h *= f;
                continue;
            }
            for i in 0..n {
                yd[i] = (y[i] - psi[i]) / gh;
            }
            self.yd = yd;
            self.hist.push((t1, y));
            if self.hist.len() > 3 {
                self.hist.remove(0);
            }
            self.stats.steps += 1;
            let f = if err > 0.0 {
                (0.9 * err.powf(-q)).clamp(0.2, 2.0)
            } else {
                2.0
            };
            // Keep the step constant when the change would be small, so the LU is reused.
            let f = if (0.9..1.2).contains(&f) { 1.0 } else { f };
            self.h = (h * f).min(self.opts.max_step);
            return Ok(h);
        }
    }
}

/// Value at `t` of the quadratic through (t0, y0), (t1, y1), (t2, y2), per component.
fn lagrange3(t0: f64, y0: &[f64], t1: f64, y1: &[f64], t2: f64, y2: &[f64], t: f64) -> Vec<f64> {
    let l0 = (t - t1) * (t - t2) / ((t0 - t1) * (t0 - t2));
    let l1 = (t - t0) * (t - t2) / ((t1 - t0) * (t1 - t2));
    let l2 = (t - t0) * (t - t1) / ((t2 - t0) * (t2 - t1));
    (0..y0.len())
        .map(|i| l0 * y0[i] + l1 * y1[i] + l2 * y2[i])
        .collect()
}
