"""NumPy round trips: arrays in, the same arrays out, and results that agree with the
independent definitions they stand for."""

import numpy as np
import pytest

import crackdamp as cd
from conftest import LOAD


def test_crackset_round_trip(tmp_path):
    arr = np.array([[0.0, 0.0, 0.1, 0.4], [0.3, 0.05, 0.1, 1.1], [0.1, 0.4, 0.05, -0.3]])
    c = cd.CrackSet(arr[:, 0], arr[:, 1], arr[:, 2], arr[:, 3])
    out = c.to_numpy()
    assert out.dtype == np.float64 and out.shape == (3, 4)
    assert np.array_equal(out, arr)
    assert np.array_equal(cd.CrackSet.from_numpy(arr).to_numpy(), arr)
    # Lists and other dtypes are accepted and converted.
    assert np.array_equal(cd.CrackSet(*[list(col) for col in arr.T]).to_numpy(), arr)
    assert np.array_equal(cd.CrackSet(*arr.T.astype(np.float32)).to_numpy(), arr.astype(np.float32))
    path = tmp_path / "c.csv"
    c.to_csv(path)
    assert np.array_equal(cd.CrackSet.from_csv(path).to_numpy(), arr)


def test_stiffness_symmetric_part():
    c = cd.generate(n=8, mean_a=0.08, seed=4)
    raw, sym = cd.stiffness(c)
    assert raw.shape == sym.shape == (16, 16)
    # Ks = (K + K^T)/2 entry by entry: halving is exact in binary, so this is exact too.
    assert np.array_equal(sym, (raw + raw.T) / 2)
    # Every diagonal entry is the self stiffness k (Eq. 34).
    k = cd.Material().k
    assert np.allclose(np.diag(raw), k, rtol=1e-14, atol=0)


def test_system_round_trip_and_cycle():
    c = cd.generate(n=10, mean_a=0.1)
    s = cd.System.from_cracks(c, **LOAD)
    _, sym = cd.stiffness(c)
    assert np.array_equal(s.stiffness, sym)
    bare = cd.System(s.stiffness, 0.6, s.mean_load, s.amplitude)
    assert np.array_equal(bare.stiffness, s.stiffness)
    assert np.array_equal(bare.friction, np.full(10, 0.6))
    assert np.array_equal(bare.mean_load, s.mean_load)
    assert np.array_equal(bare.amplitude, s.amplitude)
    r = cd.cycle(system=bare, lambda_=1.5)
    assert r.W == cd.cycle(c, lambda_=1.5, **LOAD).W


def test_trace_shapes_and_hysteresis():
    c = cd.generate(n=10, mean_a=0.1)
    r = cd.cycle(c, lambda_=1.5, trace=True, **LOAD)
    t = r.trace
    e = len(t["g"])
    assert e > 0
    for key in ("v", "w", "Q", "P", "state"):
        assert t[key].shape == (e, 10), key
    assert t["state"].dtype.kind == "U"
    # The accumulated dissipation never decreases (W = -∮ Q dv ≥ 0 piece by piece).
    assert np.all(np.diff(t["dissipation"]) >= -1e-12 * t["dissipation"][-1])
    # It sums the initial leg and every cycle.
    total = r.W_initial + r.W_per_cycle.sum()
    assert t["dissipation"][-1] == pytest.approx(total, rel=1e-12)
    assert cd.cycle(c, lambda_=1.5, **LOAD).trace is None


def test_given_initial_slips():
    c = cd.generate(n=10, mean_a=0.1)
    r0 = cd.cycle(c, lambda_=1.5, **LOAD)
    rz = cd.cycle(c, lambda_=1.5, init=np.zeros(10), **LOAD)
    assert r0.W == rz.W
    with pytest.raises(cd.CrackdampError, match="v0|init"):
        cd.cycle(c, lambda_=1.5, init=np.zeros(3), **LOAD)


def test_per_crack_sums_to_w():
    c = cd.generate(n=10, mean_a=0.1)
    r = cd.cycle(c, lambda_=1.5, **LOAD)
    # W_j sum to W up to the rounding of a sum of 10 positive terms.
    assert r.per_crack["W"].sum() == pytest.approx(r.W, rel=1e-13)
    d = r.to_dict()
    assert d["W"] == r.W and np.array_equal(d["per_crack"]["W"], r.per_crack["W"])


def test_w_tol_is_the_zero_threshold():
    c = cd.generate(n=10, mean_a=0.1)
    r = cd.cycle(c, lambda_=1.5, **LOAD)
    # A dissipating cycle lies far above the threshold; a tiny load shakes down below it.
    assert r.w_tol > 0 and r.W > 1e6 * r.w_tol and not r.shakes_down
    small = cd.cycle(c, lambda_=0.01, **LOAD)
    assert small.shakes_down and abs(small.W) <= small.w_tol
