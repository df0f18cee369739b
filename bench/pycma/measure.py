#!/usr/bin/env python3
"""Reference evaluation counts of pycma (Hansen's CMA-ES) for host/train/tests/cmaes_functions.rs.

Run from the workspace root:  python3 bench/pycma/measure.py
The first run creates a venv in target/pycma-venv and installs `cma` from PyPI into it.
For every problem it runs SEEDS seeds and prints the median number of evaluations until
the best f < 1e-8 (a run that stops before that counts as infinitely many), one JSON
line per problem, then one summary line. Arguments like `ellipsoid:20:full` restrict the
run to those problems (all of them take ≈ 1 h on a busy 2-core machine). Problems, starting points and sigma0 match the
Rust test exactly: change both together.
"""
import json
import math
import os
import statistics
import subprocess
import sys

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
VENV = os.path.join(ROOT, "target", "pycma-venv")
VENV_PY = os.path.join(VENV, "bin", "python")

if os.path.realpath(sys.prefix) != os.path.realpath(VENV):
    if not os.path.exists(VENV_PY):
        subprocess.check_call([sys.executable, "-m", "venv", VENV])
        subprocess.check_call([VENV_PY, "-m", "pip", "install", "--quiet", "cma", "numpy"])
    os.execv(VENV_PY, [VENV_PY] + sys.argv)

import warnings  # noqa: E402

warnings.filterwarnings("ignore")
import cma  # noqa: E402
import numpy as np  # noqa: E402

TARGET = 1e-8
SEEDS = 11


def sphere(x):
    return float(np.dot(x, x))


def ellipsoid(x):
    # condition 1e6: f = sum 10^(6 i/(n-1)) x_i^2
    n = len(x)
    return float(sum(10.0 ** (6.0 * i / (n - 1)) * x[i] ** 2 for i in range(n)))


def rosenbrock(x):
    return float(sum(100.0 * (x[i + 1] - x[i] ** 2) ** 2 + (1.0 - x[i]) ** 2 for i in range(len(x) - 1)))


FUNCTIONS = {"sphere": sphere, "ellipsoid": ellipsoid, "rosenbrock": rosenbrock}

# (name, function, n, lambda or None for the default, variant, x0 value, sigma0)
PROBLEMS = [
    ("sphere", 10, None, "full", 1.0, 0.5),
    ("ellipsoid", 10, None, "full", 1.0, 0.5),
    ("rosenbrock", 10, None, "full", 0.0, 0.5),
    ("ellipsoid", 20, None, "full", 1.0, 0.5),
    ("rosenbrock", 20, None, "full", 0.0, 0.5),
    ("sphere", 40, None, "full", 1.0, 0.5),
    ("ellipsoid", 40, None, "full", 1.0, 0.5),
    ("rosenbrock", 40, None, "full", 0.0, 0.5),
    ("sphere", 100, 50, "full", 1.0, 0.5),
    ("sphere", 40, None, "sep", 1.0, 0.5),
    ("ellipsoid", 40, None, "sep", 1.0, 0.5),
    ("ellipsoid", 100, 50, "sep", 1.0, 0.5),
]


def run(fname, n, lam, variant, x0, sigma0, seed):
    opts = {
        "ftarget": TARGET,
        "seed": seed,
        "verbose": -9,
        "maxfevals": 2_000_000,
        "CMA_diagonal": variant == "sep",
    }
    if lam is not None:
        opts["popsize"] = lam
    es = cma.CMAEvolutionStrategy(n * [x0], sigma0, opts)
    f = FUNCTIONS[fname]
    while not es.stop():
        xs = es.ask()
        es.tell(xs, [f(x) for x in xs])
    return es.countevals if es.best.f < TARGET else math.inf


def main():
    # Optional filters like `ellipsoid:20:full` run only the matching problems.
    wanted = sys.argv[1:]
    rows = []
    for fname, n, lam, variant, x0, sigma0 in PROBLEMS:
        if wanted and f"{fname}:{n}:{variant}" not in wanted:
            continue
        counts = [run(fname, n, lam, variant, x0, sigma0, seed) for seed in range(1, SEEDS + 1)]
        row = {
            "problem": fname,
            "n": n,
            "lambda": lam if lam is not None else 4 + int(3 * math.log(n)),
            "variant": variant,
            "x0": x0,
            "sigma0": sigma0,
            "median_evals": statistics.median(counts),
            "failures": sum(1 for c in counts if c == math.inf),
            "counts": [c if c != math.inf else None for c in counts],
        }
        rows.append(row)
        print(json.dumps(row), flush=True)
    print(json.dumps({"pycma": cma.__version__, "numpy": np.__version__, "seeds": SEEDS}))


if __name__ == "__main__":
    main()
