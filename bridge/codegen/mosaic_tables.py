#!/usr/bin/python3
"""C++ headers from mosaic-mr's two data tables, and their one reader.

  topics  idl/topics.yaml -> <out>/mosaic/topics.hpp: mosaic::topics::<id>,
          each topic's name relative to the run's namespace, <id> being the
          name with '/' as '_'
  paper   launch_scripts/paper_numbers.yaml -> <out>/mosaic/paper_numbers.hpp:
          the paper's reference numbers as mosaic::paper

The Python tools read the same files through load_topics() and load_paper()
below (mosaic_dds.topics, mosaic_analysis.paper), so C++ and Python cannot
disagree. A malformed table is one line naming file:line and the problem,
exit status 2, and no header written. Runs on Debian's /usr/bin/python3 with
python3-yaml (any Python with PyYAML).
"""
import argparse
import math
import os
import re
import sys

import yaml

TOPIC_NAME = re.compile(r"^[a-z][a-z0-9_]*(/[a-z][a-z0-9_]*)*$")
IDENTIFIER = re.compile(r"^[A-Za-z_][A-Za-z0-9_]*$")
WORD = re.compile(r"^[A-Za-z][A-Za-z0-9_.-]*$")


class TableError(Exception):
    pass


def _compose(path):
    try:
        with open(path, encoding="utf-8") as f:
            text = f.read()
    except OSError as e:
        raise TableError("%s: cannot read: %s" % (path, e.strerror)) from e
    try:
        node = yaml.compose(text)
    except yaml.YAMLError as e:
        mark = getattr(e, "problem_mark", None)
        raise TableError("%s:%d: %s" % (path, mark.line + 1 if mark else 1, getattr(e, "problem", None) or e)) from e
    if node is None:
        raise TableError("%s:1: empty file" % path)
    return node


def _fail(path, node, what):
    raise TableError("%s:%d: %s" % (path, node.start_mark.line + 1, what))


def _mapping(path, node, what, required=(), optional=()):
    """{key: value node} of a mapping with exactly the keys allowed (in file order)."""
    if not isinstance(node, yaml.MappingNode):
        _fail(path, node, "%s: expected a mapping" % what)
    out = {}
    for k, v in node.value:
        if not isinstance(k, yaml.ScalarNode):
            _fail(path, k, "%s: keys must be plain words" % what)
        if k.value in out:
            _fail(path, k, "%s: '%s' appears twice" % (what, k.value))
        if required is not None and k.value not in required and k.value not in optional:
            allowed = ", ".join(list(required) + list(optional))
            _fail(path, k, "%s: unknown key '%s' (allowed: %s)" % (what, k.value, allowed))
        out[k.value] = v
    for k in required or ():
        if k not in out:
            _fail(path, node, "%s: missing '%s'" % (what, k))
    return out


def _sequence(path, node, what):
    if not isinstance(node, yaml.SequenceNode) or not node.value:
        _fail(path, node, "%s: expected a non-empty list" % what)
    return node.value


def _text(path, node, what, pattern=None):
    if not isinstance(node, yaml.ScalarNode) or node.tag != "tag:yaml.org,2002:str" or not node.value.strip():
        _fail(path, node, "%s: expected text" % what)
    if pattern is not None and not pattern.match(node.value):
        _fail(path, node, "%s: '%s' is not a valid name" % (what, node.value))
    return node.value


def _number(path, node, what):
    if not isinstance(node, yaml.ScalarNode) or node.tag not in ("tag:yaml.org,2002:int", "tag:yaml.org,2002:float"):
        _fail(path, node, "%s: expected a number" % what)
    v = float(yaml.safe_load(node.value))
    if not math.isfinite(v):
        _fail(path, node, "%s: expected a finite number" % what)
    return v


def _count(path, node, what):
    if not isinstance(node, yaml.ScalarNode) or node.tag != "tag:yaml.org,2002:int" or int(node.value) < 1:
        _fail(path, node, "%s: expected a positive whole number" % what)
    return int(node.value)


