"""The topic table idl/topics.yaml is the one source: the README's table is
made from it, the build's mosaic/topics.hpp is current with it, a malformed
table is one line naming file:line, and an installed mosaic_dds (`pip install
./bridge/python`) carries the table, the messages and their readers."""
import json
import os
import re
import shutil
import subprocess
import sys

from conftest import BIN, SOURCE, dds, python_env

TABLES = SOURCE / "bridge" / "codegen" / "mosaic_tables.py"
BEGIN = "<!-- topics: generated from idl/topics.yaml"
END = "<!-- end of topics -->"


def test_the_readme_table_is_the_table_file():
    r = subprocess.run(dds("topics"), env=python_env(), capture_output=True, text=True)
    assert r.returncode == 0, r.stderr
    readme = (SOURCE / "README.md").read_text()
    assert readme.count(BEGIN) == 1 and readme.count(END) == 1
    shown = readme.split(BEGIN, 1)[1].split("\n", 1)[1].split(END, 1)[0]
    assert shown == r.stdout, "README.md's topic table differs from idl/topics.yaml; paste `launch_scripts/mosaic analysis topics`"


def test_the_built_header_has_every_topic():
    """mosaic/topics.hpp in the build tree (the constants every component uses) names each topic of the table."""
    from mosaic_dds import topics

    header = (BIN.parent / "bridge" / "generated" / "neutral" / "mosaic" / "topics.hpp").read_text()
    constants = dict(re.findall(r'inline constexpr const char\* (\w+) = "([^"]*)";', header))
    assert constants == {t["id"]: t["name"] for t in topics.TABLE}
    assert [t["name"] for t in topics.TABLE][:2] == ["state", "reward/estimate"]
    assert dict(topics.MONITORED)[topics.TRIAL_SUMMARY] == "TrialSummary"


def generate(tmp_path, text, *types):
    table = tmp_path / "topics.yaml"
    table.write_text(text)
    args = [sys.executable, TABLES, "topics", table, "--out", tmp_path / "gen"]
    if types:
        args += ["--types", *types]
    return table, subprocess.run([str(a) for a in args], capture_output=True, text=True)


GOOD = """topics:
  - name: state
    type: State
    qos: lockstep
    from: plant
    to: [rl]
    rate: one per step
    description: x(k)
"""


def test_a_malformed_table_is_one_line_naming_file_and_line(tmp_path):
    table, r = generate(tmp_path, GOOD, "State")
    assert r.returncode == 0, r.stderr
    assert 'inline constexpr const char* state = "state";' in (tmp_path / "gen" / "mosaic" / "topics.hpp").read_text()
    shutil.rmtree(tmp_path / "gen")
    cases = [
        (GOOD.replace("type: State", "type: Sate"), 3, "type 'Sate' is not a message in idl/msg"),
        (GOOD.replace("    qos: lockstep\n", ""), 2, "missing 'qos'"),
        (GOOD.replace("to: [rl]", "to: [rl]\n    colour: red"), 7, "unknown key 'colour'"),
        (GOOD.replace("name: state", "name: State/"), 2, "'State/' is not a valid name"),
        (GOOD + GOOD.split("\n", 1)[1].replace("name: state", "name: state"), 9, "'state' has the identifier 'state' of line 2"),
        (GOOD.replace("to: [rl]", "to: [rl"), 7, "expected ',' or ']'"),  # where PyYAML sees the list unclosed
    ]
    for text, line, what in cases:
        table, r = generate(tmp_path, text, "State")
        assert r.returncode == 2, text
        lines = r.stderr.strip().splitlines()
        assert len(lines) == 1 and lines[0].startswith("mosaic_tables: %s:%d: " % (table, line)) and what in lines[0], r.stderr
        assert not (tmp_path / "gen").exists()


def checkout(tmp_path):
    """The files of a mosaic-mr checkout mosaic_dds is built from, in a
    scratch copy (pip builds in the source folder; the tree stays clean)."""
    repo = tmp_path / "repo"
    shutil.copytree(SOURCE / "bridge" / "python", repo / "bridge" / "python",
                    ignore=shutil.ignore_patterns("build", "*.egg-info", "__pycache__", "tests"))
    shutil.copytree(SOURCE / "idl" / "msg", repo / "idl" / "msg")
    for f in ("idl/topics.yaml", "bridge/codegen/mosaic_idl.py", "bridge/codegen/mosaic_tables.py"):
        (repo / f).parent.mkdir(parents=True, exist_ok=True)
        shutil.copyfile(SOURCE / f, repo / f)
    return repo


PROBE = """
import json
from mosaic_dds import idl, share, topics
print(json.dumps({"module": topics.__file__, "topics": str(share.path("topics.yaml")), "table": topics.TABLE,
                  "messages": sorted(idl.messages()), "idl": str(idl.idl_dir())}))
"""


def test_an_installed_copy_has_its_data(tmp_path):
    target = tmp_path / "site"
    r = subprocess.run([sys.executable, "-m", "pip", "install", "-q", "--no-deps", "--no-build-isolation",
                        "--disable-pip-version-check", "--target", target, checkout(tmp_path) / "bridge" / "python"],
                       capture_output=True, text=True)
    assert r.returncode == 0, r.stdout + r.stderr
    env = {k: v for k, v in os.environ.items() if k not in ("PYTHONPATH", "MOSAIC_IDL_DIR")}
    env["PYTHONPATH"] = str(target)
    r = subprocess.run([sys.executable, "-c", PROBE], cwd=tmp_path, env=env, capture_output=True, text=True)
    assert r.returncode == 0, r.stderr
    got = json.loads(r.stdout)
    for key in ("module", "topics", "idl"):
        assert got[key].startswith(str(target)), got
    from mosaic_dds import topics

    assert got["table"] == topics.TABLE
    assert got["messages"] == sorted(p.stem for p in (SOURCE / "idl" / "msg").glob("*.idl"))


def test_a_malformed_paper_numbers_file_is_one_line_naming_file_and_line(tmp_path):
    good = (SOURCE / "launch_scripts" / "paper_numbers.yaml").read_text()
    for text, what in [(good.replace("[8.49, 0.34]", "[8.49, high]"), "std: expected a number"),
                       (good.replace("[8.49, 0.34]", "[8.49]"), "mosaic-mr purple: expected [mean, std]"),
                       (good.replace("  runs: 10\n", ""), "comparison: missing 'runs'")]:
        f = tmp_path / "paper_numbers.yaml"
        f.write_text(text)
        r = subprocess.run([sys.executable, str(TABLES), "paper", str(f), "--out", str(tmp_path / "gen")],
                           capture_output=True, text=True)
        line = next(i + 1 for i, (a, b) in enumerate(zip(good.splitlines(), text.splitlines())) if a != b)
        if "missing" in what:
            line = good.splitlines().index("comparison:") + 2  # where the mapping starts
        assert r.returncode == 2 and r.stderr.strip() == r.stderr.strip().splitlines()[0], r.stderr
        assert r.stderr.startswith("mosaic_tables: %s:%d: %s" % (f, line, what)), r.stderr
        assert not (tmp_path / "gen").exists()
