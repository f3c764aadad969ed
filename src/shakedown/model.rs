//! The compressed LP rows of the dense model in non-dimensional form (slip by `F/k`,
//! forces by `F`, rows normalised to unit length).

use super::*;

pub(crate) struct Model {
    pub(crate) n: usize,
    pub(crate) ks: f64,
    pub(crate) fs: f64,
    /// `A` (symmetric), `D` and `Dᵀ`, unscaled.
    pub(crate) a: Mat<f64>,
    pub(crate) d: Mat<f64>,
    pub(crate) dt: Mat<f64>,
    pub(crate) f: Vec<f64>,
    pub(crate) q0: Vec<f64>,
    pub(crate) p0: Vec<f64>,
    pub(crate) q1: Vec<f64>,
    pub(crate) p1: Vec<f64>,
    pub(crate) cp: Vec<f64>,
    pub(crate) cm: Vec<f64>,
    pub(crate) hp: Vec<f64>,
    pub(crate) hm: Vec<f64>,
    /// Frictionless nodes (they get a contact row).
    pub(crate) prow: Vec<usize>,
}

impl Model {
    pub(crate) fn new(sys: &FrictionSystem) -> Model {
        let n = sys.n();
        let ks_mat = &sys.stiffness;
        let a = ks_mat.submatrix(0, 0, n, n).to_owned();
        let d = ks_mat.submatrix(n, 0, n, n).to_owned();
        let dt = d.transpose().to_owned();
        let f = sys.friction.clone();
        let q0: Vec<f64> = (0..n).map(|j| sys.mean_load[j]).collect();
        let p0: Vec<f64> = (0..n).map(|j| sys.mean_load[n + j]).collect();
        let q1: Vec<f64> = (0..n).map(|j| sys.amplitude[j]).collect();
        let p1: Vec<f64> = (0..n).map(|j| sys.amplitude[n + j]).collect();
        let cp = (0..n).map(|j| (q1[j] - f[j] * p1[j]).abs()).collect();
        let cm = (0..n).map(|j| (q1[j] + f[j] * p1[j]).abs()).collect();
        let hp = (0..n).map(|j| f[j] * p0[j] - q0[j]).collect();
        let hm = (0..n).map(|j| f[j] * p0[j] + q0[j]).collect();
        let prow = (0..n).filter(|&j| f[j] == 0.0).collect();
        Model {
            n,
            ks: sys.k_scale(),
            fs: sys.force_scale(1.0),
            a,
            d,
            dt,
            f,
            q0,
            p0,
            q1,
            p1,
            cp,
            cm,
            hp,
            hm,
            prow,
        }
    }

    /// The model of the nodes `idx` alone: the other nodes keep zero slip and lose their
    /// rows (principal submatrices of `A` and `D`, the same scales).
    pub(crate) fn subset(&self, idx: &[usize]) -> Model {
        let pick = |x: &[f64]| -> Vec<f64> { idx.iter().map(|&i| x[i]).collect() };
        let sub = |m: &Mat<f64>| Mat::from_fn(idx.len(), idx.len(), |i, l| m[(idx[i], idx[l])]);
        let f = pick(&self.f);
        Model {
            n: idx.len(),
            ks: self.ks,
            fs: self.fs,
            a: sub(&self.a),
            d: sub(&self.d),
            dt: sub(&self.dt),
            prow: (0..idx.len()).filter(|&j| f[j] == 0.0).collect(),
            f,
            q0: pick(&self.q0),
            p0: pick(&self.p0),
            q1: pick(&self.q1),
            p1: pick(&self.p1),
            cp: pick(&self.cp),
            cm: pick(&self.cm),
            hp: pick(&self.hp),
            hm: pick(&self.hm),
        }
    }

    /// Rows: `[(+,0..N), (−,0..N), contact rows of frictionless nodes, λ ≥ 0]`.
    pub(crate) fn rows(&self) -> usize {
        2 * self.n + self.prow.len() + 1
    }

    pub(crate) fn tau_row(&self) -> usize {
        self.rows() - 1
    }

    /// Unscaled row `r`: v-coefficients into `out`, returns `(c_r, h_r)`.
    pub(crate) fn row_unscaled(&self, r: usize, out: &mut [f64]) -> (f64, f64) {
        let n = self.n;
        if r < 2 * n {
            let (j, s) = if r < n { (r, 1.0) } else { (r - n, -1.0) };
            let f = self.f[j];
            for i in 0..n {
                out[i] = s * self.a[(i, j)] - f * self.dt[(i, j)];
            }
            if s > 0.0 {
                (self.cp[j], self.hp[j])
            } else {
                (self.cm[j], self.hm[j])
            }
        } else if r < 2 * n + self.prow.len() {
            let j = self.prow[r - 2 * n];
            for i in 0..n {
                out[i] = -self.dt[(i, j)];
            }
            (self.p1[j].abs(), self.p0[j])
        } else {
            out.iter_mut().for_each(|x| *x = 0.0);
            (0.0, 0.0)
        }
    }

    pub(crate) fn unscale_v(&self, x: &[f64]) -> Vec<f64> {
        x[..self.n].iter().map(|v| v * self.fs / self.ks).collect()
    }

