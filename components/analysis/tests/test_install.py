"""mosaic_analysis as a user installs it: `pip install ./components/analysis`
into their own environment. The wheel carries the paper's numbers and their
reader, so the installed copy works without the repository, and plotting
needs no DDS package."""
import json
import os
import shutil
import subprocess
import sys

from conftest import SOURCE

# Run in the installed copy, with cyclonedds made unimportable.
PROBE = """
import sys
sys.modules["cyclonedds"] = None
import mosaic_analysis.paper as paper, mosaic_analysis.plot, mosaic_analysis.walker_plot
print(__import__("json").dumps({"file": str(paper.NUMBERS_FILE), "module": mosaic_analysis.plot.__file__,
                                "comparison": paper.COMPARISON, "speed": paper.LEARNING_SPEED}))
"""


def checkout(tmp_path):
    """The files of a mosaic-mr checkout the package is built from, in a
    scratch copy (pip builds in the source folder; the tree stays clean)."""
    repo = tmp_path / "repo"
    shutil.copytree(SOURCE / "components" / "analysis", repo / "components" / "analysis",
                    ignore=shutil.ignore_patterns("build", "*.egg-info", "__pycache__", "tests"))
    for f in ("launch_scripts/paper_numbers.yaml", "bridge/codegen/mosaic_tables.py"):
        (repo / f).parent.mkdir(parents=True, exist_ok=True)
        shutil.copyfile(SOURCE / f, repo / f)
    return repo


def test_an_installed_copy_has_its_data_and_needs_no_dds(tmp_path):
    target = tmp_path / "site"
    r = subprocess.run([sys.executable, "-m", "pip", "install", "-q", "--no-deps", "--no-build-isolation",
                        "--disable-pip-version-check", "--target", target, checkout(tmp_path) / "components" / "analysis"],
                       capture_output=True, text=True)
    assert r.returncode == 0, r.stdout + r.stderr
    env = {k: v for k, v in os.environ.items() if k != "PYTHONPATH"}
    env["PYTHONPATH"] = str(target)
    r = subprocess.run([sys.executable, "-c", PROBE], cwd=tmp_path, env=env, capture_output=True, text=True)
    assert r.returncode == 0, r.stderr
    got = json.loads(r.stdout)
    assert got["module"].startswith(str(target)) and got["file"].startswith(str(target)), got
    shipped = target / "mosaic_analysis" / "share" / "paper_numbers.yaml"
    assert shipped.read_bytes() == (SOURCE / "launch_scripts" / "paper_numbers.yaml").read_bytes()
    sys.path.insert(0, str(SOURCE / "components" / "analysis"))
    from mosaic_analysis import paper

    assert got["comparison"] == json.loads(json.dumps(paper.COMPARISON))
    assert got["speed"] == json.loads(json.dumps(paper.LEARNING_SPEED))