def topic_id(name):
    """The C++ / Python identifier of a topic: its name with '/' as '_'."""
    return name.replace("/", "_")


def load_topics(path, types=None):
    """The topic table as a list of dicts (file order): name, id, type, layer
    (None unless given), qos, from, to (list), rate, description. `types`,
    when given, is the set of message type names a topic may have."""
    top = _mapping(path, _compose(path), "the file", required=("topics",))
    out, seen = [], {}
    for node in _sequence(path, top["topics"], "topics"):
        f = _mapping(path, node, "a topic", required=("name", "type", "qos", "from", "to", "rate", "description"),
                     optional=("layer",))
        t = {"name": _text(path, f["name"], "name", TOPIC_NAME)}
        t["id"] = topic_id(t["name"])
        if t["id"] in seen:
            _fail(path, f["name"], "topic '%s' has the identifier '%s' of line %d's topic too" % (t["name"], t["id"], seen[t["id"]]))
        seen[t["id"]] = f["name"].start_mark.line + 1
        t["type"] = _text(path, f["type"], "type", IDENTIFIER)
        if types is not None and t["type"] not in types:
            _fail(path, f["type"], "type '%s' is not a message in idl/msg (known: %s)" % (t["type"], ", ".join(sorted(types))))
        t["layer"] = _text(path, f["layer"], "layer", WORD) if "layer" in f else None
        t["qos"] = _text(path, f["qos"], "qos", WORD)
        t["from"] = _text(path, f["from"], "from", WORD)
        t["to"] = [_text(path, n, "to", WORD) for n in _sequence(path, f["to"], "to")]
        t["rate"] = _text(path, f["rate"], "rate")
        t["description"] = _text(path, f["description"], "description")
        out.append(t)
    return out


def load_paper(path):
    """The paper's numbers: {"comparison": {"tau", "runs", "algorithms":
    {algorithm: {sub-environment: (mean, std)}}}, "learning_speed":
    [{"tau", "e2": {sub-environment: e2}}]}, in file order."""
    top = _mapping(path, _compose(path), "the file", required=("comparison", "learning_speed"))
    c = _mapping(path, top["comparison"], "comparison", required=("tau", "runs", "algorithms"))
    algorithms = {}
    _mapping(path, c["algorithms"], "comparison.algorithms", required=None)
    for key, envs in c["algorithms"].value:
        alg = _text(path, key, "an algorithm", WORD)
        row = {}
        for env, pair in _mapping(path, envs, "algorithm " + alg, required=None).items():
            values = _sequence(path, pair, "%s %s" % (alg, env))
            if len(values) != 2:
                _fail(path, pair, "%s %s: expected [mean, std]" % (alg, env))
            row[env] = (_number(path, values[0], "mean"), _number(path, values[1], "std"))
        algorithms[alg] = row
    comparison = {"tau": _number(path, c["tau"], "tau"), "runs": _count(path, c["runs"], "runs"), "algorithms": algorithms}
    speeds = []
    for node in _sequence(path, top["learning_speed"], "learning_speed"):
        f = _mapping(path, node, "a learning speed", required=("tau", "e2"))
        e2 = {env: _number(path, v, "e2 " + env) for env, v in _mapping(path, f["e2"], "e2", required=None).items()}
        speeds.append({"tau": _number(path, f["tau"], "tau"), "e2": e2})
    return {"comparison": comparison, "learning_speed": speeds}


def markdown_topics(topics):
    """The README's topic table."""
    out = ["| topic | type | from -> to | QoS profile | rate | carries |", "|---|---|---|---|---|---|"]
    for t in topics:
        kind = t["type"] + (" (layer %s)" % t["layer"] if t["layer"] else "")
        out.append("| `%s` | %s | %s -> %s | `%s` | %s | %s |" % (t["name"], kind, t["from"], ", ".join(t["to"]), t["qos"],
                                                              t["rate"], t["description"]))
    return "\n".join(out) + "\n"


def _cpp_string(s):
    return '"' + s.replace("\\", "\\\\").replace('"', '\\"') + '"'


