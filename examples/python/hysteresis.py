"""Hysteresis loops of the README's worked example, drawn from a cycle trace.

Ten cracks (mean semi-length 0.1, seed 20110101) under hydrostatic compression p0 = 1
with an oscillating shear λ p0, λ = 1.5, friction 0.6: the shear force Q_j of the three
most dissipative cracks against their slip v_j over the run. The area enclosed by each
steady loop is that crack's dissipation W_j per cycle (W = −∮ Q dv).

    python examples/python/hysteresis.py [out.png]
"""

import sys

import numpy as np

import crackdamp as cd


def main(out="hysteresis.png"):
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    cracks = cd.generate(n=10, mean_a=0.1)
    r = cd.cycle(cracks, friction=0.6, s0=(-1, 0, -1), s1=(0, 1, 0), lambda_=1.5, trace=True)
    print(f"status {r.status}, W = {r.W:.9e}, W* = {r.W_star:.9e}, beta = {r.beta}, events = {r.events}")
    t = r.trace
    fig, ax = plt.subplots(figsize=(6, 4.5))
    for j in np.argsort(r.per_crack["W"])[::-1][:3]:
        ax.plot(t["v"][:, j], t["Q"][:, j], marker=".", label=f"crack {j}: W_j = {r.per_crack['W'][j]:.3e}")
    ax.set_xlabel("slip v_j")
    ax.set_ylabel("shear force Q_j")
    ax.set_title("Hysteresis loops, λ = 1.5, f = 0.6")
    ax.legend()
    fig.tight_layout()
    fig.savefig(out, dpi=120)
    print(f"wrote {out}")
    return r


if __name__ == "__main__":
    main(*sys.argv[1:])