    /// Forces `(Q, P)` at slip `v`, `λ`, `g`.
    pub(crate) fn forces(&self, v: &[f64], lambda: f64, g: f64) -> (Vec<f64>, Vec<f64>) {
        let av = crate::dense::mat_vec(self.a.as_ref(), v);
        let dv = crate::dense::mat_vec(self.d.as_ref(), v);
        let q = (0..self.n)
            .map(|j| self.q0[j] + lambda * g * self.q1[j] + av[j])
            .collect();
        let p = (0..self.n)
            .map(|j| self.p0[j] + lambda * g * self.p1[j] + dv[j])
            .collect();
        (q, p)
    }

    /// A node with `P ≤ tol·F` at `g = ±1`, if any: the smallest `P` wins, and values
    /// within round-off of zero (`ZERO_FORCE_REL · F`) count as zero, so that among nodes at
    /// `P = 0` the first one wins whatever the units.
    pub(crate) fn separation_node(&self, v: &[f64], lambda: f64, tol: f64) -> Option<usize> {
        let mut best: Option<(f64, usize)> = None;
        for g in [-1.0, 1.0] {
            let (_, p) = self.forces(v, lambda, g);
            for (j, &pj) in p.iter().enumerate() {
                let pj = if pj <= ZERO_FORCE_REL * self.fs { 0.0 } else { pj };
                if pj <= tol * self.fs && best.is_none_or(|(b, bj)| pj.total_cmp(&b).then(j.cmp(&bj)).is_lt())
                {
                    best = Some((pj, j));
                }
            }
        }
        best.map(|b| b.1)
    }
}

/// Which column multiplies the scalar variable.
#[derive(Clone, Copy)]
pub(crate) enum Column {
    /// `τ = λ`, column `c` (λ2, λ1).
    Amplitude,
    /// `τ = r` (ball radius) at fixed `λ`: column `‖row‖`, rhs `h − c λ`.
    Chebyshev(f64),
}

/// Dense row-major LP rows `W x ≤ h` over `x = (v̂, τ)`, rows normalised to unit length.
pub(crate) struct LpData {
    pub(crate) w: Vec<f64>,
    pub(crate) h: Vec<f64>,
    /// Scaled τ-coefficients before normalisation (used for crash sources).
    pub(crate) raw_e: Vec<f64>,
    /// The normalisation of each row (its length in scaled units).
    pub(crate) norm: Vec<f64>,
    pub(crate) m: usize,
    pub(crate) nc: usize,
}

impl LpData {
    pub(crate) fn build(model: &Model, col: Column) -> LpData {
        let n = model.n;
        let nc = n + 1;
        let m = model.rows();
        let mut w = vec![0.0; m * nc];
        let mut meta = vec![(0.0, 0.0, 0.0); m];
        w.par_chunks_mut(nc)
            .zip(meta.par_iter_mut())
            .enumerate()
            .for_each(|(r, (row, meta))| {
                let (c, h) = model.row_unscaled(r, &mut row[..n]);
                for x in row[..n].iter_mut() {
                    *x /= model.ks;
                }
                let vnorm = row[..n].iter().map(|x| x * x).sum::<f64>().sqrt();
                let (e, rhs) = if r == model.tau_row() {
                    (-1.0, 0.0)
                } else {
                    match col {
                        Column::Amplitude => (c / model.fs, h / model.fs),
                        Column::Chebyshev(lambda) => (vnorm, (h - c * lambda) / model.fs),
                    }
                };
                row[n] = e;
                let norm = (vnorm * vnorm + e * e).sqrt();
                let norm = if norm > 0.0 { norm } else { 1.0 };
                for x in row.iter_mut() {
                    *x /= norm;
                }
                *meta = (rhs / norm, norm, e);
            });
        LpData {
            w,
            h: meta.iter().map(|m| m.0).collect(),
            raw_e: meta.iter().map(|m| m.2).collect(),
            norm: meta.iter().map(|m| m.1).collect(),
            m,
            nc,
        }
    }
}

impl LpData {
    /// A copy with one more row (normalised), inserted before the last (λ ≥ 0) row's
    /// end: rows keep their indices, the new row is `m`.
    pub(crate) fn with_row(&self, (row, rhs, norm): (Vec<f64>, f64, f64)) -> LpData {
        let mut w = self.w.clone();
        w.extend_from_slice(&row);
        let mut h = self.h.clone();
        h.push(rhs);
        let mut raw_e = self.raw_e.clone();
        raw_e.push(row[self.nc - 1] * norm);
        let mut norms = self.norm.clone();
        norms.push(norm);
        LpData {
            w,
            h,
            raw_e,
            norm: norms,
            m: self.m + 1,
            nc: self.nc,
        }
    }
}

/// The reversed width row of node `j` in scaled, normalised form:
/// `2 f_j D_j·v / k − 2 β_j λ / F ≤ −2 f_j P0_j / F` (both rows tight ⇔ equality).
pub(crate) fn width_row(model: &Model, j: usize) -> (Vec<f64>, f64, f64) {
    let n = model.n;
    let f = model.f[j];
    let mut row: Vec<f64> = (0..n).map(|i| 2.0 * f * model.dt[(i, j)] / model.ks).collect();
    row.push(-(model.cp[j] + model.cm[j]) / model.fs);
    let rhs = -(model.hp[j] + model.hm[j]) / model.fs;
    let norm = dot(&row, &row).sqrt();
    let norm = if norm > 0.0 { norm } else { 1.0 };
    (row.iter().map(|x| x / norm).collect(), rhs / norm, norm)
}
