"""The crack-model keywords (`model`, `modes`, `mode_tol`, `compare_models`, and `faces` of
`elastic`) against the CLI's `--model`, `--modes`, `--mode-tol`, `--compare-models`,
`--faces`: every field of the CLI's `--json` object, bit for bit.

Both sides call the same library functions (the crack-level report `CrackLevelCycle`, the
comparison `ModelComparison`, the elastic report `ElasticReport`) on the same input, so
every number must be equal exactly (`==` on floats): the CLI prints shortest round-trip
decimals and Python's `json` parses them correctly rounded.
"""

import inspect
import json

import numpy as np
import pytest

import crackdamp as cd
from conftest import CLI_LOAD, LOAD
from test_errors import as_keywords

# Keys whose value depends on the machine (the available memory quoted by `method auto`,
# the solver timings of the shakedown bounds).
# Machine-dependent values: timings and memory, and the λ1 search's work counters (the
# parallel search's pruning bound tightens as threads finish nodes, so how many node LPs
# are solved or pruned depends on thread timing; λ1, its node and slip do not).
MACHINE = {"method_reason", "stats", "pruned_a_priori", "pruned_dual", "lps_solved", "infeasible"}


def assert_same(ours, theirs, where="result"):
    """`ours` (Python objects, NumPy arrays) equals the parsed JSON `theirs` exactly."""
    if isinstance(theirs, dict):
        assert isinstance(ours, dict), where
        assert set(ours) == set(theirs), (where, set(ours) ^ set(theirs))
        for k in theirs:
            if k not in MACHINE:
                assert_same(ours[k], theirs[k], f"{where}.{k}")
    elif isinstance(theirs, list) and any(isinstance(x, (dict, list)) for x in theirs):
        assert len(ours) == len(theirs), where
        for i, (a, b) in enumerate(zip(ours, theirs)):
            assert_same(a, b, f"{where}[{i}]")
    elif isinstance(theirs, list):
        a = np.asarray(ours)
        assert a.shape == (len(theirs),), where
        assert np.array_equal(a, np.asarray(theirs)), where
    else:
        assert (ours is None) == (theirs is None) and ours == theirs, (where, ours, theirs)


def cycle_dict(r):
    """The result as the CLI's JSON object (`to_dict` holds the same keys)."""
    return r.to_dict()


def test_galerkin_cycle_equals_cli(worked_csv, cli_json):
    j = cli_json("cycle", worked_csv, *CLI_LOAD, "--lambda", 1.5, "--model", "galerkin", "--modes", 2)
    r = cd.cycle(worked_csv, lambda_=1.5, model="galerkin", modes=2, **LOAD)
    assert_same(cycle_dict(r), j)
    assert r.model == "galerkin" and list(r.modes) == [2] * 10 and r.nodes == 20
    assert r.guaranteed and r.steady_cycle_replayed
    assert len(r.per_crack["W"]) == 10 and len(r.per_node["W"]) == 20


def test_galerkin_cycle_auto_modes_and_path(worked_csv, cli_json, tmp_path):
    # The default modes="auto" and mode_tol, and a stress path on the node system.
    j = cli_json("cycle", worked_csv, *CLI_LOAD, "--lambda", 1.2, "--model", "galerkin", "--mode-tol", 1e-3)
    r = cd.cycle(worked_csv, lambda_=1.2, model="galerkin", mode_tol=1e-3, **LOAD)
    assert_same(cycle_dict(r), j)
    verts = np.array([[-1.0, 1.0, -1.0], [0.0, 0.0, -2.0], [-1.0, -1.0, -1.0], [-2.0, 0.0, 0.0]])
    csv = tmp_path / "path.csv"
    csv.write_text("sxx,sxy,syy\n" + "\n".join(",".join(repr(float(x)) for x in row) for row in verts) + "\n")
    j = cli_json("cycle", worked_csv, "--friction", 0.6, "--path", csv, "--lambda", 0.8, "--model", "galerkin", "--modes", 2)
    r = cd.cycle(worked_csv, friction=0.6, path=verts, lambda_=0.8, model="galerkin", modes=2)
    assert_same(cycle_dict(r), j)


def test_compare_models_cycle_equals_cli(worked_csv, cli_json):
    j = cli_json("cycle", worked_csv, *CLI_LOAD, "--lambda", 1.5, "--compare-models", "--modes", 2)
    r = cd.cycle(worked_csv, lambda_=1.5, compare_models=True, modes=2, **LOAD)
    assert_same(cycle_dict(r), j)
    assert r.model == "first-order" and r.W == r.compare_models["first_order"]["W"]
    # Galerkin as the result, first-order as the compared model.
    j = cli_json("cycle", worked_csv, *CLI_LOAD, "--lambda", 1.5, "--model", "galerkin", "--modes", 2, "--compare-models")
    r = cd.cycle(worked_csv, lambda_=1.5, model="galerkin", modes=2, compare_models=True, **LOAD)
    assert_same(cycle_dict(r), j)
    c = r.compare_models
    assert c["relative_difference"]["W"] == (c["first_order"]["W"] - c["galerkin"]["W"]) / abs(c["galerkin"]["W"])