def _cpp_double(v):
    return repr(float(v))  # the shortest text that reads back as the same double


def topics_header(topics, source):
    out = ["// Generated from %s by bridge/codegen/mosaic_tables.py. Do not edit." % source,
           "// The topics of one run, by name relative to the run's namespace", "// (rt/<namespace>/<name> on the wire).",
           "#pragma once", "", "namespace mosaic::topics {", ""]
    for t in topics:
        kind = t["type"] + (" (layer %s)" % t["layer"] if t["layer"] else "")
        out.append("/// %s, %s -> %s, QoS profile %s: %s." % (kind, t["from"], ", ".join(t["to"]), t["qos"], t["description"]))
        out.append("inline constexpr const char* %s = %s;" % (t["id"], _cpp_string(t["name"])))
    out += ["", "}  // namespace mosaic::topics", ""]
    return "\n".join(out)


def paper_header(paper, source):
    c = paper["comparison"]
    out = ["// Generated from %s by bridge/codegen/mosaic_tables.py. Do not edit." % source,
           "// The paper's reference numbers (Section 3).", "#pragma once", "", "namespace mosaic::paper {", "",
           "/// Section 3.3 and Figures 4b, 6: the maximum cumulative reward per trial of one",
           "/// algorithm in one sub-environment, mean and std over comparison_runs runs at comparison_tau [s].",
           "struct Comparison {", "  const char* algorithm;", "  const char* sub_environment;", "  double mean, std;", "};",
           "inline constexpr double comparison_tau = %s;" % _cpp_double(c["tau"]),
           "inline constexpr int comparison_runs = %d;" % c["runs"], "inline constexpr Comparison comparison[] = {"]
    for alg, row in c["algorithms"].items():
        for env, (mean, std) in row.items():
            out.append("    {%s, %s, %s, %s}," % (_cpp_string(alg), _cpp_string(env), _cpp_double(mean), _cpp_double(std)))
    out += ["};", "", "/// Section 3.4: MOSAIC-MR's learning speed e2 in one sub-environment at time constant tau [s].",
            "struct LearningSpeed {", "  double tau;", "  const char* sub_environment;", "  double e2;", "};",
            "inline constexpr LearningSpeed learning_speed[] = {"]
    for s in paper["learning_speed"]:
        for env, e2 in s["e2"].items():
            out.append("    {%s, %s, %s}," % (_cpp_double(s["tau"]), _cpp_string(env), _cpp_double(e2)))
    out += ["};", "", "}  // namespace mosaic::paper", ""]
    return "\n".join(out)


def write_if_changed(path, text):
    """Beside the final name, then renamed; untouched when equal (no rebuild)."""
    os.makedirs(os.path.dirname(path), exist_ok=True)
    if os.path.exists(path) and open(path, encoding="utf-8").read() == text:
        return
    tmp = path + ".tmp"
    with open(tmp, "w", encoding="utf-8") as f:
        f.write(text)
    os.replace(tmp, path)


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("table", choices=["topics", "paper"])
    ap.add_argument("file", help="idl/topics.yaml or launch_scripts/paper_numbers.yaml")
    ap.add_argument("--out", required=True, help="include root: writes <out>/mosaic/<table>.hpp")
    ap.add_argument("--types", nargs="*", help="topics: the message types a topic may have (idl/msg)")
    ap.add_argument("--source", help="the file's name in the header's first line (default: as given)")
    a = ap.parse_args(argv)
    source = a.source or a.file
    try:
        if a.table == "topics":
            text = topics_header(load_topics(a.file, set(a.types) if a.types is not None else None), source)
            name = "topics.hpp"
        else:
            text = paper_header(load_paper(a.file), source)
            name = "paper_numbers.hpp"
    except TableError as e:
        print("mosaic_tables: %s" % e, file=sys.stderr)
        return 2
    write_if_changed(os.path.join(a.out, "mosaic", name), text)
    return 0


if __name__ == "__main__":
    sys.exit(main())
