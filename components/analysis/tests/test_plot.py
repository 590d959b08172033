"""plot renders every figure and report.md from a quick --study run."""
import json
import re
import subprocess

import pytest

from conftest import BIN, PYTHONPATH, SOURCE, analysis, python_env

FIGURES = ["figure3.png", "figure4a.png", "figure4b.png", "figure5.png", "figure6a.png", "figure6b.png",
           "figure7a.png", "figure7b.png", "figure8.png"]


@pytest.fixture(scope="module")
def study(tmp_path_factory):
    out = tmp_path_factory.mktemp("study")
    r = subprocess.run([BIN / "mosaic_pendulum", "--config", SOURCE / "launch_scripts" / "pendulum.yaml", "--study", "--quick",
                        "--seeds", "2", "--out", out], check=True, capture_output=True, text=True)
    (out / "tables.txt").write_text(r.stdout)  # the comparison tables mosaic_pendulum prints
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


def test_fractions_of_the_optimal_reference(study, tmp_path):
    """With --reference, report.md gives each run's comparison-block means over the optimum."""
    optima = {"purple": 9.0, "cyan": 9.5, "blue": 8.5, "green": 8.0}
    ref = tmp_path / "reference.json"
    ref.write_text(json.dumps({"converged": True, "sub_environments": {e: {"optimum": v} for e, v in optima.items()}}))
    out = tmp_path / "figs"
    r = subprocess.run(analysis("plot", study, "--out", out, "--reference", ref), env=python_env(), capture_output=True, text=True)
    assert r.returncode == 0, r.stderr
    report = (out / "report.md").read_text()
    envs = json.loads((study / "mosaic-mr-tau1" / "summary.json").read_text())["sub_environments"]
    cells = ["%.3f" % (envs[e]["mean"] / optima[e]) for e in ("purple", "cyan", "blue", "green")]
    assert "| MOSAIC-MR, tau = 1 s | %s |" % " | ".join(cells) in report
    assert "purple 9.000, cyan 9.500, blue 8.500, green 8.000" in report
    # A file that is not a reference: exit 2 with one line, no report.
    ref.write_text(json.dumps({"sub_environments": {"purple": {}}}))
    bad = tmp_path / "bad"
    r = subprocess.run(analysis("plot", study, "--out", bad, "--reference", ref), env=python_env(), capture_output=True, text=True)
    assert r.returncode == 2 and "not a reference.json" in r.stderr and len(r.stderr.strip().splitlines()) == 1
    assert not (bad / "report.md").exists()


def test_the_reference_beside_the_results_folder(tmp_path):
    """Without --reference, FOLDER/../reference/reference.json is used when it exists."""
    import sys

    sys.path.insert(0, PYTHONPATH)
    from mosaic_analysis import plot

    run = tmp_path / "study"
    run.mkdir()
    assert plot.load_reference(run) is None
    (tmp_path / "reference").mkdir()
    (tmp_path / "reference" / "reference.json").write_text(json.dumps({"sub_environments": {"blue": {"optimum": 8.8}}}))
    ref = plot.load_reference(run)
    assert ref["optima"] == {"blue": 8.8} and ref["converged"] is False


# A row of mosaic_pendulum's first table: algorithm, tau, sub-environment, block, ours, best block, paper.
COMPARISON_ROW = re.compile(r"^(\S+)\s+(\S+)\s+(\S+)\s+\d+\s+\S+ \+- \S+\s+\S+ \(\s*\d+\)\s+(\S+ \+- \S+|-)\s")
# A row of its learning-speed table: algorithm, tau, sub-environment, e1, e2, e3, rmse, paper e2.
SPEED_ROW = re.compile(r"^(mosaic-mr)\s+(\S+)\s+(\S+)\s+(?:\S+\s+){4}(\S+)$")


def test_the_paper_numbers_come_from_one_file(study, tmp_path):
    """mosaic_pendulum's tables (C++, a header generated from the file) and
    report.md (Python) both print launch_scripts/paper_numbers.yaml."""
    from mosaic_analysis import paper

    assert paper.NUMBERS_FILE == SOURCE / "launch_scripts" / "paper_numbers.yaml"
    tables = (study / "tables.txt").read_text().splitlines()
    printed = {(m.group(1), float(m.group(2)), m.group(3)): m.group(4) for m in map(COMPARISON_ROW.match, tables) if m}
    assert len(printed) == 16, tables  # four runs, four sub-environments
    for (alg, tau, env), cell in printed.items():
        want = paper.COMPARISON.get(alg, {}).get(env) if tau == paper.COMPARISON_TAU else None
        assert cell == ("%.2f +- %.2f" % want if want else "-"), (alg, tau, env)
    speeds = {(float(m.group(2)), m.group(3)): m.group(4) for m in map(SPEED_ROW.match, tables) if m}
    assert len(speeds) == 8, tables
    for s in paper.LEARNING_SPEED:
        for env, e2 in s["e2"].items():
            assert speeds[(s["tau"], env)] == "%.4f" % e2, (s["tau"], env)
    r = subprocess.run(analysis("plot", study, "--out", tmp_path), env=python_env(), capture_output=True, text=True)
    assert r.returncode == 0, r.stderr
    report = (tmp_path / "report.md").read_text()
    for alg, name in (("mosaic-mr", "MOSAIC-MR"), ("flat", "flat RL"), ("mmrl", "MMRL")):
        cells = " | ".join("%.2f +- %.2f" % paper.COMPARISON[alg][e] for e in ("purple", "cyan", "blue", "green"))
        assert "| paper: %s, tau = %g s | %d | %s |" % (name, paper.COMPARISON_TAU, paper.COMPARISON_RUNS, cells) in report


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
