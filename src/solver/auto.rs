//! Method choice: which model and algorithm a run uses when the user asks for `auto`.
//!
//! One policy for cycles and for shakedown bounds, with one set of thresholds, so that the
//! command-line tool, the Python bindings and library users all get the same choice:
//! - a steady cycle uses the dense exact event-driven solver up to [`DENSE_MAX_N`] cracks
//!   while its memory ([`dense_bytes`]) fits in half of the available memory, and the
//!   large-N method above ([`choose_method`]);
//! - shakedown bounds use the dense model (λ1 and λ2 by the exact simplex) up to
//!   [`BOUNDS_DENSE_MAX_N`] cracks, and the sparse operator's λ2 above
//!   ([`choose_bounds_model`]).
//!
//! A cyclic run's requested method (`auto` included) is resolved by
//! [`resolve_cycle_method`]: inputs only the dense system can take (a bare system, no
//! coupling, random initial slips, an event trace) use the dense exact solver; otherwise
//! [`choose_method`] decides on the number of nodes: the cracks of the first-order model,
//! the `T = Σ M_j` friction nodes of the higher-order model (whose exact solver costs the
//! same per node: events × O(T²)), so a higher-order system of more than
//! [`DENSE_MAX_N`] nodes runs the large-N method on its node operator
//! ([`crate::galerkin::run_galerkin_large`]).
//!
//! The available memory is read from the operating system ([`available_bytes`]); where it
//! cannot be read the memory condition is taken as met.

use crate::error::InputError;
use serde::Serialize;
use std::str::FromStr;

/// Which method [`choose_method`] picked.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "kebab-case")]
pub enum Method {
    /// Dense stiffness and the exact event-driven solver.
    DenseExact,
    /// Sparse operator and the incremental projected Gauss–Seidel method of the large-N module.
    LargeN,
}

/// The outcome of [`choose_method`].
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct MethodChoice {
    /// The method.
    pub method: Method,
    /// Estimated peak memory of the dense exact path, bytes ([`dense_bytes`]).
    pub dense_bytes: u64,
    /// Why (one sentence, for the output).
    pub reason: String,
}

/// Largest N for which [`choose_method`] picks the dense exact solver (its cost grows
/// as O(N³) per cycle).
pub const DENSE_MAX_N: usize = 500;

/// Largest N for which [`choose_bounds_model`] picks the dense shakedown model (λ1 and λ2
/// by the exact dual simplex; memory about `60 N²` bytes).
pub const BOUNDS_DENSE_MAX_N: usize = 2000;

/// Estimated peak memory of the dense exact path: the raw `K`, `Ks` and the solver's
/// equality-set inverse, `3 (2N)² × 8` bytes, plus 16 MB.
pub fn dense_bytes(n: usize) -> u64 {
    let m = 2 * n as u64;
    3 * m * m * 8 + (16 << 20)
}

/// Choose between the dense exact solver and the large-N method: dense exact iff
/// `N ≤ DENSE_MAX_N` and [`dense_bytes`]`(N) ≤ available_bytes / 2`; otherwise large-N.
pub fn choose_method(n: usize, available_bytes: u64) -> MethodChoice {
    let dense = dense_bytes(n);
    if n <= DENSE_MAX_N && dense <= available_bytes / 2 {
        MethodChoice {
            method: Method::DenseExact,
            dense_bytes: dense,
            reason: format!(
                "N = {n} ≤ {DENSE_MAX_N} and the dense path needs about {} MB of {} MB available",
                dense >> 20,
                available_bytes >> 20
            ),
        }
    } else {
        let why = if n > DENSE_MAX_N {
            format!("N = {n} > {DENSE_MAX_N} (the exact solver costs O(N³) per cycle)")
        } else {
            format!(
                "the dense path needs about {} MB, more than half of the {} MB available",
                dense >> 20,
                available_bytes >> 20
            )
        };
        MethodChoice {
            method: Method::LargeN,
            dense_bytes: dense,
            reason: why,
        }
    }
}

