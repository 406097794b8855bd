"""Learning curves of SuPLE-model from rest at three horizons (0.5, 1, 2 s), seed 0.

Reads the evaluations in the committed ``result.json`` of the three runs
(``sweep_double_pendulum.yaml`` for 1 s, ``sweep_double_pendulum_horizon_0p5s.yaml``
and ``..._2s.yaml``) and writes ``double_pendulum_horizon/learning_curves.png``:

    .venv/bin/python docs/results/double_pendulum_horizon_curves.py
"""

from __future__ import annotations

from pathlib import Path

import matplotlib

from rl.table import load_results

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

RUNS = Path("docs/results/runs")
CURVES = {
    "0.5 s": RUNS / "double_pendulum_horizon_0p5s",
    "1 s (the sweep's)": RUNS / "double_pendulum",
    "2 s (the paper's)": RUNS / "double_pendulum_horizon_2s",
}
OUT = Path("docs/results/double_pendulum_horizon/learning_curves.png")


def main() -> None:
    """Draw the test error against training steps, one line per horizon."""
    fig, ax = plt.subplots(figsize=(7, 4), constrained_layout=True)
    for name, root in CURVES.items():
        rows, _ = load_results(root)
        (run,) = (r for r in rows if r.label == "suple-model" and r.seed == 0)
        ax.plot([p["step"] for p in run.curve], [p["test_error"] for p in run.curve], label=name)
    ax.axhline(3.14, color="grey", lw=0.8, ls=":", label="staying at rest (π)")
    ax.set(
        xlabel="training steps",
        ylabel="test error (rad)",
        ylim=(0, 3.6),
        title="double pendulum, SuPLE-model from rest, seed 0: the horizon",
    )
    ax.grid(alpha=0.3)
    ax.legend(loc="lower left")
    fig.savefig(OUT, dpi=120)
    print(f"wrote {OUT}")


if __name__ == "__main__":
    main()
