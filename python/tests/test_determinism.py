"""Same seed → same arrays as the CLI, bit for bit; different seeds → different arrays."""

import numpy as np

import crackdamp as cd
from conftest import CLI_LOAD, LOAD


def test_generate_options_equal_cli(cli, tmp_path):
    cases = [
        (dict(seed=7), ["--seed", 7]),
        (dict(size_law="lognormal", size_cv=0.3, seed=3), ["--size-law", "lognormal", "--size-cv", 0.3, "--seed", 3]),
        (dict(size_law="powerlaw", power_alpha=1.5), ["--size-law", "powerlaw", "--power-alpha", 1.5]),
        (
            dict(clusters=3, cluster_radius=0.05, cluster_kind="matern", box=(2.0, 1.0)),
            ["--clusters", 3, "--cluster-radius", 0.05, "--cluster-kind", "matern", "--box", "2,1"],
        ),
        (dict(target_i=0.3, orientation=0.25), ["--target-i", 0.3, "--orientation", 0.25]),
    ]
    for k, (kwargs, args) in enumerate(cases):
        path = tmp_path / f"c{k}.csv"
        p = cli("generate", "--n", 15, "--mean-a", 0.05, *args, "-o", path)
        assert p.returncode == 0, p.stderr
        ours = cd.generate(n=15, mean_a=0.05, **kwargs).to_numpy()
        assert np.array_equal(ours, cd.CrackSet.from_csv(path).to_numpy()), kwargs


def test_same_seed_same_arrays():
    a = cd.generate(n=30, mean_a=0.04, seed=11).to_numpy()
    b = cd.generate(n=30, mean_a=0.04, seed=11).to_numpy()
    c = cd.generate(n=30, mean_a=0.04, seed=12).to_numpy()
    assert np.array_equal(a, b)
    assert not np.array_equal(a, c)


def test_random_init_equals_cli(worked_csv, cli_json):
    for seed in (None, 5):
        extra = [] if seed is None else ["--seed", seed]
        j = cli_json("cycle", worked_csv, *CLI_LOAD, "--lambda", 0.7, "--init", "random", *extra)
        r = cd.cycle(worked_csv, lambda_=0.7, init="random", seed=seed, **LOAD)
        assert (r.status, r.W, r.events) == (j["status"], j["W"], j["events"])
        assert np.array_equal(r.state_at_g1["v"], j["state_at_g1"]["v"])
    r1 = cd.cycle(worked_csv, lambda_=0.7, init="random", seed=1, **LOAD)
    r2 = cd.cycle(worked_csv, lambda_=0.7, init="random", seed=2, **LOAD)
    assert not np.array_equal(r1.state_at_g1["v"], r2.state_at_g1["v"])


def test_repeated_cycle_identical(worked_csv):
    r = [cd.cycle(worked_csv, lambda_=1.2, trace=True, **LOAD) for _ in range(2)]
    assert r[0].W == r[1].W
    for key in ("g", "v", "w", "Q", "P", "dissipation"):
        assert np.array_equal(r[0].trace[key], r[1].trace[key])