def test_compared_run_not_guaranteed(worked_csv, cli):
    # One cycle from zero slips does not reach the steady state on either model: the CLI
    # exits 3 and notes it; Python returns the result with the note, not guaranteed.
    args = [*CLI_LOAD, "--lambda", 0.7, "--compare-models", "--modes", 2, "--max-cycles", 1, "--json"]
    p = cli("cycle", worked_csv, *args)
    assert p.returncode == 3
    j = json.loads(p.stdout)
    r = cd.cycle(worked_csv, lambda_=0.7, compare_models=True, modes=2, max_cycles=1, **LOAD)
    assert_same(cycle_dict(r), j)
    assert r.compare_models["note"] == j["compare_models"]["note"]
    assert not r.guaranteed


def test_compare_models_shakedown_equals_cli(worked_csv, cli_json):
    for extra, kwargs in [
        ([], {}),
        (["--model", "galerkin"], dict(model="galerkin")),
    ]:
        j = cli_json("shakedown", worked_csv, *CLI_LOAD, "--compare-models", "--modes", 2, *extra)
        s = cd.shakedown(worked_csv, compare_models=True, modes=2, **kwargs, **LOAD)
        assert_same(s.to_dict(), j)
    j = cli_json("shakedown", worked_csv, *CLI_LOAD, "--model", "galerkin", "--modes", 2, "--verify", 2)
    s = cd.shakedown(worked_csv, model="galerkin", modes=2, verify=2, **LOAD)
    assert_same(s.to_dict(), j)
    assert s.nodes == 20 and len(s.node_crack) == 20


@pytest.mark.parametrize(
    "args,kwargs",
    [
        (["--model", "galerkin", "--modes", 3], dict(model="galerkin", modes=3)),
        (["--model", "galerkin", "--modes", 3, "--faces", "closed", "--area", 1], dict(model="galerkin", modes=3, faces="closed", area=1.0)),
        (["--faces", "closed", "--area", 1], dict(faces="closed", area=1.0)),
        (["--area", 1, "--compare-models", "--modes", 3], dict(area=1.0, compare_models=True, modes=3)),
        (["--model", "galerkin", "--faces", "closed", "--compare-models"], dict(model="galerkin", faces="closed", compare_models=True)),
        (["--matrix", "raw"], dict(matrix="raw")),
    ],
)
def test_elastic_equals_cli(worked_csv, cli_json, args, kwargs):
    j = cli_json("elastic", worked_csv, "--stress", "0,1,-0.5", *args)
    e = cd.elastic(worked_csv, (0.0, 1.0, -0.5), **kwargs)
    d = e.to_dict()
    if "compliance" in d:
        assert d["compliance"].shape == (3, 3)
        d["compliance"] = [list(row) for row in d["compliance"]]
    assert_same(d, j)


def test_elastic_sif_of_isolated_crack():
    # An isolated crack under σ normal and τ shear: K_I = σ√(πa), K_II = τ√(πa) at both tips
    # (relative 1e-12: a sum of a few products of round-off size).
    a = 0.2
    c = cd.CrackSet([0.0], [0.0], [a], [0.0])
    e = cd.elastic(c, (0.0, 0.3, 1.0), model="galerkin", modes=4)
    k = np.sqrt(np.pi * a)
    for tip in ("plus", "minus"):
        assert abs(e.sif[0][f"KI_{tip}"] - 1.0 * k) <= 1e-12 * k
        assert abs(e.sif[0][f"KII_{tip}"] - 0.3 * k) <= 1e-12 * k


def test_uncoupled_and_stiffness_equal_cli(worked_csv, cli_json, tmp_path):
    j = cli_json("uncoupled", worked_csv, *CLI_LOAD, "--lambda", 1.5, "--model", "galerkin")
    u = cd.uncoupled(worked_csv, lambda_=1.5, model="galerkin", **LOAD)
    assert u.model == "galerkin" and list(u.modes) == j["modes"]
    assert u.W == j["W"]
    small = tmp_path / "c3.csv"
    cd.generate(n=3, mean_a=0.12, seed=5).to_csv(small)
    j = cli_json("stiffness", small, "--model", "galerkin", "--modes", 2)
    k_mode, k_node = cd.stiffness(small, model="galerkin", modes=2)
    assert np.array_equal(k_mode, np.array(j["mode_stiffness"]))
    assert np.array_equal(k_node, np.array(j["node_stiffness"]))