/// Largest number of friction nodes `T` for which a large-N run of the higher-order model
/// uses the dense node operator ([`choose_node_operator`]): its build holds three dense
/// `2T × 2T` matrices (`96 T²` bytes, 1.5 GB at T = 4000) and costs `O(T² M)`.
pub const GALERKIN_DENSE_NODES_MAX: usize = 4000;

/// The node operator of a large-N run of the higher-order model.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "kebab-case")]
pub enum NodeOperatorKind {
    /// The dense node stiffness, split near/far ([`crate::galerkin::galerkin_dense_operator`]).
    Dense,
    /// The sparse node operator ([`crate::galerkin::sparse::GalerkinSparse`]).
    Sparse,
}

/// The outcome of [`choose_node_operator`].
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct NodeOperatorChoice {
    /// The operator.
    pub operator: NodeOperatorKind,
    /// Why (one sentence, for the output).
    pub reason: String,
}

/// The node operator of a large-N run of the higher-order model with `nodes` friction
/// nodes: dense iff `nodes ≤ GALERKIN_DENSE_NODES_MAX` and its build (`96 T²` bytes)
/// fits in half of `available_bytes`; sparse otherwise.
pub fn choose_node_operator(nodes: usize, available_bytes: u64) -> NodeOperatorChoice {
    let dense = 96 * (nodes as u64).pow(2);
    if nodes <= GALERKIN_DENSE_NODES_MAX && dense <= available_bytes / 2 {
        NodeOperatorChoice {
            operator: NodeOperatorKind::Dense,
            reason: format!("dense node operator: T = {nodes} ≤ {GALERKIN_DENSE_NODES_MAX} nodes"),
        }
    } else {
        NodeOperatorChoice {
            operator: NodeOperatorKind::Sparse,
            reason: format!(
                "sparse node operator: T = {nodes} nodes (dense up to {GALERKIN_DENSE_NODES_MAX} nodes and half the available memory)"
            ),
        }
    }
}

/// Which model [`choose_bounds_model`] picked for the shakedown bounds.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "kebab-case")]
pub enum BoundsModel {
    /// Dense stiffness: λ1 and λ2, each by the exact simplex.
    Dense,
    /// Sparse (FMM) operator: λ1 and λ2 with certified brackets.
    LargeN,
}

/// The outcome of [`choose_bounds_model`].
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct BoundsChoice {
    /// The model.
    pub model: BoundsModel,
    /// Why (one sentence, for the output).
    pub reason: String,
}

/// Choose the shakedown model for `n` cracks: dense iff `N ≤ BOUNDS_DENSE_MAX_N`.
pub fn choose_bounds_model(n: usize) -> BoundsChoice {
    if n <= BOUNDS_DENSE_MAX_N {
        BoundsChoice {
            model: BoundsModel::Dense,
            reason: format!("auto: N = {n} ≤ {BOUNDS_DENSE_MAX_N}"),
        }
    } else {
        BoundsChoice {
            model: BoundsModel::LargeN,
            reason: format!("auto: N = {n} > {BOUNDS_DENSE_MAX_N}"),
        }
    }
}

/// The memory reading the policy uses (it lives with the memory checks in
/// [`crate::numerics`], which every dense allocation consults).
pub use crate::numerics::available_bytes;

/// The method a user asks for in a cyclic run.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "kebab-case")]
pub enum CycleMethod {
    /// Let [`resolve_cycle_method`] choose.
    Auto,
    /// Dense stiffness, exact event-driven solver.
    Exact,
    /// Dense stiffness, incremental LCP stepping.
    Incremental,
    /// Sparse operator, the large-N method.
    LargeN,
}

impl FromStr for CycleMethod {
    type Err = InputError;
    /// `auto`, `exact`, `incremental` or `large-n`.
    fn from_str(s: &str) -> Result<Self, InputError> {
        match s {
            "auto" => Ok(CycleMethod::Auto),
            "exact" => Ok(CycleMethod::Exact),
            "incremental" => Ok(CycleMethod::Incremental),
            "large-n" => Ok(CycleMethod::LargeN),
            _ => Err(InputError::invalid(
                "method",
                format!("expected auto, exact, incremental or large-n, got `{s}`"),
            )),
        }
    }
}

