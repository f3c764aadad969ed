"""The example script draws hysteresis loops from a cycle trace; the loops' area is the
dissipation the solver reports."""

import runpy
from pathlib import Path

import numpy as np
import pytest

EXAMPLE = Path(__file__).resolve().parents[2] / "examples" / "python" / "hysteresis.py"


def test_example_draws_the_figure(tmp_path):
    pytest.importorskip("matplotlib")  # installed by .ci/run, so CI always draws
    out = tmp_path / "loops.png"
    r = runpy.run_path(str(EXAMPLE))["main"](str(out))
    assert out.stat().st_size > 10_000
    assert out.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    # -∮ Q dv by the trapezoid rule over the trace from the unloaded start (v = 0): Q and
    # v are linear in load between events, so the rule is exact up to rounding, and it
    # must equal the accumulated dissipation of the run (initial leg + every cycle).
    t = r.trace
    v = np.vstack([np.zeros(t["v"].shape[1]), t["v"]])
    q = np.vstack([t["Q"][0], t["Q"]])
    w = -(0.5 * (q[1:] + q[:-1]) * np.diff(v, axis=0)).sum()
    assert w == pytest.approx(r.W_initial + r.W_per_cycle.sum(), rel=1e-12)
    assert w == pytest.approx(t["dissipation"][-1], rel=1e-12)
