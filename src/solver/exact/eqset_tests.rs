//! The deferred bordering of [`EqSet`] against the immediate update and a fresh inverse.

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

/// The inverse after applying everything deferred, column by column.
fn inverse(eq: &mut EqSet) -> Vec<Vec<f64>> {
    eq.flush();
    (0..eq.inv.m).map(|j| eq.inv.col(j).to_vec()).collect()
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

/// Borders, downdates with a bordering pending, and passes (and flushes) that apply both: the inverse is
/// bit for bit that of the immediate updates (the same axpys in the same order), and within
/// 1e-12 of a fresh inverse of `G` (diagonally dominant, condition number below 10, so
/// the round-off of a few dozen O(m²) updates stays far below that).
#[test]
fn deferred_bordering_matches_immediate_updates() {
    let n = 12;
    let ks = stiffness(n, 0x2545_f491_4f6c_dd1d);
    let v: Vec<f64> = (0..2 * n).map(|i| (i as f64 * 0.37).sin()).collect();
    let start: Vec<Pair> = (0..6).flat_map(|j| node_pairs(j, n, j % 2 == 0)).collect();
    let (mut deferred, mut immediate) = (EqSet::new(&ks), EqSet::new(&ks));
    for eq in [&mut deferred, &mut immediate] {
        eq.pairs.extend_from_slice(&start);
        assert!(eq.rebuild(&ks).is_ok());
    }
    // (join, leave): join a node, then drop another while the bordering is still pending.
    let steps = [
        (6, Some(1)),
        (7, None),
        (8, Some(0)),
        (9, Some(7)),
        (1, Some(8)),
        (10, Some(9)),
    ];
    for (step, &(join, leave)) in steps.iter().enumerate() {
        let new = node_pairs(join, n, join % 3 == 0);
        add_deferred(&mut deferred, &ks, &new, &v);
        assert!(deferred.border.k > 0, "step {step}: the bordering is deferred");
        assert!(immediate.add(&ks, &new, 1000).is_ok());
        if let Some(leave) = leave {
            for eq in [&mut deferred, &mut immediate] {
                assert!(eq.remove_node(&ks, leave, 1000, None).is_ok());
            }
        }
        if step % 2 == 0 {
            // Leave the bordering and downdate pending: the next step's pass applies both.
            continue;
        }
        let (a, b) = (inverse(&mut deferred), inverse(&mut immediate));
        assert_eq!(a, b, "step {step}: deferred and immediate inverses differ");
        let m = deferred.pairs.len();
        let g = |i: usize, j: usize| EqSet::g(&ks, &deferred.pairs[i], &deferred.pairs[j]);
        let fresh = invert(&mut LuWork::default(), m, g).ok().unwrap().clone();
        let scale = (0..m)
            .map(|j| a[j].iter().fold(0.0f64, |s, x| s.max(x.abs())))
            .fold(0.0, f64::max);
        for j in 0..m {
            for i in 0..m {
                assert!(
                    (a[j][i] - fresh[(i, j)]).abs() <= 1e-12 * scale,
                    "step {step}: entry ({i}, {j}) {} vs {}",
                    a[j][i],
                    fresh[(i, j)]
                );
            }
        }
    }
}
