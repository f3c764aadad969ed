"""Long calls release the GIL (threads run cycles in parallel; Python code keeps running
beside them) and honour Ctrl-C within a second."""

import hashlib
import os
import signal
import subprocess
import sys
import textwrap
import threading
import time
from concurrent.futures import ThreadPoolExecutor

import pytest

import crackdamp as cd

LOAD = dict(friction=0.6, s0=(-1.0, 0.0, -1.0), s1=(0.0, 1.0, 0.0))


@pytest.fixture(scope="module")
def system():
    # 200 cracks: one exact cycle run takes a few tenths of a second, all in the serial
    # event-driven solver (the system is assembled once, outside the timed calls).
    return cd.System.from_cracks(cd.generate(n=200, mean_a=0.02, seed=5), **LOAD)


def test_python_runs_while_cycle_runs(system):
    # With the GIL held for the whole call the main thread could not run a single
    # bytecode until the cycle returns; released, it counts freely meanwhile.
    done = threading.Event()
    result = {}

    def work():
        result["r"] = cd.cycle(system=system, lambda_=1.5)
        done.set()

    th = threading.Thread(target=work)
    th.start()
    count = 0
    while not done.is_set():
        count += 1
    th.join()
    assert result["r"].converged
    assert count > 1000


def cpus():
    return len(os.sched_getaffinity(0)) if hasattr(os, "sched_getaffinity") else os.cpu_count()


def timed_rounds(run):
    """(time of 4 calls on 2 threads) / (time of 4 calls in a row), for one round."""
    t = time.perf_counter()
    serial = [run(k) for k in range(4)]
    t_one = time.perf_counter() - t
    with ThreadPoolExecutor(2) as ex:
        t = time.perf_counter()
        parallel = list(ex.map(run, range(4)))
        t_two = time.perf_counter() - t
    assert parallel == serial  # same answers, bit for bit, from either thread
    return t_two / t_one


def test_calls_on_two_threads_overlap(system):
    # Whatever the machine's load: with the GIL held for the whole call, the calls of two
    # threads would run one after the other; released, they run at the same time.
    spans = []

    def run(_):
        t0 = time.perf_counter()
        cd.cycle(system=system, lambda_=1.5)
        spans.append((t0, time.perf_counter()))

    with ThreadPoolExecutor(2) as ex:
        list(ex.map(run, range(4)))
    spans.sort()
    overlap = sum(
        max(0.0, min(a[1], b[1]) - max(a[0], b[0])) for i, a in enumerate(spans) for b in spans[i + 1 :]
    )
    busy = sum(e - s for s, e in spans)
    assert overlap > 0.25 * busy, (overlap, busy)


@pytest.mark.skipif(cpus() < 2, reason="needs two cores")
def test_two_threads_faster_than_one(system):
    # Reference: hashing a large buffer releases the GIL and is single-threaded, so its
    # ratio says whether a second core is free (≈ 0.5 on an idle machine). Rounds of the
    # reference and of the cycles alternate, so both see the same load.
    data = os.urandom(1 << 24)
    def hash_(_):
        return hashlib.sha256(data).hexdigest()

    def cycle(_):
        return cd.cycle(system=system, lambda_=1.5).W

    pairs = [(timed_rounds(hash_), timed_rounds(cycle)) for _ in range(3)]
    reference = min(ref for ref, _ in pairs)
    if reference > 0.7:
        pytest.skip(f"no second free core at the moment (GIL-free reference ratio {reference:.2f})")
    # Ideal 0.5; a held GIL gives ≥ 1. 0.85 leaves room for load that changes between the
    # reference round and the cycles' round.
    assert min(r for _, r in pairs) < 0.85, pairs


SCRIPT = textwrap.dedent(
    """
    import sys, numpy as np, crackdamp as cd
    c = cd.generate(n=60, mean_a=0.04, seed=5)
    th = np.linspace(0, 2 * np.pi, 20000, endpoint=False)
    path = np.stack([-1 + 0.5 * np.cos(th), 0.8 * np.sin(th), -1 - 0.5 * np.cos(th)], axis=1)
    print("start", flush=True)
    r = cd.cycle(c, friction=0.6, path=path, lambda_=1.0)
    print("finished", r.status, flush=True)
    """
)


@pytest.mark.skipif(sys.platform == "win32", reason="POSIX signals")
def test_ctrl_c_interrupts_within_a_second(tmp_path):
    # The run takes several seconds (5 cycles of a 20 000-vertex load path); the solver
    # looks for a pending signal every 50 ms between segments (each well under 1 ms).
    p = subprocess.Popen(
        [sys.executable, "-c", SCRIPT],
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
        cwd=tmp_path,  # away from python/, whose source folder would shadow the package
    )
    assert p.stdout.readline().strip() == "start"
    time.sleep(0.5)
    t = time.perf_counter()
    p.send_signal(signal.SIGINT)
    out, err = p.communicate(timeout=30)
    elapsed = time.perf_counter() - t
    assert "finished" not in out, "the run ended before the signal: make it longer"
    assert "KeyboardInterrupt" in err
    assert elapsed < 1.0, elapsed


def test_call_overhead_is_small():
    # The README's benchmark (examples/python/overhead.py) measures +4 to +5 % on the
    # N = 10 worked example; this guard allows 25 % so that a loaded machine cannot fail
    # it, yet a binding that added per-call work comparable to the solve itself would.
    import runpy
    from pathlib import Path

    script = Path(__file__).resolve().parents[2] / "examples" / "python" / "overhead.py"
    rust, py = runpy.run_path(str(script))["main"](rounds=7, repeats=100)
    assert py < 1.25 * rust, (py, rust)
