//! The large-N method on a strongly coupled cluster of cracks of the higher-order model:
//! crack clusters merged into one node group and the Newton solve of a group's step
//! (`large_n::clusters`, `large_n::group_newton`) converge to the same step solutions
//! as the point over-relaxation of one crack at a time, and every step satisfies the
//! Coulomb laws at every node.

use crackdamp::galerkin::{GALERKIN_NEAR_FACTOR, galerkin_dense_operator, run_galerkin_large};
use crackdamp::galerkin::{GalerkinOptions, GalerkinSystem, ModeChoice, Projection};
use crackdamp::geometry::{Crack, CrackSet};
use crackdamp::large_n::{LargeOptions, NodeGroups, NodeOperator, NodeRun, crack_clusters, crack_couplings};
use crackdamp::loading::{LoadCase, Stress};
use crackdamp::material::Material;
use crackdamp::solver::cycle::LoadProgram;
use crackdamp::solver::{NodeState, TraceRow};
use crackdamp::system::Coupling;

/// Two nearly touching stacked cracks (spacing 0.08 a), a third collinear with the
/// first (gap 0.06 a), a small one by the second's tip and a distant one: the pairs
/// that ping-pong between crack groups.
fn cluster_set() -> CrackSet {
    CrackSet::new(vec![
        Crack::new(0.0, 0.0, 1.0, 0.0),
        Crack::new(0.05, 0.08, 1.0, 0.03),
        Crack::new(2.06, 0.0, 1.0, 0.0),
        Crack::new(1.3, 0.35, 0.3, 1.0),
        Crack::new(-1.0, 3.0, 0.8, 0.7),
    ])
    .unwrap()
}

fn case() -> LoadCase {
    LoadCase::new(0.6, Stress::new(-1.0, 0.0, -1.0), Stress::new(0.0, 1.0, 0.0))
}

fn system(set: &CrackSet, modes: ModeChoice) -> GalerkinSystem {
    let opts = GalerkinOptions {
        modes,
        projection: Projection::Galerkin,
    };
    GalerkinSystem::from_load_case(set, &Material::default(), &case(), &opts, Coupling::Full).unwrap()
}

/// The previous scheme: every crack its own group, point over-relaxation only.
fn crack_by_crack(tol: f64) -> LargeOptions {
    LargeOptions {
        tol,
        cluster_max_nodes: 1,
        newton_min_nodes: usize::MAX,
        ..Default::default()
    }
}

/// Merging the cluster and solving it by Newton changes only the order of the work:
/// every step is the same fixed point to the Gauss–Seidel tolerance, so W of the steady
/// cycle agrees with the crack-by-crack point sweep to a few times `tol` relative
/// (tol = 1e-10 here: the step solutions differ by at most `tol × force scale / k` per
/// node, which enters W linearly through ~10³ node-steps; measured difference printed,
/// bound 1e-7).
#[test]
fn clustered_newton_groups_give_the_crack_by_crack_w() {
    let set = cluster_set();
    let modes = ModeChoice::Auto { tol: 1e-6 };
    let gs = system(&set, modes);
    let op = galerkin_dense_operator(&gs, &set, GALERKIN_NEAR_FACTOR).unwrap();
    let sizes = gs.layout.all_modes();
    let rho = crack_couplings(&op, sizes);
    let new = LargeOptions {
        tol: 1e-10,
        ..Default::default()
    };
    let groups = crack_clusters(&op, sizes, &new.clusters());
    eprintln!("modes {sizes:?}, couplings {rho:?}, groups {groups:?}");
    assert!(groups.len() < set.len(), "the cluster is merged");
    let program = LoadProgram::proportional(&gs.system, 5.0);
    let w_of = |opts: &LargeOptions| {
        let r = run_galerkin_large(&gs, &op, &program, None, opts, modes).unwrap();
        assert!(r.large.cycle.converged, "{:?}", r.large.cycle.failure);
        (r.large.cycle.w.unwrap(), r.large.node_solves, r.large.sweeps)
    };
    let (w_old, solves_old, sweeps_old) = w_of(&crack_by_crack(1e-10));
    let (w_new, solves_new, sweeps_new) = w_of(&new);
    let rel = w_new / w_old - 1.0;
    eprintln!(
        "W crack by crack {w_old} ({solves_old} node solves, {sweeps_old} sweeps), clustered Newton {w_new} \
         ({solves_new} node solves, {sweeps_new} sweeps): relative {rel:e}"
    );
    assert!(rel.abs() < 1e-7, "relative difference {rel:e}");
    assert!(solves_new < solves_old, "the cluster solve does less work");
}

