"""The blend's cost per state under two checkouts of lyapest, run one after the other.

Speed-ups between commits that no same-run baseline can show (the code
itself changed): each call times ``SampleLyapunov(predictor="blend")
.spectrum`` at 2000 states of a recording's 31^4 (61^2 for the pendulum)
grid under the checkout given, its polynomials fitted by a first call, best
and median of five calls, CPU seconds. Interleave the checkouts::

    git worktree add --detach /tmp/lyapest-old <commit>
    for d in double_pendulum-random double_pendulum-rest; do
      for root in /tmp/lyapest-old $PWD; do
        .venv/bin/python benchmarks/blend_between_commits.py $root $d
      done
    done
"""

from __future__ import annotations

import sys
import time

import numpy as np


def main(root: str, name: str = "double_pendulum-random") -> None:
    sys.path[:0] = [root, f"{root}/benchmarks"]
    from bench_data_spectrum import fit_blend, grid_sample

    from lyapest.datasets import BUILTIN, load_builtin

    ds = load_builtin(name)
    system = BUILTIN[name].recipe.make_system()
    est = fit_blend(ds, {"horizon": 10, "on_degenerate": "ignore"})
    states = grid_sample(system, 31 if system.state_dim == 4 else 61, 2000, seed=0)
    est.spectrum(states)  # fits the polynomials the paths use
    times = []
    for _ in range(5):
        t0 = time.process_time()
        est.spectrum(states)
        times.append(time.process_time() - t0)
    best, median = (1e6 * t / len(states) for t in (min(times), np.median(times)))
    print(f"{root} {name}: best {best:.0f} us/state, median {median:.0f} us/state")


if __name__ == "__main__":
    main(*sys.argv[1:])
