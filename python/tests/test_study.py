"""`study` from a TOML file and from a dict: the same tables as `crackdamp study`."""

import json

import pytest

import crackdamp as cd

CONFIG = """
name = "tiny"
seed = 1

[[population]]
n = 6
mean_a = 0.05

[[load]]
s0 = [-1.0, 0.0, -1.0]
s1 = [0.0, 1.0, 0.0]

[sweep]
realisations = 1
friction = [0.6]
lambda_ranges = [{ from = 0.5, to = 1.5, count = 3 }]

[[initial]]
starts = 1

[output]
figures = ["w_lambda"]
"""


# CONFIG as a dict, as a notebook would build it.
AS_DICT = {
    "name": "tiny",
    "seed": 1,
    "population": [{"n": 6, "mean_a": 0.05}],
    "load": [{"s0": [-1.0, 0.0, -1.0], "s1": [0.0, 1.0, 0.0]}],
    "sweep": {"realisations": 1, "friction": [0.6], "lambda_ranges": [{"from": 0.5, "to": 1.5, "count": 3}]},
    "initial": [{"starts": 1}],
    "output": {"figures": ["w_lambda"]},
}


def test_study_equals_cli(tmp_path, cli):
    toml = tmp_path / "tiny.toml"
    toml.write_text(CONFIG)
    p = cli("study", toml, "--out", tmp_path / "cli", "--json")
    assert p.returncode == 0, p.stderr
    j = json.loads(p.stdout)
    r = cd.study(toml, out=tmp_path / "py")
    assert r.all_converged
    assert r.statuses == j["statuses"]
    assert r.highlights["systems"][0]["lambda1"] == j["highlights"]["systems"][0]["lambda1"]
    # The points table is the same file, byte for byte (timings live in provenance.json).
    assert (tmp_path / "py" / "points.csv").read_bytes() == (tmp_path / "cli" / "points.csv").read_bytes()
    d = cd.study(AS_DICT, out=tmp_path / "dict")
    assert (tmp_path / "dict" / "points.csv").read_bytes() == (tmp_path / "cli" / "points.csv").read_bytes()
    assert d.statuses == r.statuses


def test_study_errors(tmp_path):
    with pytest.raises(cd.CrackdampError, match="threads"):
        cd.study(AS_DICT, out=tmp_path / "x", threads=0)
    with pytest.raises(cd.CrackdampError):
        cd.study({"name": "x", "population": "not a list"}, out=tmp_path / "y")