@pytest.mark.parametrize(
    "args,kwargs",
    [
        (["--modes", 0], dict(modes=0)),
        (["--modes", 300], dict(modes=300)),
        (["--modes", "x"], dict(modes="x")),
        (["--modes", "-1"], dict(modes=-1)),
        (["--modes", "2.5"], dict(modes=2.5)),
        (["--mode-tol", 2], dict(mode_tol=2.0)),
        (["--mode-tol", 0], dict(mode_tol=0.0)),
    ],
)
def test_bad_modes_match_cli(worked_csv, cli, args, kwargs):
    p = cli("cycle", worked_csv, *CLI_LOAD, "--lambda", 1.5, "--model", "galerkin", *args)
    assert p.returncode == 2, p.stderr
    with pytest.raises(cd.CrackdampError) as e:
        cd.cycle(worked_csv, lambda_=1.5, model="galerkin", **kwargs, **LOAD)
    assert str(e.value) == as_keywords(p.stderr)
    # The same settings are checked with the first-order model too (they set the compared model).
    with pytest.raises(cd.CrackdampError):
        cd.elastic(worked_csv, (0, 1, 0), **kwargs)


def test_model_option_errors(worked_csv, cli):
    for cmd, kwargs, fn in [
        (["stiffness", worked_csv], {}, lambda **k: cd.stiffness(worked_csv, **k)),
        (["uncoupled", worked_csv, *CLI_LOAD, "--lambda", 1], {}, lambda **k: cd.uncoupled(worked_csv, lambda_=1.0, **LOAD, **k)),
    ]:
        p = cli(*cmd, "--compare-models")
        assert p.returncode == 2
        with pytest.raises(cd.CrackdampError) as e:
            fn(compare_models=True)
        assert str(e.value) == as_keywords(p.stderr)
    with pytest.raises(cd.CrackdampError, match='^invalid model: expected "first-order" or "galerkin", got "kachanov"$'):
        cd.cycle(worked_csv, lambda_=1.0, model="kachanov", **LOAD)
    with pytest.raises(cd.CrackdampError, match='^invalid faces: expected "open" or "closed", got "shut"$'):
        cd.elastic(worked_csv, (0, 1, 0), faces="shut")
    sys = cd.System.from_cracks(worked_csv, **LOAD)
    p = cli("cycle", "--system", "x.json", "--lambda", 1, "--model", "galerkin")
    assert p.returncode == 2
    for fn in (cd.cycle, cd.shakedown):
        with pytest.raises(cd.CrackdampError) as e:
            fn(system=sys, model="galerkin")
        assert str(e.value) == as_keywords(p.stderr).replace("crack CSV", "crack set")
    # A model comparison runs both models dense: refused with the large-N method.
    p = cli("cycle", worked_csv, *CLI_LOAD, "--lambda", 1, "--modes", 2, "--compare-models", "--method", "large-n")
    assert p.returncode == 2 and "comparison" in p.stderr
    with pytest.raises(cd.CrackdampError) as e:
        cd.cycle(worked_csv, lambda_=1.0, modes=2, compare_models=True, method="large-n", **LOAD)
    assert str(e.value) == as_keywords(p.stderr)
    p = cli("shakedown", worked_csv, *CLI_LOAD, "--model", "galerkin", "--modes", 2, "--method", "large-n")
    with pytest.raises(cd.CrackdampError) as e:
        cd.shakedown(worked_csv, model="galerkin", modes=2, method="large-n", **LOAD)
    assert str(e.value) == as_keywords(p.stderr)


def test_mode_tol_default_is_the_library_default():
    for name in ("cycle", "elastic", "shakedown", "stiffness", "uncoupled"):
        assert inspect.signature(getattr(cd, name)).parameters["mode_tol"].default == cd.DEFAULT_MODE_TOL


def test_galerkin_large_n_equals_cli(cli_json, tmp_path):
    # Six cracks with 84 modes each: 504 friction nodes > 500, so `auto` runs the large-N
    # method on the node operator in both (one library call, GalerkinLargeCase::run).
    csv = tmp_path / "six.csv"
    csv.write_text(
        "x,y,a,phi\n0,0,0.1,0.3\n0.25,0.05,0.08,1.2\n0.1,0.3,0.12,2.0\n"
        "-0.3,0.1,0.09,0.7\n0.4,-0.3,0.1,2.6\n-0.1,-0.3,0.11,1.6\n"
    )
    j = cli_json("cycle", csv, *CLI_LOAD, "--lambda", 5, "--model", "galerkin", "--modes", 84)
    r = cd.cycle(csv, lambda_=5, model="galerkin", modes=84, **LOAD)
    assert j["method"].startswith("large-n") and r.method == j["method"]
    assert_same(cycle_dict(r), j)
    with pytest.raises(ValueError, match="eps"):
        cd.cycle(csv, lambda_=5, model="galerkin", modes=84, eps=0.1, **LOAD)
