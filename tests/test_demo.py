import json

from lyapest.demo import main


def test_quick_demo_writes_every_figure(tmp_path, capsys):
    assert main(["--out", str(tmp_path), "--quick"]) == 0
    out = capsys.readouterr().out
    for name in ("pendulum_suple.png", "cartpole_suple.png", "double_pendulum_suple_planes.png",
                 "lorenz_convergence.png"):  # fmt: skip
        assert (tmp_path / name).read_bytes()[:4] == b"\x89PNG"
    assert "0 grid cells from upright" in out  # pendulum and cart-pole peak at upright
    assert "literature" in out and "-14.5723" in out
    # The main job: spectra from a built-in recording, against the model, in a report.
    report = tmp_path / "compare-pendulum-random"
    metrics = json.loads((report / "metrics.json").read_text())
    assert metrics["dataset"]["name"] == "pendulum-random"
    assert metrics["suple_spearman"] > 0.95
    assert (report / "report.html").read_bytes().startswith(b"<!DOCTYPE html>")
    assert "0 grid cell(s) from the model's peak" in out