/// Every step of a run with the clustered Newton groups satisfies the Coulomb laws at
/// every node against the forces the step solved (`[Q; P]` of the trace rows): `P ≥ 0`,
/// an open node carries no force, `|Q| ≤ f P`, and a node that slipped over a step
/// without opening ends on the cone opposite its slip (Eqs. 15–20). The residual bound
/// is `10 tol × force scale`: a converged group leaves every node within `tol ×` force
/// scale of its own solution, and the last sub-tolerance moves of the other nodes of its
/// row reach it through the row sum of the couplings over `k` (measured 0.86 tol).
///
/// The slip-direction law holds exactly when the far-field consistency tolerance is the
/// Gauss–Seidel one (`far_tol = tol`). With the default `far_tol`, a block starts from the
/// exact far field while the previous block ended on an estimate within `far_tol ×` force
/// scale of it; on the first step after a load reversal that jump can leave a node of the
/// cone just outside it, [`crackdamp::large_n::node_step`] projects it back (a slip in the
/// old direction) and the node then sticks inside the cone. Such a slip is at most
/// `(far_tol + 10 tol) × force scale / k` (measured: up to 7e-7 × force scale / k with
/// `far_tol` = 1e-5, on the first step after a reversal only), so it is allowed there.
#[test]
fn clustered_newton_steps_satisfy_the_coulomb_laws() {
    let set = cluster_set();
    let modes = ModeChoice::Auto { tol: 1e-6 };
    let gs = system(&set, modes);
    let op = galerkin_dense_operator(&gs, &set, GALERKIN_NEAR_FACTOR).unwrap();
    let program = LoadProgram::proportional(&gs.system, 5.0);
    let n = gs.n_nodes();
    let fscale = program.force_scale();
    let f = case().friction;
    let tol = 1e-9;
    for far_tol in [tol, LargeOptions::default().far_tol] {
        let opts = LargeOptions {
            tol,
            far_tol,
            ..Default::default()
        };
        let lists = crack_clusters(&op, gs.layout.all_modes(), &opts.clusters());
        assert!(lists.len() < set.len(), "the cluster is merged");
        let groups = NodeGroups::from_lists(&op, &lists);
        let run = NodeRun {
            op: &op,
            friction: &gs.system.friction,
            groups: Some(&groups),
        };
        let mut rows: Vec<TraceRow> = Vec::new();
        let r = run.program(&program, None, &opts, &mut rows);
        assert!(r.cycle.converged);
        // A slip of at most this times force scale / k may come from the projection of a
        // far-field jump (doc comment); it is not required to end on the cone.
        let projection = if far_tol > tol { far_tol + 10.0 * tol } else { 0.0 };
        let mut worst = 0.0f64;
        let (mut slipping, mut open, mut projected) = (0usize, 0usize, 0usize);
        for (s, row) in rows.iter().enumerate() {
            for j in 0..n {
                let (q, p) = (row.forces[j], row.forces[n + j]);
                let w = row.x[n + j];
                assert!(w >= 0.0);
                let mut res = (-p).max(0.0).max(q.abs() - f * p.max(0.0));
                if w > 0.0 {
                    open += 1;
                    res = res.max(p.abs()).max(q.abs());
                }
                let closed_over_step = w == 0.0 && s > 0 && rows[s - 1].x[n + j] == 0.0;
                let on_cone = match row.states[j] {
                    NodeState::SlipPos => (q + f * p).abs(),
                    NodeState::SlipNeg => (q - f * p).abs(),
                    _ => 0.0,
                };
                if closed_over_step && on_cone > 0.0 {
                    slipping += 1;
                    let slip = op.diag(j) * (row.x[j] - rows[s - 1].x[j]).abs() / fscale;
                    if on_cone > 10.0 * tol * fscale && slip <= projection {
                        projected += 1;
                    } else {
                        res = res.max(on_cone);
                    }
                }
                worst = worst.max(res / fscale);
            }
        }
        eprintln!(
            "far_tol {far_tol:e}: {} steps × {n} nodes: worst law residual {worst:e} × force scale (tol {tol:e}); \
             {slipping} slipping ({projected} by a far-field projection only), {open} open node-steps",
            rows.len(),
        );
        assert!(slipping > 0 && open > 0, "the run exercises slip and opening");
        assert!(worst <= 10.0 * tol, "law residual {worst:e} × force scale");
    }
}

/// The clustering merges the most strongly coupled pair first, respects the node cap,
/// and with `max_nodes = 1` (or a threshold above every coupling) gives the cracks'
/// contiguous groups; the groups always partition the nodes.
#[test]
fn crack_clusters_respect_threshold_and_cap() {
    use crackdamp::large_n::ClusterOptions;
    let set = cluster_set();
    let gs = system(&set, ModeChoice::Fixed(6));
    let op = galerkin_dense_operator(&gs, &set, GALERKIN_NEAR_FACTOR).unwrap();
    let sizes = gs.layout.all_modes();
    let contiguous: Vec<Vec<usize>> = (0..set.len()).map(|c| (6 * c..6 * c + 6).collect()).collect();
    let rho = crack_couplings(&op, sizes);
    let strongest = rho
        .iter()
        .cloned()
        .fold((0, 0, 0.0), |a, b| if b.2 > a.2 { b } else { a });
    let opts = |threshold, max_nodes| ClusterOptions { threshold, max_nodes };
    assert_eq!(crack_clusters(&op, sizes, &opts(1e-6, 1)), contiguous);
    assert_eq!(
        crack_clusters(&op, sizes, &opts(2.0 * strongest.2, 1024)),
        contiguous
    );
    // Only the strongest pair passes a threshold just below its coupling.
    let second = rho
        .iter()
        .map(|p| p.2)
        .filter(|&r| r < strongest.2)
        .fold(0.0, f64::max);
    let g = crack_clusters(&op, sizes, &opts(0.5 * (second + strongest.2), 1024));
    assert_eq!(g.len(), set.len() - 1);
    let merged = g.iter().find(|l| l.len() == 12).expect("one merged pair");
    assert_eq!(merged[0], 6 * strongest.0);
    assert_eq!(merged[6], 6 * strongest.1);
    // A cap below two cracks merges nothing; every grouping partitions the nodes.
    assert_eq!(crack_clusters(&op, sizes, &opts(1e-6, 11)), contiguous);
    for cap in [12, 18, 1024] {
        let g = crack_clusters(&op, sizes, &opts(1e-6, cap));
        assert!(g.iter().all(|l| l.len() <= cap));
        let mut all: Vec<usize> = g.concat();
        all.sort_unstable();
        assert_eq!(all, (0..gs.n_nodes()).collect::<Vec<_>>());
    }
}
