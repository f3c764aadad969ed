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


def speedup_ratio(run, rounds=3):
    """Best of `rounds` of (time of 4 calls on 2 threads) / (time of 4 calls in a row)."""
    ratios = []
    for _ in range(rounds):
        t = time.perf_counter()
        serial = [run(k) for k in range(4)]
        t_one = time.perf_counter() - t
        with ThreadPoolExecutor(2) as ex:
            t = time.perf_counter()
            parallel = list(ex.map(run, range(4)))
            t_two = time.perf_counter() - t
        assert parallel == serial  # same answers, bit for bit, from either thread
        ratios.append(t_two / t_one)
    return min(ratios)


@pytest.mark.skipif(cpus() < 2, reason="needs two cores")
def test_two_threads_faster_than_one(system):
    # Reference: hashing a large buffer releases the GIL and is single-threaded, so its
    # ratio says whether a second core is free right now (≈ 0.5 on an idle machine).
    data = os.urandom(1 << 24)
    reference = speedup_ratio(lambda _: hashlib.sha256(data).hexdigest())
    if reference > 0.8:
        pytest.skip(f"no second free core at the moment (GIL-free reference ratio {reference:.2f})")
    ratio = speedup_ratio(lambda _: cd.cycle(system=system, lambda_=1.5).W)
    # Ideal 0.5; a held GIL gives ≥ 1. Allow the reference's own distance from the ideal.
    assert ratio < max(0.8, reference + 0.15), (ratio, reference)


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
def test_ctrl_c_interrupts_within_a_second():
    # The run takes several seconds (5 cycles of a 20 000-vertex load path); the solver
    # looks for a pending signal every 50 ms between segments (each well under 1 ms).
    p = subprocess.Popen(
        [sys.executable, "-c", SCRIPT], stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True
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
