//! Initial slips (Section 4.2): zero, from a file, or drawn from the admissible set at
//! the mean load by hit-and-run.
//!
//! The admissible set at the mean load (all nodes closed, `w = 0`) is the polytope
//! `S = { v : P_j(v) ≥ 0, |Q_j(v)| ≤ f_j P_j(v) }` with `Q = Q0 + A v`, `P = P0 + D v`.
//! Hit-and-run (Smith 1984) from an interior point is a Markov chain whose stationary law
//! is uniform on `S`: pick a uniformly random direction, find the chord of `S` through the
//! current point, jump to a uniform point on it. Chains start at the zero-shear point
//! `v* = −A⁻¹ Q0` (interior whenever every `P_j(v*) > 0`), burn in for
//! `burn_in` steps and are thinned by `thin` steps between samples. Uniformity on a
//! 2-D polytope is checked by a test; in N dimensions mixing needs O(N²) steps or more,
//! hence the defaults below scale with N.

use crate::dense::{Col, ColExt, Mat, MatExt};
use crate::error::InputError;
use crate::system::FrictionSystem;
use rand::Rng;
use rand_distr::{Distribution, StandardNormal};

/// The admissible polytope `G v ≤ h` of initial slips at the mean load.
#[derive(Debug, Clone)]
pub struct SlipPolytope {
    /// Constraint rows (3N × N).
    pub g: Mat<f64>,
    /// Right-hand sides (3N).
    pub h: Col<f64>,
}

impl SlipPolytope {
    /// Rows: `Q − fP ≤ 0`, `−Q − fP ≤ 0`, `−P ≤ 0` for every node at g = 0, w = 0.
    pub fn at_mean_load(sys: &FrictionSystem) -> Self {
        let n = sys.n();
        let ks = &sys.stiffness;
        let mut g = Mat::zeros(3 * n, n);
        let mut h = Col::zeros(3 * n);
        for j in 0..n {
            let f = sys.friction[j];
            let (q0, p0) = (sys.mean_load[j], sys.mean_load[n + j]);
            for i in 0..n {
                let (a, d) = (ks[(j, i)], ks[(n + j, i)]);
                g[(3 * j, i)] = a - f * d;
                g[(3 * j + 1, i)] = -a - f * d;
                g[(3 * j + 2, i)] = -d;
            }
            h[3 * j] = f * p0 - q0;
            h[3 * j + 1] = f * p0 + q0;
            h[3 * j + 2] = p0;
        }
        SlipPolytope { g, h }
    }

    /// Slack `h − G v` (all positive inside).
    pub fn slack(&self, v: &Col<f64>) -> Col<f64> {
        &self.h - &self.g.mul_vec(v)
    }
}

/// Hit-and-run sampler of the admissible initial slips.
pub struct SlipSampler {
    poly: SlipPolytope,
    v: Col<f64>,
    slack: Col<f64>,
    thin: usize,
    steps: usize,
}

impl SlipSampler {
    /// Start a chain at the zero-shear point and burn it in. `burn_in`/`thin` of `None`
    /// default to `20 N + 200` and `2 N + 10` steps. Errors if the zero-shear point is
    /// not interior (a node has `P ≤ 0` there, e.g. a crack open at the mean load, or
    /// `f = 0`, for which the admissible set has no interior).
    pub fn new(
        sys: &FrictionSystem,
        burn_in: Option<usize>,
        thin: Option<usize>,
        rng: &mut impl Rng,
    ) -> Result<Self, InputError> {
        let n = sys.n();
        let a = sys.stiffness.submatrix(0, 0, n, n).to_owned();
        let minus_q0: Vec<f64> = (0..n).map(|j| -sys.mean_load[j]).collect();
        let v = crate::dense::solve_checked(&a, &minus_q0, 0.0).ok_or_else(|| {
            InputError::invalid("--init random", "the slip block A of the stiffness is singular")
        })?;
        let poly = SlipPolytope::at_mean_load(sys);
        let slack = poly.slack(&v);
        let scale = poly.h.amax().max(f64::MIN_POSITIVE);
        if let Some((r, _)) = slack.iter().enumerate().find(|(_, s)| **s <= 1e-12 * scale) {
            return Err(InputError::invalid(
                "--init random",
                format!(
                    "node {} has no room to stick at the mean load (P ≤ 0 or f = 0 at the zero-shear slip): \
                     the admissible set of initial slips has no interior",
                    r / 3
                ),
            ));
        }
        let mut s = SlipSampler {
            poly,
            v,
            slack,
            thin: thin.unwrap_or(2 * n + 10),
            steps: 0,
        };
        for _ in 0..burn_in.unwrap_or(20 * n + 200) {
            s.step(rng);
        }
        Ok(s)
    }

    fn step(&mut self, rng: &mut impl Rng) {
        let n = self.v.len();
        let d = Col::from_fn(n, |_| StandardNormal.sample(rng));
        let gd = self.poly.g.mul_vec(&d);
        // Chord: slack − t gd ≥ 0.
        let (mut lo, mut hi) = (f64::NEG_INFINITY, f64::INFINITY);
        for (s, c) in self.slack.iter().zip(gd.iter()) {
            if *c > 0.0 {
                hi = hi.min(s / c);
            } else if *c < 0.0 {
                lo = lo.max(s / c);
            }
        }
        if !(lo.is_finite() && hi.is_finite()) || hi <= lo {
            return; // unbounded or degenerate direction: stay (keeps the chain valid)
        }
        let t = lo + (hi - lo) * rng.random::<f64>();
        self.v.axpy(t, &d);
        self.slack.axpy(-t, &gd);
        // Re-synchronise the slack every 64 steps to stop round-off drift.
        self.steps += 1;
        if self.steps.is_multiple_of(64) {
            self.slack = self.poly.slack(&self.v);
        }
    }

    /// Next sample (after `thin` steps), strictly inside the polytope.
    pub fn sample(&mut self, rng: &mut impl Rng) -> Vec<f64> {
        for _ in 0..self.thin.max(1) {
            self.step(rng);
        }
        self.v.iter().copied().collect()
    }
}

/// Read initial slips from a CSV with a column `v0` (one row per node, `#` comments).
pub fn read_initial_slips(path: &std::path::Path, n: usize) -> Result<Vec<f64>, InputError> {
    let text = std::fs::read_to_string(path).map_err(|source| InputError::Io {
        path: path.to_path_buf(),
        source,
    })?;
    let rows = crate::geometry::parse_numeric_csv(&text, path, &["v0"])?;
    if rows.len() != n {
        return Err(InputError::File {
            path: path.to_path_buf(),
            message: format!("expected {n} rows of v0 (one per crack), found {}", rows.len()),
        });
    }
    Ok(rows.into_iter().map(|(_, v)| v[0]).collect())
}