/// The features of a cyclic run's input that decide which methods can run it.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct CycleInput {
    /// Number of nodes N.
    pub n: usize,
    /// The input is a bare discrete system (no cracks: no sparse operator).
    pub bare_system: bool,
    /// Crack interaction switched off (`Coupling::None`, a diagonal dense system).
    pub uncoupled: bool,
    /// Initial slips drawn from the admissible set (needs the dense slip polytope).
    pub random_init: bool,
    /// An event trace is requested (only the dense methods record one).
    pub trace: bool,
    /// The higher-order crack model ([`crate::galerkin`]); `n` is then its number of
    /// friction nodes `T = Σ M_j`.
    pub higher_order: bool,
    /// Both crack models are run and compared (`compare_models`); only the dense
    /// methods run the comparison.
    pub compare_models: bool,
}

impl CycleInput {
    /// Why the input needs the dense system, if it does.
    pub fn needs_dense(&self) -> Option<&'static str> {
        if self.bare_system {
            Some("a bare system (system JSON)")
        } else if self.uncoupled {
            Some("coupling none")
        } else if self.random_init {
            Some("random initial slips (init = random)")
        } else if self.trace {
            Some("an event trace")
        } else if self.compare_models {
            Some("a model comparison (compare_models)")
        } else {
            None
        }
    }
}

/// The method [`resolve_cycle_method`] settled on (never `Auto`) and why.
#[derive(Debug, Clone, PartialEq, Eq, Serialize)]
pub struct CycleMethodChoice {
    /// The method to run.
    pub method: CycleMethod,
    /// Why, when it was chosen automatically.
    pub reason: Option<String>,
}

