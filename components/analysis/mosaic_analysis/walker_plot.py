"""Figures 10 and 11 of Section 4 from a `mosaic run walker` folder.

  figure10.png   (a) leg angles over time, solid while a leg stands, dashed
                 while it swings; (b) lambda_c of every RL module over time
                 (darker = higher), with the landings marked (left grey, right black)
  figure11.png   the theta_L - theta_R trajectory, each point marked by the
                 forward module (marker shape) and reward module (colour) with
                 the highest responsibility
  report.md      the summary against the issue's targets and the figures

The trajectory is trajectory.csv's first seed unless --seed names another.
"""
import csv
import json
import math
from pathlib import Path

from .results import save_png as _save, write_atomic

# One marker per forward module (20 in the paper's walker), distinct up to 20.
MARKERS = ["o", "D", "x", "s", "^", "v", "<", ">", "P", "*", "h", "H", "p", "d", "1", "2", "3", "4", "+", "X"]


def is_walker_folder(folder) -> bool:
    p = Path(folder) / "summary.json"
    try:
        return json.loads(p.read_text()).get("task") == "walker"
    except (OSError, ValueError):
        return False


def read_trajectory(folder: Path, seed=None):
    """Rows of trajectory.csv for one seed, as dicts of floats (contact as text)."""
    path = folder / "trajectory.csv"
    with open(path, newline="") as f:
        reader = csv.DictReader(f)
        rows = list(reader)
        fields = reader.fieldnames or []
    if not rows:
        raise ValueError("%s has no rows" % path)
    if seed is None:
        seed = rows[0]["seed"]
    rows = [r for r in rows if r["seed"] == str(seed)]
    if not rows:
        raise ValueError("%s has no rows for seed %s" % (path, seed))
    modules = [f[len("lambda_c_"):] for f in fields if f.startswith("lambda_c_")]
    return rows, modules


def figure10(plt, rows, modules, path, title):
    t = [float(r["time"]) for r in rows]
    fig, (a, b) = plt.subplots(2, 1, figsize=(9, 7), sharex=True, gridspec_kw={"height_ratios": [1, 1.6]})
    deg = 180.0 / math.pi
    for leg, col, colour in (("left", "theta_L", "0.55"), ("right", "theta_R", "black")):
        y = [float(r[col]) * deg for r in rows]
        stance = [r["contact"] == leg for r in rows]
        a.plot(t, [v if s else math.nan for v, s in zip(y, stance)], "-", color=colour, label="%s (stance)" % leg)
        a.plot(t, [v if not s else math.nan for v, s in zip(y, stance)], "--", color=colour, label="%s (swing)" % leg)
    a.set_ylabel("leg angle [deg]")
    a.legend(fontsize=7, ncol=4)
    a.set_title(title)
    lam = [[float(r["lambda_c_" + m]) for r in rows] for m in modules]
    if t:
        dt = t[1] - t[0] if len(t) > 1 else 0.01
        b.imshow(lam, aspect="auto", cmap="Greys", vmin=0, vmax=1, interpolation="nearest",
                 extent=[t[0], t[-1] + dt, len(modules) - 0.5, -0.5])
    b.set_yticks(range(len(modules)))
    b.set_yticklabels(modules, fontsize=5)
    b.set_ylabel("RL module (forward-reward)")
    b.set_xlabel("time [s]")
    for r in rows:
        if r["heel_strike"] == "1":
            # The leg that landed is the next row's stance leg; the row marks the step it happened in.
            landed_left = r["contact"] != "left"
            b.axvline(float(r["time"]), color="0.55" if landed_left else "black", ls=":", lw=0.8)
            a.axvline(float(r["time"]), color="0.55" if landed_left else "black", ls=":", lw=0.5)
    fig.tight_layout()
    _save(fig, path)
    plt.close(fig)


def figure11(plt, rows, path, title):
    deg = 180.0 / math.pi
    fig, ax = plt.subplots(figsize=(6, 6))
    groups = {}
    for r in rows:
        key = (int(r["top_forward"]), int(r["top_reward"]))
        groups.setdefault(key, ([], []))
        groups[key][0].append(float(r["theta_L"]) * deg)
        groups[key][1].append(float(r["theta_R"]) * deg)
    ax.plot([float(r["theta_L"]) * deg for r in rows], [float(r["theta_R"]) * deg for r in rows], "-", color="0.85", lw=0.8)
    for (fwd, rew), (x, y) in sorted(groups.items()):
        ax.scatter(x, y, s=12, marker=MARKERS[(fwd - 1) % len(MARKERS)], color="0.6" if rew == 1 else "black",
                   label="f%d, reward %s" % (fwd, "I" if rew == 1 else "II"))
    for r in rows:
        if r["heel_strike"] == "1":
            ax.scatter([float(r["theta_L"]) * deg], [float(r["theta_R"]) * deg], s=160, facecolors="none",
                       edgecolors="0.4" if r["contact"] != "left" else "black")
    ax.set_xlabel("theta_L [deg]")
    ax.set_ylabel("theta_R [deg]")
    ax.set_title(title)
    ax.legend(fontsize=6, loc="best")
    fig.tight_layout()
    _save(fig, path)
    plt.close(fig)


TARGETS = [
    ("min_steps", ">= 20 steps in every trial", lambda v: v is not None and v >= 20),
    ("falls", "0 falls", lambda v: v == 0),
    ("stride_cv_max", "stride CV < 0.05 in every trial", lambda v: v is not None and v < 0.05),
    ("rl_modules_used_95", "< 10 of 40 RL modules carry 95%", lambda v: v is not None and v < 10),
]


def report(summary, images) -> str:
    out = ["# Walker run (Section 4)", "", "| measure | value | target | met |", "|---|---|---|---|"]
    for key, target, ok in TARGETS:
        v = summary.get(key)
        out.append("| %s | %s | %s | %s |" % (key, v, target, "yes" if ok(v) else "**no**"))
    for key in ("seeds", "trials", "mean_steps", "stride_cv", "rl_modules_used_95_left_swing",
                "rl_modules_used_95_right_swing", "top_switch_near_contact"):
        out.append("| %s | %s | | |" % (key, summary.get(key)))
    out.append("")
    for name, caption in images:
        out += ["### " + caption, "", "![%s](%s)" % (caption, name), ""]
    return "\n".join(out)


def run(plt, folder: Path, dest: Path, seed, out) -> int:
    summary = json.loads((folder / "summary.json").read_text())
    try:
        rows, modules = read_trajectory(folder, seed)
    except (OSError, ValueError, KeyError) as e:
        print("mosaic_analysis: %s" % e, file=out)
        return 2
    label = rows[0]["seed"]
    figure10(plt, rows, modules, dest / "figure10.png", "Figure 10: walker, seed %s" % label)
    figure11(plt, rows, dest / "figure11.png", "Figure 11: trajectory and module pairs, seed %s" % label)
    images = [("figure10.png", "Figure 10: leg angles and RL module responsibility (seed %s)" % label),
              ("figure11.png", "Figure 11: theta_L - theta_R trajectory with the module pair in charge (seed %s)" % label)]
    write_atomic(dest / "report.md", report(summary, images))
    print("plot: wrote 2 figures and report.md into %s" % dest, file=out)
    return 0
