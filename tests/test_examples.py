"""The documented examples (docs/examples/) run end to end at small N.

The thresholds are the measured Spearman correlations at these N and seeds
with a margin (Pendulum-v1: 0.9948 at 2000 transitions; Acrobot-v1: 0.9895 at
8000); the documented full-N runs reach 0.9997 (50k) and 0.9990 (99k).
"""

import importlib.util
import json
from pathlib import Path

import pytest

EXAMPLES = Path(__file__).resolve().parents[1] / "docs" / "examples"


def _load(name: str):
    spec = importlib.util.spec_from_file_location(name, EXAMPLES / f"{name}.py")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


# Pendulum-v1 clips its velocity at 8 rad/s: a few held-out horizons reach the clip,
# where the exact map's λ2 is -inf (SuPLE, a sum of positive parts, stays finite).
@pytest.mark.filterwarnings("ignore:.*states have an exponent of -inf:RuntimeWarning")
def test_gym_pendulum_example(capsys):
    pytest.importorskip("gymnasium")
    rho = _load("gym_pendulum").main(2000, n_test=1000)
    assert rho >= 0.98
    assert "Spearman" in capsys.readouterr().out


# Acrobot-v1's three torques are matched exactly (discrete actions): no fit is
# flagged degenerate, so no warning (pytest turns warnings into errors).
def test_gym_acrobot_example(capsys):
    pytest.importorskip("gymnasium")
    rho = _load("gym_acrobot").main(8000, n_test=1000)
    assert rho >= 0.97
    assert "Spearman" in capsys.readouterr().out


def test_coordinate_conventions_example():
    changes = _load("coordinate_conventions").main(n_states=300, horizons=(5, 25))
    # The same map in another order or unit: truncated SuPLE differs, less so over longer
    # horizons (the limit T -> infinity does not depend on coordinates).
    # The sum of all exponents (volume growth, log |det| / T) does not change at all.
    for label in ("gymnasium order", "angles in degrees"):
        (short, short_sum), (long, long_sum) = changes[label, 5], changes[label, 25]
        assert short > 0.5 and long < 0.6 * short
        assert max(short_sum, long_sum) < 1e-10


def test_gym_acrobot_report_by_import_path(tmp_path, monkeypatch, render_html):
    """``lyapest compare`` on Acrobot-v1 from a custom system path and a recorded file."""
    pytest.importorskip("gymnasium")
    from lyapest.cli import main
    from lyapest.plotting.reports import FIGURES

    monkeypatch.syspath_prepend(str(EXAMPLES))
    data = tmp_path / "acrobot.npz"
    _load("acrobot_v1").record(4000, seed=0).save(data)
    out = tmp_path / "report"
    args = ["compare", "--system", "acrobot_v1:acrobot_system", "--dataset", str(data)]
    fast = ["--grid", "9", "--n-test", "300", "--sizes", "0.5,1", "--neighbor-factors", "2"]
    assert main([*args, *fast, "--out", str(out), "--quiet"]) == 0
    metrics = json.loads((out / "metrics.json").read_text())
    # Measured 0.981 at these 4000 transitions (0.9952 at 20k: docs/reports/acrobot-v1).
    assert metrics["system"] == "acrobot_v1" and metrics["suple_spearman"] > 0.95
    assert "--system acrobot_v1:acrobot_system" in (out / "report.md").read_text()
    dom = render_html(out / "report.html")
    n = len(set(FIGURES.values()))
    assert f"images decoded: {n} of {n}" in dom, dom[-500:]