/// Resolve a requested method for an input: `Auto` gives the dense exact solver when the
/// input needs the dense system ([`CycleInput::needs_dense`]) and otherwise
/// [`choose_method`] with `available` bytes (`None`: unknown, taken as enough). An
/// explicit `LargeN` for an input that needs the dense system is an error naming
/// `method`; other explicit methods are returned as they are.
pub fn resolve_cycle_method(
    requested: CycleMethod,
    input: &CycleInput,
    available: Option<u64>,
) -> Result<CycleMethodChoice, InputError> {
    match requested {
        CycleMethod::Auto => {
            if let Some(why) = input.needs_dense() {
                return Ok(CycleMethodChoice {
                    method: CycleMethod::Exact,
                    reason: Some(format!("dense exact: the input needs the dense system ({why})")),
                });
            }
            let c = choose_method(input.n, available.unwrap_or(u64::MAX));
            let method = match c.method {
                Method::DenseExact => CycleMethod::Exact,
                Method::LargeN => CycleMethod::LargeN,
            };
            let reason = if input.higher_order {
                format!("higher-order model, counted in friction nodes: {}", c.reason)
            } else {
                c.reason
            };
            Ok(CycleMethodChoice {
                method,
                reason: Some(reason),
            })
        }
        CycleMethod::LargeN => match input.needs_dense() {
            Some(why) => Err(InputError::invalid(
                "method",
                format!("large-n cannot run {why}; use exact or incremental"),
            )),
            None => Ok(CycleMethodChoice {
                method: CycleMethod::LargeN,
                reason: None,
            }),
        },
        m => Ok(CycleMethodChoice {
            method: m,
            reason: None,
        }),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn thresholds_pick_the_stated_model() {
        let gb = 1u64 << 30;
        assert_eq!(choose_method(100, 8 * gb).method, Method::DenseExact);
        assert_eq!(choose_method(DENSE_MAX_N + 1, 64 * gb).method, Method::LargeN);
        let dense = NodeOperatorKind::Dense;
        assert_eq!(
            choose_node_operator(GALERKIN_DENSE_NODES_MAX, 64 * gb).operator,
            dense
        );
        assert_eq!(
            choose_node_operator(GALERKIN_DENSE_NODES_MAX + 1, 64 * gb).operator,
            NodeOperatorKind::Sparse
        );
        assert_eq!(
            choose_node_operator(1000, 1 << 20).operator,
            NodeOperatorKind::Sparse
        );
        assert_eq!(choose_bounds_model(BOUNDS_DENSE_MAX_N).model, BoundsModel::Dense);
        assert_eq!(
            choose_bounds_model(BOUNDS_DENSE_MAX_N + 1).model,
            BoundsModel::LargeN
        );
    }

    /// Auto picks dense exact for inputs only the dense system can run, the size rule
    /// otherwise; an explicit large-n on such an input is an error naming `method`.
    #[test]
    fn cycle_method_resolution() {
        let gb = Some(8u64 << 30);
        let big = CycleInput {
            n: DENSE_MAX_N + 1,
            ..Default::default()
        };
        let r = resolve_cycle_method(CycleMethod::Auto, &big, gb).unwrap();
        assert_eq!(r.method, CycleMethod::LargeN);
        let traced = CycleInput { trace: true, ..big };
        let r = resolve_cycle_method(CycleMethod::Auto, &traced, gb).unwrap();
        assert_eq!(r.method, CycleMethod::Exact);
        assert!(r.reason.unwrap().contains("trace"));
        let e = resolve_cycle_method(CycleMethod::LargeN, &traced, gb).unwrap_err();
        assert!(e.to_string().contains("method"), "{e}");
        // The higher-order model follows the same rule in friction nodes.
        let modes = CycleInput {
            higher_order: true,
            ..big
        };
        let r = resolve_cycle_method(CycleMethod::Auto, &modes, gb).unwrap();
        assert_eq!(r.method, CycleMethod::LargeN);
        assert!(r.reason.unwrap().contains("friction nodes"));
        assert!(resolve_cycle_method(CycleMethod::LargeN, &modes, gb).is_ok());
        let few_nodes = CycleInput {
            n: DENSE_MAX_N,
            ..modes
        };
        let r = resolve_cycle_method(CycleMethod::Auto, &few_nodes, gb).unwrap();
        assert_eq!(r.method, CycleMethod::Exact);
        let small = CycleInput {
            n: 10,
            ..Default::default()
        };
        assert_eq!(
            resolve_cycle_method(CycleMethod::Auto, &small, None)
                .unwrap()
                .method,
            CycleMethod::Exact
        );
        assert_eq!("large-n".parse::<CycleMethod>().unwrap(), CycleMethod::LargeN);
        assert!("fast".parse::<CycleMethod>().is_err());
    }
}

/// Which method-specific options a cycle run was given (`steps`, `eps`, `seed`) and
/// whether its initial slips are random (`init = random`, the one that `seed` seeds).
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct GivenCycleOptions {
    /// `steps` (incremental / large-N steps per segment) was given.
    pub steps: bool,
    /// `eps` (the sparse operator's accuracy) was given.
    pub eps: bool,
    /// `seed` was given.
    pub seed: bool,
    /// The initial slips are random (`init = random`).
    pub init_random: bool,
}

/// Refuse options that do not apply to the method that will run: `steps` and `eps` with
/// the exact solver, `eps` with the incremental one, `seed` without random initial slips.
/// `reason` is why `auto` chose `method` (`None` when it was requested). The error names
/// both fields (`steps`/`eps`/`seed` against `method`/`init`).
pub fn check_cycle_options(
    method: CycleMethod,
    reason: Option<&str>,
    given: GivenCycleOptions,
) -> Result<(), InputError> {
    let conflict = |name: &str, other: &str, reason: String| InputError::Conflict {
        name: name.into(),
        other: other.into(),
        reason,
    };
    let how = match reason {
        Some(r) => format!("auto chose exact: {r}"),
        None => "exact".to_string(),
    };
    if method == CycleMethod::Exact {
        if given.steps {
            return Err(conflict(
                "steps",
                "method",
                format!("the exact solver ({how}) has no steps; use incremental or large-n"),
            ));
        }
        if given.eps {
            return Err(conflict(
                "eps",
                "method",
                format!("eps sets the sparse operator of large-n, not the exact solver ({how})"),
            ));
        }
    }
    if method == CycleMethod::Incremental && given.eps {
        return Err(conflict(
            "eps",
            "method",
            "eps sets the sparse operator of large-n, not the incremental solver".into(),
        ));
    }
    if given.seed && !given.init_random {
        return Err(conflict(
            "seed",
            "init",
            "the seed seeds random initial slips (init random) only".into(),
        ));
    }
    Ok(())
}
