"""The CLI's worked example reproduced through Python, to the last bit.

Both sides run the same library code on the same input, so every number must be equal
exactly (``==`` on floats, ``np.array_equal`` on arrays): the CLI prints shortest
round-trip decimals (serde_json ``float_roundtrip``) and Python's ``json`` parses them
correctly rounded, so any difference is a real one, not a formatting one.
"""

import numpy as np

import crackdamp as cd
from conftest import CLI_LOAD, LOAD


def test_generate_equals_cli_file(worked_csv):
    ours = cd.generate(n=10, mean_a=0.1)
    theirs = cd.CrackSet.from_csv(worked_csv)
    assert np.array_equal(ours.to_numpy(), theirs.to_numpy())
    assert ours.interaction_coefficient() == theirs.interaction_coefficient()


def test_info_values(worked_csv):
    c = cd.CrackSet.from_csv(worked_csv)
    # The README's `crackdamp info` output.
    assert len(c) == 10
    assert c.mean_a == 0.09478576034811274
    assert c.interaction_coefficient() == 0.4965366401260072


def test_cycle_equals_cli_json(worked_csv, cli_json):
    j = cli_json("cycle", worked_csv, *CLI_LOAD, "--lambda", 1.5)
    r = cd.cycle(cd.generate(n=10, mean_a=0.1), lambda_=1.5, **LOAD)
    assert r.status == j["status"] == "converged"
    assert r.W == j["W"]
    assert r.W_star == j["W_star"]
    assert r.beta == j["beta"]
    assert (r.cycles, r.events, r.unverified_events) == (j["cycles"], j["events"], j["unverified_events"])
    assert r.W_initial == j["W_initial"]
    assert r.active_margin == j["active_margin"]
    assert np.array_equal(r.W_per_cycle, j["W_per_cycle"])
    for key in ("v", "w"):
        assert np.array_equal(r.state_at_g1[key], j["state_at_g1"][key])
    for key in ("W", "slip_variation", "max_opening", "active"):
        assert np.array_equal(r.per_crack[key], j["per_crack"][key])
    assert r.method == j["method"]
    # The reason quotes the memory available at the moment of each run: compare the rule.
    assert r.method_reason.split(" MB of ")[0] == j["method_reason"].split(" MB of ")[0]
    assert r.protocol == j["protocol"]
    # The README's printed figures.
    assert f"{r.W:.9e}" == "2.993051886e-01"
    assert f"{r.W_star:.9e}" == "1.110469908e+01"
    assert r.events == 37


def test_cycle_from_csv_path_and_options(worked_csv, cli_json):
    args = ["--lambda", 0.9, "--max-cycles", 50, "--tol", 1e-10, "--mu", 3.0, "--nu", 0.3, "--plane", "stress"]
    j = cli_json("cycle", worked_csv, *CLI_LOAD, "--p0", 2.0, *args)
    r = cd.cycle(
        str(worked_csv), lambda_=0.9, max_cycles=50, tol=1e-10, mu=3.0, nu=0.3, plane="stress", p0=2.0, **LOAD
    )
    assert (r.status, r.W, r.W_star, r.beta, r.events) == (j["status"], j["W"], j["W_star"], j["beta"], j["events"])


def test_incremental_and_uncoupled_coupling(worked_csv, cli_json):
    j = cli_json("cycle", worked_csv, *CLI_LOAD, "--lambda", 1.5, "--method", "incremental", "--steps", 50)
    r = cd.cycle(worked_csv, lambda_=1.5, method="incremental", steps=50, **LOAD)
    assert (r.W, r.method, r.events) == (j["W"], j["method"], j["events"])
    j = cli_json("cycle", worked_csv, *CLI_LOAD, "--lambda", 1.5, "--coupling", "none")
    r = cd.cycle(worked_csv, lambda_=1.5, coupling="none", **LOAD)
    assert (r.W, r.method_reason) == (j["W"], j["method_reason"])  # no memory figure here


def test_large_n_method_equals_cli(worked_csv, cli_json):
    j = cli_json("cycle", worked_csv, *CLI_LOAD, "--lambda", 1.5, "--method", "large-n")
    r = cd.cycle(worked_csv, lambda_=1.5, method="large-n", **LOAD)
    assert (r.status, r.W, r.beta, r.method) == (j["status"], j["W"], j["beta"], j["method"])
    assert np.array_equal(r.per_crack["W"], j["per_crack"]["W"])


