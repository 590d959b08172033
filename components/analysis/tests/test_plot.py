"""plot renders every figure and report.md from a quick --study run."""
import json
import subprocess

import pytest

from conftest import BIN, SOURCE, analysis, python_env

FIGURES = ["figure3.png", "figure4a.png", "figure4b.png", "figure5.png", "figure6a.png", "figure6b.png",
           "figure7a.png", "figure7b.png"]


@pytest.fixture(scope="module")
def study(tmp_path_factory):
    out = tmp_path_factory.mktemp("study")
    subprocess.run([BIN / "mosaic_pendulum", "--config", SOURCE / "launch_scripts" / "pendulum.yaml", "--study", "--quick",
                    "--seeds", "2", "--out", out], check=True, capture_output=True)
    return out


def test_every_figure_and_the_report(study, tmp_path):
    r = subprocess.run(analysis("plot", study, "--out", tmp_path), env=python_env(), capture_output=True, text=True)
    assert r.returncode == 0, r.stderr
    for name in FIGURES:
        data = (tmp_path / name).read_bytes()
        assert data[:8] == b"\x89PNG\r\n\x1a\n", name
        assert len(data) > 10_000, name  # a drawn figure, not an empty canvas
    report = (tmp_path / "report.md").read_text()
    for name in FIGURES:
        assert "](%s)" % name in report
    # The comparison table carries summary.json's numbers.
    summary = json.loads((study / "mosaic-mr-tau1" / "summary.json").read_text())
    cyan = summary["sub_environments"]["cyan"]
    assert "%.2f +- %.2f" % (cyan["mean"], cyan["std"]) in report
    assert "| paper: MOSAIC-MR, tau = 1 s | 10 | 8.49 +- 0.34 |" in report
    assert "e1 | e2 | e3" in report
    assert not [p for p in tmp_path.iterdir() if p.name.startswith(".")], "temporary files left behind"


def test_a_single_run_folder(study, tmp_path):
    r = subprocess.run(analysis("plot", study / "flat-tau1", "--out", tmp_path), env=python_env(), capture_output=True, text=True)
    assert r.returncode == 0, r.stderr
    assert (tmp_path / "figure6a.png").exists() and (tmp_path / "figure3.png").exists()


def test_not_a_results_folder_is_a_clear_error(tmp_path):
    r = subprocess.run(analysis("plot", tmp_path), env=python_env(), capture_output=True, text=True)
    assert r.returncode == 2
    assert "no results folder" in r.stderr
    assert not (tmp_path / "report.md").exists()


def test_walker_figures_10_and_11(tmp_path):
    """A walker folder gets Figures 10 and 11 and a report against the targets."""
    run = tmp_path / "walker"
    subprocess.run([BIN / "mosaic_walker", "--config", SOURCE / "launch_scripts" / "walker.yaml", "--quick", "--seeds", "1",
                    "--trials", "1", "--out", run], check=True, capture_output=True)
    out = tmp_path / "figs"
    r = subprocess.run(analysis("plot", run, "--out", out), env=python_env(), capture_output=True, text=True)
    assert r.returncode == 0, r.stderr
    for name in ("figure10.png", "figure11.png"):
        data = (out / name).read_bytes()
        assert data[:8] == b"\x89PNG\r\n\x1a\n", name
        assert len(data) > 10_000, name
    report = (out / "report.md").read_text()
    summary = json.loads((run / "summary.json").read_text())
    assert "| min_steps | %s | >= 20 steps in every trial |" % summary["min_steps"] in report
    assert "](figure10.png)" in report and "](figure11.png)" in report
    assert not [p for p in out.iterdir() if p.name.startswith(".")], "temporary files left behind"
    # A seed the trajectory does not have is a clear error.
    r = subprocess.run(analysis("plot", run, "--out", out, "--seed", "7"), env=python_env(), capture_output=True, text=True)
    assert r.returncode == 2 and "no rows for seed 7" in r.stderr
