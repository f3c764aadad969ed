"""Overhead of the Python binding: `crackdamp.cycle` on the README's N = 10 worked example
against the same work done in Rust (method choice, system, program, scale check, exact
solver; timed inside the extension with no Python in the loop). Rust and Python rounds
alternate and the best round of each is kept, so that load from other processes affects
both alike. Prints both times per call and the overhead.

    python examples/python/overhead.py
"""

import time

import crackdamp as cd
from crackdamp import _crackdamp


def python_round(cracks, case, repeats):
    t = time.perf_counter()
    for _ in range(repeats):
        cd.cycle(cracks, case=case, lambda_=1.5)
    return (time.perf_counter() - t) / repeats


def main(rounds=15, repeats=300):
    cracks = cd.generate(n=10, mean_a=0.1)
    case = cd.LoadCase(0.6, (-1, 0, -1), (0, 1, 0))
    r = cd.cycle(cracks, case=case, lambda_=1.5)
    assert r.converged and r.events == 37
    rust = py = float("inf")
    for _ in range(rounds):
        rust = min(rust, _crackdamp._rust_cycle_seconds(cracks, case, 1.5, repeats, 1))
        py = min(py, python_round(cracks, case, repeats))
    print(f"Rust   {rust * 1e6:8.1f} µs per cycle call")
    print(f"Python {py * 1e6:8.1f} µs per cycle call")
    print(f"overhead {100 * (py / rust - 1):+.1f} %")
    return rust, py


if __name__ == "__main__":
    main()