def test_stress_path_equals_cli(worked_csv, cli_json, tmp_path):
    verts = np.array([[-1.0, 1.0, -1.0], [0.0, 0.0, -2.0], [-1.0, -1.0, -1.0], [-2.0, 0.0, 0.0]])
    csv = tmp_path / "path.csv"
    csv.write_text("sxx,sxy,syy\n" + "\n".join(",".join(repr(float(x)) for x in row) for row in verts) + "\n")
    j = cli_json("cycle", worked_csv, "--friction", 0.6, "--path", csv, "--lambda", 0.8)
    for path in (verts, str(csv)):
        r = cd.cycle(worked_csv, friction=0.6, path=path, lambda_=0.8)
        assert (r.status, r.W, r.beta, r.events) == (j["status"], j["W"], j["beta"], j["events"])


def test_uncoupled_equals_cli(worked_csv, cli_json):
    j = cli_json("uncoupled", worked_csv, *CLI_LOAD, "--lambda", 1.5)
    u = cd.uncoupled(worked_csv, lambda_=1.5, **LOAD)
    assert u.W == j["W"] == 0.32346362834560244
    assert u.W_star == j["W_star"]
    assert u.lambda_uncoupled == j["lambda_uncoupled"]
    assert u.lambda_zero_dissipation == j["lambda_zero_dissipation"]
    assert np.array_equal(u.per_crack, j["per_crack"])
    assert list(u.branches) == j["branches"]


def test_shakedown_equals_cli(worked_csv, cli_json):
    j = cli_json("shakedown", worked_csv, *CLI_LOAD)
    s = cd.shakedown(worked_csv, **LOAD)
    for key in ("lambda1", "lambda2", "lambda_uncoupled", "status", "lambda1_node", "method"):
        assert s[key] == j[key], key
    assert np.array_equal(s.safe_slip_at_lambda2, j["safe_slip_at_lambda2"])


def test_stiffness_equals_cli(worked_csv, cli_json):
    j = cli_json("stiffness", worked_csv)
    raw, sym = cd.stiffness(cd.CrackSet.from_csv(worked_csv))
    assert np.array_equal(raw, np.array(j["raw"]))
    assert np.array_equal(sym, np.array(j["symmetric"]))


def test_elastic_equals_cli(worked_csv, cli_json):
    j = cli_json("elastic", worked_csv, "--stress", "0,1,-0.5", "--area", 1.0)
    e = cd.elastic(worked_csv, (0.0, 1.0, -0.5), area=1.0)
    for key in ("v", "w", "shear_traction", "normal_traction"):
        assert np.array_equal(e[key], j[key])
    assert np.array_equal(e.compliance, np.array(j["compliance"]))


def test_bare_system_equals_cli(worked_csv, cli_json, tmp_path):
    sys = cd.System.from_cracks(worked_csv, **LOAD)
    path = tmp_path / "system.json"
    sys.to_json(path)
    j = cli_json("cycle", "--system", path, "--lambda", 1.5)
    r = cd.cycle(system=sys, lambda_=1.5)
    assert (r.status, r.W, r.W_star, r.events) == (j["status"], j["W"], j["W_star"], j["events"])
    assert r.W_star is None
    # The same system through the crack set: the same evolution, so the same W.
    assert r.W == cd.cycle(worked_csv, lambda_=1.5, **LOAD).W
    js = cli_json("shakedown", "--system", path)
    s = cd.shakedown(system=sys)
    assert (s.lambda1, s.lambda2, s.status) == (js["lambda1"], js["lambda2"], js["status"])


def test_shakedown_verify_equals_cli(worked_csv, cli_json):
    j = cli_json("shakedown", worked_csv, *CLI_LOAD, "--verify", 4, "--seed", 9)
    s = cd.shakedown(worked_csv, verify=4, seed=9, **LOAD)
    assert len(s.verify) == len(j["verify"]) > 0
    for ours, theirs in zip(s.verify, j["verify"]):
        assert ours["lambda"] == theirs["lambda"]
        assert ours["fraction_cyclic"] == theirs["fraction_cyclic"]
        assert ours["converged"] == theirs["converged"]
