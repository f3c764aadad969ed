//! The shakedown bounds against simulation (Section 4.2): from the LP's safe slip just
//! below λ2 the system never slips; above λ2 every start slips cyclically; below λ1
//! every random admissible start shakes down; between λ1 and λ2 the outcome depends on
//! the start. "Shakes down" = W of the steady cycle below `W_ZERO_REL` (force scale)²/k.

mod common;

use crackdamp::ensemble::{initial_slips, run_ensemble, summarise};
use crackdamp::material::Material;
use crackdamp::samples::{rejection_set, standard_load};
use crackdamp::shakedown::{ShakedownOptions, shakedown_bounds};
use crackdamp::solver::NoTrace;
use crackdamp::solver::cycle::{CycleOptions, LoadProgram, run_cycles};
use crackdamp::system::{Coupling, FrictionSystem};

#[test]
fn bounds_agree_with_simulation() {
    let mut some_between = 0;
    for seed in [3u64, 5, 8] {
        let set = rejection_set(10, 0.1, seed);
        let sys =
            FrictionSystem::from_load_case(&set, &Material::default(), &standard_load(), Coupling::Full)
                .unwrap();
        let b = shakedown_bounds(&sys, &ShakedownOptions::default());
        let (l1, l2) = (b.lambda1.unwrap(), b.lambda2.unwrap());
        assert!(l1 <= l2 * (1.0 + 1e-9), "seed {seed}: λ1 {l1} > λ2 {l2}");
        let opts = CycleOptions::default();
        // The LP's safe slip at λ2 is safe for every λ ≤ λ2 (the constraints at 0.99 λ2
        // are convex combinations of those at ±λ2): nothing ever slips.
        let safe = &b.safe_slip_at_lambda2;
        let r = run_cycles(
            &sys,
            &LoadProgram::proportional(&sys, 0.99 * l2),
            Some(safe),
            &opts,
            &mut NoTrace,
        );
        assert!(!r.initial_ramp_used && r.shakes_down, "seed {seed}: {:?}", r.w);
        let starts = initial_slips(&sys, 24, seed).unwrap();
        let below = summarise(0.98 * l1, &run_ensemble(&sys, 0.98 * l1, &starts, &opts));
        assert_eq!(below.converged, 24);
        assert_eq!(
            below.fraction_cyclic, 0.0,
            "seed {seed}: some start slips below λ1: {below:?}"
        );
        let above = summarise(1.01 * l2, &run_ensemble(&sys, 1.01 * l2, &starts, &opts));
        assert_eq!(above.converged, 24);
        assert_eq!(
            above.fraction_cyclic, 1.0,
            "seed {seed}: some start shakes down above λ2: {above:?}"
        );
        if l2 > 1.02 * l1 {
            let mid = 0.5 * (l1 + l2);
            let m = summarise(mid, &run_ensemble(&sys, mid, &starts, &opts));
            if m.fraction_cyclic > 0.0 && m.fraction_cyclic < 1.0 {
                some_between += 1;
            }
        }
    }
    // Initial-condition dependence between the bounds shows up on at least one set.
    assert!(some_between >= 1);
}
