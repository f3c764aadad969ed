"""The type stubs match the compiled module: every function's parameters, their kinds
and defaults, as the runtime reports them (PyO3's text signatures)."""

import ast
import inspect
from pathlib import Path

import pytest

import crackdamp as cd

STUB = Path(__file__).resolve().parents[1] / "crackdamp" / "__init__.pyi"
FUNCTIONS = ["generate", "stiffness", "elastic", "uncoupled", "cycle", "shakedown", "study"]


def stub_params(name):
    tree = ast.parse(STUB.read_text())
    fn = next(n for n in tree.body if isinstance(n, ast.FunctionDef) and n.name == name)
    a = fn.args
    out = []
    pos = a.posonlyargs + a.args
    defaults = [None] * (len(pos) - len(a.defaults)) + a.defaults
    for p, d in zip(pos, defaults):
        out.append((p.arg, "POSITIONAL_OR_KEYWORD", None if d is None else ast.literal_eval(d)))
    for p, d in zip(a.kwonlyargs, a.kw_defaults):
        out.append((p.arg, "KEYWORD_ONLY", None if d is None else ast.literal_eval(d)))
    return out


def runtime_params(name):
    sig = inspect.signature(getattr(cd, name))
    return [
        (p.name, p.kind.name, None if p.default is inspect.Parameter.empty else p.default)
        for p in sig.parameters.values()
    ]


@pytest.mark.parametrize("name", FUNCTIONS)
def test_stub_matches_runtime(name):
    stub, runtime = stub_params(name), runtime_params(name)
    assert [p[:2] for p in stub] == [p[:2] for p in runtime]
    for s, r in zip(stub, runtime):
        # PyO3 shows a default that is not a plain literal (the tuple of `box`) as `...`.
        if r[2] is not Ellipsis:
            assert s == r


def test_everything_documented():
    for name in FUNCTIONS + ["CrackSet", "Material", "LoadCase", "System", "CycleResult", "Result"]:
        assert getattr(cd, name).__doc__, name
