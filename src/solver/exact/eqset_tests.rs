//! The inverse of [`EqSet`] kept as stored part plus rank-1 terms, against a fresh inverse.

use super::*;

/// A random symmetric, diagonally dominant `2n × 2n` stiffness (xorshift, fixed seed).
fn stiffness(n: usize, seed: u64) -> Mat<f64> {
    let mut s = seed;
    let mut next = move || {
        s ^= s << 13;
        s ^= s >> 7;
        s ^= s << 17;
        (s >> 11) as f64 / (1u64 << 53) as f64 - 0.5
    };
    let m = 2 * n;
    let mut k = Mat::zeros(m, m);
    for j in 0..m {
        for i in 0..j {
            let v = next();
            k[(i, j)] = v;
            k[(j, i)] = v;
        }
        k[(j, j)] = m as f64;
    }
    k
}

/// Pairs of node `j` (of `n`): open (two single rows) or slipping with friction 0.6.
fn node_pairs(j: usize, n: usize, open: bool) -> Vec<Pair> {
    if open {
        vec![
            Pair {
                node: j,
                col: j,
                row: Row::single(j),
            },
            Pair {
                node: j,
                col: n + j,
                row: Row::single(n + j),
            },
        ]
    } else {
        vec![Pair {
            node: j,
            col: j,
            row: Row::slip(j, n, 1.0, 0.6),
        }]
    }
}

/// The current inverse `S + L C` column by column, without writing the terms out.
fn inverse(eq: &EqSet) -> Vec<Vec<f64>> {
    (0..eq.inv.m)
        .map(|j| {
            let mut col = eq.inv.col(j).to_vec();
            eq.terms.add_column(j, &mut col);
            col
        })
        .collect()
}

/// Largest `|a_ij − fresh_ij|` over the largest `|a_ij|`, with `fresh` a fresh inverse of
/// the set's `G`.
fn error_to_fresh(eq: &EqSet, ks: &Mat<f64>, a: &[Vec<f64>]) -> f64 {
    let m = eq.pairs.len();
    let g = |i: usize, j: usize| EqSet::g(ks, &eq.pairs[i], &eq.pairs[j]);
    let fresh = invert(&mut LuWork::default(), m, g).ok().unwrap().clone();
    let scale = (0..m)
        .map(|j| a[j].iter().fold(0.0f64, |s, x| s.max(x.abs())))
        .fold(0.0, f64::max);
    let mut err = 0.0f64;
    for j in 0..m {
        for i in 0..m {
            err = err.max((a[j][i] - fresh[(i, j)]).abs());
        }
    }
    err / scale
}

/// Border `eq` by `new` through [`EqSet::add_prepared`] with the rates (the deferred path):
/// `G⁻¹b` and `cG⁻¹` from a pass over the inverse, `u0` from a solve.
fn add_deferred(eq: &mut EqSet, ks: &Mat<f64>, new: &[Pair], v: &[f64]) -> Vec<f64> {
    let m = eq.pairs.len();
    let mut b = Vec::new();
    let mut c = Vec::new();
    for p in new {
        b.extend(eq.pairs.iter().map(|q| EqSet::g(ks, q, p)));
        c.extend(eq.pairs.iter().map(|q| EqSet::g(ks, p, q)));
    }
    let (mut inv_b, mut c_inv) = (vec![0.0; b.len()], vec![0.0; c.len()]);
    eq.solve_and_left(&b, &mut inv_b, &c, &mut c_inv);
    let rhs = |r: &Row| r.c1 * v[r.i1] + r.c2 * v[r.i2];
    let mut u0 = vec![0.0; m];
    let mut scratch = Vec::new();
    eq.solve_neg_into(rhs, &mut scratch, &mut u0);
    let fill = |t: usize, ib: &mut [f64], ci: &mut [f64]| {
        ib.copy_from_slice(&inv_b[t * m..(t + 1) * m]);
        ci.copy_from_slice(&c_inv[t * m..(t + 1) * m]);
    };
    let mut u = Vec::new();
    assert!(
        eq.add_prepared(ks, new, 1000, &fill, Some(((&rhs, &mut u), &u0)))
            .is_ok()
    );
    u
}

/// Borders (from the rate problem's pass and on their own) and downdates, with more
/// updates than [`max_terms`](super::super::lowrank::max_terms) so that the terms are written out several times, some with
/// terms pending across a downdate: after every step the inverse `S + L C` is within 1e-12
/// of a fresh inverse of `G` (diagonally dominant, condition number below 10, so the
/// round-off of a few dozen O(m²) updates stays far below that), writing the terms out
/// changes it by round-off only (1e-14), and the rates carried by corrections agree with a
/// solve to 1e-12.
#[test]
fn low_rank_inverse_matches_a_fresh_inverse() {
    let n = 40;
    let ks = stiffness(n, 0x2545_f491_4f6c_dd1d);
    let v: Vec<f64> = (0..2 * n).map(|i| (i as f64 * 0.37).sin()).collect();
    let rhs = |r: &Row| r.c1 * v[r.i1] + r.c2 * v[r.i2];
    let start: Vec<Pair> = (0..6).flat_map(|j| node_pairs(j, n, j % 2 == 0)).collect();
    let mut eq = EqSet::new(&ks);
    eq.pairs.extend_from_slice(&start);
    assert!(eq.rebuild(&ks).is_ok());
    let mut members: Vec<usize> = (0..6).collect();
    let mut written = 0;
    for step in 0..60 {
        let join = (6 + 7 * step) % n;
        let before = eq.terms.k;
        if !members.contains(&join) {
            let new = node_pairs(join, n, join % 3 == 0);
            let u = if step % 3 == 2 {
                assert!(eq.add(&ks, &new, 10_000).is_ok());
                None
            } else {
                Some(add_deferred(&mut eq, &ks, &new, &v))
            };
            members.push(join);
            if let Some(u) = u {
                let mut fresh = vec![0.0; eq.pairs.len()];
                eq.solve_neg_into(rhs, &mut Vec::new(), &mut fresh);
                for (a, b) in u.iter().zip(&fresh) {
                    assert!((a - b).abs() <= 1e-12, "step {step}: rates {a} vs {b}");
                }
            }
        }
        if step % 4 != 1 && members.len() > 3 {
            let leave = members.remove((step * 5) % members.len());
            assert!(eq.remove_node(&ks, leave, 10_000, None).is_ok());
        }
        if eq.terms.k < before {
            written += 1;
        }
        let a = inverse(&eq);
        assert!(error_to_fresh(&eq, &ks, &a) <= 1e-12, "step {step}");
        if step % 25 == 24 {
            eq.flush();
            let b = inverse(&eq);
            let scale = a.iter().flatten().fold(0.0f64, |s, x| s.max(x.abs()));
            for (x, y) in a.iter().flatten().zip(b.iter().flatten()) {
                assert!(
                    (x - y).abs() <= 1e-14 * scale,
                    "step {step}: written out {x} vs {y}"
                );
            }
        }
    }
    assert!(written >= 2, "the terms were written out {written} times");
}
