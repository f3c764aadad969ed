"""Invalid input raises CrackdampError (a ValueError) with the CLI's message, the option
spelled as the keyword (`--max-cycles` → `max_cycles`); a result the solver cannot
guarantee is returned with its status, not raised."""

import re

import numpy as np
import pytest

import crackdamp as cd
from conftest import CLI_LOAD, LOAD


def as_keywords(message):
    """The CLI's message with each `--option` written as the keyword `option`."""
    msg = message.strip().removeprefix("error: ")
    msg = msg.replace("--lambda", "lambda_")
    return re.sub(r"--([a-z0-9-]+)", lambda m: m.group(1).replace("-", "_"), msg)


CASES = [
    (["--max-cycles", 0], dict(max_cycles=0)),
    (["--tol", 0.5], dict(tol=0.5)),
    (["--nu", 0.7], dict(nu=0.7)),
    (["--mu", -2], dict(mu=-2.0)),
    (["--p0", 0], dict(p0=0.0)),
    (["--method", "exact", "--steps", 10], dict(method="exact", steps=10)),
    (["--seed", 3], dict(seed=3)),
]


@pytest.mark.parametrize("args,kwargs", CASES)
def test_cycle_errors_match_cli(worked_csv, cli, args, kwargs):
    kw = dict(LOAD, lambda_=1.5)
    kw.update(kwargs)
    full = ["--lambda", 1.5, *args] if "--lambda" not in args else args
    p = cli("cycle", worked_csv, *CLI_LOAD, *full)
    assert p.returncode == 2, p.stderr
    with pytest.raises(cd.CrackdampError) as e:
        cd.cycle(worked_csv, **kw)
    assert str(e.value) == as_keywords(p.stderr)
    assert isinstance(e.value, ValueError)


def test_lambda_error_names_the_keyword():
    # The CLI words its own check ("must be ≥ 0"); the binding reports the library's
    # check_lambda, which also says why NaN and ∞ are refused.
    with pytest.raises(cd.CrackdampError, match=r"^invalid lambda_: must be finite and ≥ 0, got -1$"):
        cd.cycle(cd.generate(n=3, mean_a=0.05), lambda_=-1.0, **LOAD)


def test_friction_error_matches_cli(worked_csv, cli):
    p = cli("uncoupled", worked_csv, "--friction", -1, "--s0", "-1,0,-1", "--s1", "0,1,0", "--lambda", 1)
    assert p.returncode == 2
    with pytest.raises(cd.CrackdampError) as e:
        cd.uncoupled(worked_csv, friction=-1.0, s0=(-1, 0, -1), s1=(0, 1, 0), lambda_=1.0)
    assert str(e.value) == as_keywords(p.stderr)


def test_file_errors_name_file_line_field(tmp_path, cli):
    bad = tmp_path / "bad.csv"
    bad.write_text("x,y,a,phi\n0,0,0.1,0\n0.5,0,abc,0\n")
    p = cli("info", bad)
    with pytest.raises(cd.CrackdampError) as e:
        cd.CrackSet.from_csv(bad)
    assert "line 3" in str(e.value) and "`a`" in str(e.value)
    assert str(e.value) == as_keywords(p.stderr)
    with pytest.raises(cd.CrackdampError, match="No such file|not found|cannot"):
        cd.CrackSet.from_csv(tmp_path / "missing.csv")


def test_intersecting_cracks_refused():
    with pytest.raises(cd.CrackdampError, match="intersect"):
        cd.CrackSet([0.0, 0.05], [0.0, 0.0], [0.1, 0.1], [0.0, 1.5])


def test_argument_errors():
    c = cd.generate(n=5, mean_a=0.05)
    with pytest.raises(cd.CrackdampError, match="plane"):
        cd.Material(plane="membrane")
    with pytest.raises(cd.CrackdampError, match="s0"):
        cd.cycle(c, friction=0.6, s0=(1, 2), s1=(0, 1, 0))
    with pytest.raises(cd.CrackdampError, match="s1"):
        cd.cycle(c, friction=0.6, s0=(-1, 0, -1), s1=(0, float("nan"), 0))
    with pytest.raises(cd.CrackdampError, match="friction is required"):
        cd.cycle(c, s0=(-1, 0, -1), s1=(0, 1, 0))
    with pytest.raises(cd.CrackdampError, match="method"):
        cd.cycle(c, method="fast", **LOAD)
    with pytest.raises(cd.CrackdampError, match="mu cannot be used with material"):
        cd.cycle(c, material=cd.Material(), mu=2.0, **LOAD)
    with pytest.raises(cd.CrackdampError, match="size_cv"):
        cd.generate(n=5, mean_a=0.05, size_cv=0.2)
    with pytest.raises(cd.CrackdampError, match="n"):
        cd.generate(n=0, mean_a=0.05)
    with pytest.raises(cd.CrackdampError, match="length of x"):
        cd.CrackSet([0.0, 1.0], [0.0], [0.1, 0.1], [0.0, 0.0])
    with pytest.raises(cd.CrackdampError, match="stiffness"):
        cd.System(np.eye(3), 0.5, np.zeros(3), np.zeros(3))
    with pytest.raises(cd.CrackdampError, match="system"):
        sys = cd.System.from_cracks(c, **LOAD)
        cd.cycle(system=sys, friction=0.6)


def test_not_guaranteed_is_a_status(worked_csv, cli_json):
    # One cycle from random slips at λ = 0.7 does not reach the steady state: the CLI
    # exits 3 with the same JSON, and Python returns the result with its status.
    j = cli_json("cycle", worked_csv, *CLI_LOAD, "--lambda", 0.7, "--init", "random", "--max-cycles", 1)
    r = cd.cycle(worked_csv, lambda_=0.7, init="random", max_cycles=1, **LOAD)
    assert r.status == j["status"] == "max_cycles"
    assert not r.converged and not r.guaranteed
    assert r.W == j["W"]
