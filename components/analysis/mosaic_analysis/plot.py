"""`plot`: the paper's Section 3 figures and report.md from a results folder.

Given one run folder or a --study folder (one sub-folder per algorithm and tau)
it writes, into --out (default: the folder itself):
  figure3.png          reward and forward fits with their responsibilities (modules.json)
  figure4a.png         mean lambda_c per block and RL module (MOSAIC-MR, tau = 1), a heat map
  figure4b.png         learning curves, mean +- std over seeds (MOSAIC-MR, tau = 1)
  figure5.png          squared TD error per block and RL module (one seed), a panel per sub-environment
  figure6a.png / 6b    learning curves of flat RL / MMRL
  figure7a.png / 7b    heat map and learning curves at tau = 0.5
  figure8.png          value function of the RL module in charge of purple and of
                       blue at their comparison blocks, over (theta, theta_dot), with
                       the block's last trajectory and its end point; top row
                       tau = 0.5, bottom row tau = 1 (figure8.json, written by the
                       library runner mosaic_pendulum)
  report.md            the images, the comparison table against the paper, the
                       learning-speed fits and the module assignment; with an
                       optimal reference (`mosaic reference pendulum`: --reference
                       FILE, else FOLDER/../reference/reference.json) also each
                       run's comparison-block means as fractions of the optimum
A walker folder (summary.json "task": "walker") gets Figures 10 and 11
instead (walker_plot.py).
A single run gets the figures its data allow, named after its algorithm.
Every file is written beside its final name and renamed into place.
"""
import json
import math
from pathlib import Path

from . import paper, results, walker_plot
from .results import SUB_ENVIRONMENTS, write_atomic

NAMES = {"mosaic-mr": "MOSAIC-MR", "flat": "flat RL", "mmrl": "MMRL"}


def _pyplot():
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt


_save = results.save_png


def _mean_std(values):
    n = len(values)
    if n == 0:
        return math.nan, math.nan
    m = sum(values) / n
    return m, math.sqrt(sum((v - m) ** 2 for v in values) / n)


def _title(run):
    return "%s, tau = %s s" % (NAMES.get(run.summary.get("algorithm"), run.summary.get("algorithm")), run.summary.get("tau"))


def learning_curves(plt, run, path, title):
    """Figure 4b / 6 / 7b: mean +- std over seeds of the block's mean cumulative reward."""
    fig, ax = plt.subplots(figsize=(9, 4))
    for env in SUB_ENVIRONMENTS:
        per_block = {}
        for row in run.blocks:
            if row["sub_environment"] == env:
                per_block.setdefault(int(row["block"]), []).append(float(row["mean_cumulative_reward"]))
        blocks = sorted(per_block)
        stats = [_mean_std(per_block[b]) for b in blocks]
        ax.errorbar(blocks, [s[0] for s in stats], yerr=[s[1] for s in stats], color=env, marker="o", ms=3,
                    lw=1, capsize=2, label=env)
    ax.set(title=title, xlabel="block", ylabel="cumulative reward per trial (10 s)")
    ax.legend(title="sub-environment", loc="lower right")
    ax.grid(alpha=0.3)
    _save(fig, path)
    plt.close(fig)


def responsibility_map(plt, run, path, title, seed):
    """Figure 4a / 7a: mean lambda_c per block (columns) and RL module (rows) of one seed."""
    rows = [r for r in run.blocks if int(r["seed"]) == seed]
    if not rows:
        return False
    letters = run.module_letters
    blocks = [int(r["block"]) for r in rows]
    data = [[float(r["lambda_c_" + k]) for r in rows] for k in letters]
    fig, (strip, ax) = plt.subplots(2, 1, figsize=(10, 2.6 + 0.35 * len(letters)), sharex=True,
                                    gridspec_kw={"height_ratios": [1, 2 + len(letters)]})
    from matplotlib.colors import ListedColormap

    envs = [SUB_ENVIRONMENTS.index(r["sub_environment"]) for r in rows]
    strip.imshow([envs], aspect="auto", cmap=ListedColormap(SUB_ENVIRONMENTS), vmin=0, vmax=3,
                 extent=(blocks[0] - 0.5, blocks[-1] + 0.5, 0, 1))
    strip.set_yticks([])
    strip.set_ylabel("env", rotation=0, ha="right", va="center")
    strip.set_title(title)
    im = ax.imshow(data, aspect="auto", cmap="Greys", vmin=0, vmax=1, interpolation="nearest",
                   extent=(blocks[0] - 0.5, blocks[-1] + 0.5, len(letters) - 0.5, -0.5))
    ax.set_yticks(range(len(letters)), ["RL module " + k for k in letters])
    ax.set_xlabel("block (colour strip: the block's sub-environment)")
    fig.colorbar(im, ax=[strip, ax], label="mean lambda_c in the block")
    _save(fig, path)
    plt.close(fig)
    return True


def td_error(plt, run, path, title, seed):
    """Figure 5: mean squared TD error per block of every RL module, one panel per
    sub-environment, for one seed (module letters mean different things in
    different seeds, as in Figure 4a)."""
    fig, axes = plt.subplots(2, 2, figsize=(10, 6), sharex=True)
    rows = [r for r in run.blocks if int(r["seed"]) == seed]
    for ax, env in zip(axes.flat, SUB_ENVIRONMENTS):
        mine = [r for r in rows if r["sub_environment"] == env]
        for k in run.module_letters:
            ax.plot([int(r["block"]) for r in mine], [float(r["td2_" + k]) for r in mine], marker=".", lw=1, label="module " + k)
        ax.set(title=env, xlabel="block", ylabel="mean squared TD error")
        ax.set_yscale("log")
        ax.grid(alpha=0.3)
    axes.flat[0].legend(fontsize=8)
    fig.suptitle(title)
    fig.tight_layout()
    _save(fig, path)
    plt.close(fig)


def figure3(plt, run, path, seed):
    """Figure 3: (a) reward modules against R_l, R_r; (b) their mean responsibility per reward
    function; (c) forward modules against F_nowind, F_wind (theta_ddot at theta_dot = 0, T = 0);
    (d) their mean responsibility per dynamics. A module's curve is drawn where its spatial
    responsibility (Eq 6 / 16) is above 0.2."""
    seeds = (run.modules or {}).get("seeds", [])
    entry = next((s for s in seeds if s.get("seed") == seed), seeds[0] if seeds else None)
    if not entry or "curves" not in entry:
        return False
    c = entry["curves"]
    th = c["theta"]
    fig, axes = plt.subplots(2, 2, figsize=(11, 7), gridspec_kw={"height_ratios": [3, 1]})

    def panel(ax, truths, curves, spatial, names, ylabel, title):
        for label, key, style in truths:
            ax.plot(th, c[key], style, color="0.6", lw=2, label=label)
        for name, ys, w in zip(names, curves, spatial):
            ax.plot(th, [y if wi > 0.2 else math.nan for y, wi in zip(ys, w)], lw=1.5, label=name)
        ax.set(title=title, xlabel="theta [rad]", ylabel=ylabel, xlim=(-math.pi, math.pi))
        ax.legend(fontsize=8, ncol=2)
        ax.grid(alpha=0.3)

    rnames = [m["name"] for m in entry["reward_modules"]]
    fnames = [m["name"] for m in entry["forward_modules"]]
    panel(axes[0][0], [("R_l", "R_l", "--"), ("R_r", "R_r", ":")], c["reward_modules"], c["reward_spatial"], rnames,
          "reward (T = 0)", "(a) reward modules (Eq 33)")
    panel(axes[0][1], [("F_nowind", "F_nowind", "--"), ("F_wind", "F_wind", ":")], c["forward_theta_ddot"],
          c["forward_spatial"], fnames, "theta_ddot [rad/s^2] (theta_dot = 0, T = 0)", "(c) forward modules (Eq 34)")

    def heat(ax, modules, keys, title):
        data = [[m["mean_responsibility"][k] for m in modules] for k in keys]
        im = ax.imshow(data, cmap="Greys", vmin=0, vmax=1, aspect="auto")
        ax.set_xticks(range(len(modules)), [m["name"] for m in modules])
        ax.set_yticks(range(len(keys)), keys)
        for i, row in enumerate(data):
            for j, v in enumerate(row):
                ax.text(j, i, "%.2f" % v, ha="center", va="center", color="white" if v > 0.5 else "black", fontsize=8)
        ax.set_title(title)
        fig.colorbar(im, ax=ax, label="mean responsibility")

    heat(axes[1][0], entry["reward_modules"], ["R_l", "R_r"], "(b) reward responsibility per reward function")
    heat(axes[1][1], entry["forward_modules"], ["F_nowind", "F_wind"], "(d) forward responsibility per dynamics")
    fig.suptitle("Pretrained reward and forward modules (seed %d, %d samples)" % (entry["seed"], entry.get("samples", 0)))
    fig.tight_layout()
    _save(fig, path)
    plt.close(fig)
    return True


def _panels(run, seed):
    path = run.folder / "figure8.json"
    if not path.exists():
        return None
    for entry in json.loads(path.read_text()).get("seeds", []):
        if entry.get("seed") == seed:
            return {p["sub_environment"]: p for p in entry.get("panels", [])}
    return None


def figure8(plt, rows, path, seed):
    """Figure 8: V_k over (theta, theta_dot) of the module in charge of purple
    and of blue at their comparison blocks, one row per run (tau), with the
    block's last trial (line) and its end point (white dot)."""
    rows = [(r, _panels(r, seed)) for r in rows if r]
    rows = [(r, p) for r, p in rows if p]
    if not rows:
        return False
    fig, axes = plt.subplots(len(rows), 2, figsize=(11, 4.2 * len(rows)), squeeze=False)
    for i, (run, panels) in enumerate(rows):
        for j, env in enumerate(("purple", "blue")):
            ax = axes[i][j]
            p = panels.get(env)
            if not p:
                ax.set_axis_off()
                continue
            im = ax.contourf(p["theta"], p["theta_dot"], p["value"], levels=30, cmap="viridis")
            fig.colorbar(im, ax=ax, label="V [reward s]")
            traj = p["trajectory"]
            if traj:
                # Break the line where theta wraps, so it does not cross the panel.
                segment = [traj[0]]
                for a, b in zip(traj, traj[1:]):
                    if abs(b[0] - a[0]) > math.pi:
                        ax.plot([q[0] for q in segment], [q[1] for q in segment], color="black", lw=1.2)
                        segment = []
                    segment.append(b)
                ax.plot([q[0] for q in segment], [q[1] for q in segment], color="black", lw=1.2)
                ax.plot(traj[0][0], traj[0][1], "k^", ms=6)
                ax.plot(traj[-1][0], traj[-1][1], "o", color="white", mec="black", ms=8)
            ax.set_title("%s, block %d: module %s (mean lambda_c %.2f), %s"
                         % (env, p["block"], p["module"], p["module_lambda"], _title(run)), fontsize=9)
            ax.set_xlabel("theta [rad]")
            ax.set_ylabel("theta_dot [rad/s]")
    fig.suptitle("Figure 8: value function of the RL module in charge, seed %d (triangle: start, white dot: end point)" % seed)
    fig.tight_layout()
    _save(fig, path)
    plt.close(fig)
    return True


def _pick(runs, algorithm, tau):
    for r in runs:
        if r.summary.get("algorithm") == algorithm and float(r.summary.get("tau", 0)) == tau:
            return r
    return None


def load_reference(folder: Path, path=None):
    """The optima of `mosaic reference pendulum` (its reference.json): from
    `path` (--reference), else FOLDER/../reference/reference.json if it exists.
    None when there is none; FileNotFoundError for a missing --reference,
    ValueError for a file without sub_environments.<name>.optimum."""
    p = Path(path) if path else Path(folder).resolve().parent / "reference" / "reference.json"
    if not p.exists():
        if path:
            raise FileNotFoundError("--reference %s: no such file" % path)
        return None
    try:
        data = json.loads(p.read_text())
        optima = {e: float(v["optimum"]) for e, v in data["sub_environments"].items()}
    except (ValueError, KeyError, TypeError, AttributeError) as e:
        raise ValueError("%s: not a reference.json of `mosaic reference pendulum` (%s: %s)" % (p, type(e).__name__, e))
    if not optima or any(not math.isfinite(v) or v <= 0 for v in optima.values()):
        raise ValueError("%s: the optima must be positive numbers" % p)
    return {"path": p, "optima": optima, "converged": data.get("converged") is True}


def reference_table(runs, reference) -> list:
    """Each run's comparison-block means over the optimal reference's optima."""
    optima = reference["optima"]
    envs = [e for e in SUB_ENVIRONMENTS if e in optima]
    out = ["## Comparison-block means as a fraction of the optimum", "",
           "Optimal expected cumulative reward per trial from `%s` (dynamic programming on the plant's own step%s): %s."
           % (reference["path"], "" if reference["converged"] else "; NOT converged",
              ", ".join("%s %.3f" % (e, optima[e]) for e in envs)), "",
           "| run | " + " | ".join(envs) + " |", "|---|" + "---|" * len(envs)]
    for r in runs:
        means = r.summary.get("sub_environments", {})
        cells = ["%.3f" % (means[e]["mean"] / optima[e]) if e in means else "-" for e in envs]
        out.append("| %s | %s |" % (_title(r), " | ".join(cells)))
    return out


def report(runs, images, folder: Path, reference=None) -> str:
    out = ["# mosaic-mr pendulum results", "", "Source: `%s`" % folder, ""]
    out += ["## Cumulative reward at the comparison blocks (mean +- std over seeds)", "",
            "| run | seeds | " + " | ".join(SUB_ENVIRONMENTS) + " |", "|---|---|" + "---|" * len(SUB_ENVIRONMENTS)]
    for r in runs:
        envs = r.summary.get("sub_environments", {})
        cells = ["%.2f +- %.2f" % (envs[e]["mean"], envs[e]["std"]) if e in envs else "-" for e in SUB_ENVIRONMENTS]
        out.append("| %s | %s | %s |" % (_title(r), r.summary.get("seeds"), " | ".join(cells)))
    for alg, vals in paper.COMPARISON.items():  # Section 3.3 (launch_scripts/paper_numbers.yaml)
        out.append("| paper: %s, tau = %g s | %d | %s |" % (NAMES.get(alg, alg), paper.COMPARISON_TAU, paper.COMPARISON_RUNS,
                                                          " | ".join("%.2f +- %.2f" % vals[e] if e in vals else "-" for e in SUB_ENVIRONMENTS)))
    if reference:
        out += [""] + reference_table(runs, reference)
    out += ["", "## Learning speed: fit of the first part's learning curve", "",
            "| run | sub-environment | e1 | e2 | e3 | rmse |", "|---|---|---|---|---|---|"]
    for r in runs:
        for e in SUB_ENVIRONMENTS:
            f = r.summary.get("sub_environments", {}).get(e, {}).get("part1_fit")
            if f:
                out.append("| %s | %s | %.3g | %.3g | %.3g | %.3g |" % (_title(r), e, f["e1"], f["e2"], f["e3"], f["rmse"]))
    out += ["", "## RL module in charge at the comparison blocks", "",
            "| run | " + " | ".join(SUB_ENVIRONMENTS) + " | modules used |", "|---|" + "---|" * (len(SUB_ENVIRONMENTS) + 1)]
    for r in runs:
        envs = r.summary.get("sub_environments", {})
        cells = ["%s (%.2f)" % (envs[e]["rl_module"], envs[e]["rl_module_lambda"]) if e in envs else "-" for e in SUB_ENVIRONMENTS]
        out.append("| %s | %s | %s |" % (_title(r), " | ".join(cells), r.summary.get("rl_modules_used", "-")))
    out += ["", "## Figures", ""]
    for name, caption in images:
        out += ["### " + caption, "", "![%s](%s)" % (caption, name), ""]
    return "\n".join(out)


def run(args, out) -> int:
    try:
        plt = _pyplot()
    except ImportError:
        print("mosaic_analysis: plot needs matplotlib (pip install matplotlib; `launch_scripts/mosaic analysis` "
              "sets up a virtualenv with it)", file=out)
        return 2
    if walker_plot.is_walker_folder(args.folder):
        dest = Path(args.out) if args.out else Path(args.folder)
        dest.mkdir(parents=True, exist_ok=True)
        return walker_plot.run(plt, Path(args.folder), dest, args.seed, out)
    try:
        runs = results.find_runs(args.folder)
        reference = load_reference(Path(args.folder), getattr(args, "reference", None))
    except (FileNotFoundError, ValueError, KeyError) as e:
        print("mosaic_analysis: %s" % e, file=out)
        return 2
    dest = Path(args.out) if args.out else Path(args.folder)
    dest.mkdir(parents=True, exist_ok=True)
    images = []

    def add(name, caption):
        images.append((name, caption))

    main = _pick(runs, "mosaic-mr", 1.0) or runs[0]
    if figure3(plt, main, dest / "figure3.png", args.seed):
        add("figure3.png", "Figure 3: reward and forward modules after pretraining (%s)" % _title(main))
    if main.summary.get("algorithm") == "mosaic-mr":
        if responsibility_map(plt, main, dest / "figure4a.png", "Figure 4a: RL module responsibility, seed %d (%s)" % (args.seed, _title(main)), args.seed):
            add("figure4a.png", "Figure 4a: mean lambda_c per block and RL module")
        learning_curves(plt, main, dest / "figure4b.png", "Figure 4b: learning curves (%s)" % _title(main))
        add("figure4b.png", "Figure 4b: cumulative reward per block, mean +- std over seeds (%s)" % _title(main))
        td_error(plt, main, dest / "figure5.png", "Figure 5: squared TD error per RL module, seed %d (%s)" % (args.seed, _title(main)), args.seed)
        add("figure5.png", "Figure 5: mean squared TD error per block and RL module, seed %d (%s)" % (args.seed, _title(main)))
    for alg, name in (("flat", "figure6a.png"), ("mmrl", "figure6b.png")):
        r = _pick(runs, alg, 1.0)
        if r:
            learning_curves(plt, r, dest / name, "Figure 6%s: learning curves (%s)" % (name[7], _title(r)))
            add(name, "Figure 6%s: cumulative reward per block (%s)" % (name[7], _title(r)))
    short = _pick(runs, "mosaic-mr", 0.5)
    if short:
        if responsibility_map(plt, short, dest / "figure7a.png", "Figure 7a: RL module responsibility, seed %d (%s)" % (args.seed, _title(short)), args.seed):
            add("figure7a.png", "Figure 7a: mean lambda_c per block and RL module (tau = 0.5 s)")
        learning_curves(plt, short, dest / "figure7b.png", "Figure 7b: learning curves (%s)" % _title(short))
        add("figure7b.png", "Figure 7b: cumulative reward per block (tau = 0.5 s)")
    long_run = main if main.summary.get("algorithm") == "mosaic-mr" else None
    if figure8(plt, [short, long_run], dest / "figure8.png", args.seed):
        add("figure8.png", "Figure 8: value function of the RL module in charge of purple and of blue, with a trajectory and its end point, seed %d" % args.seed)
    if main is runs[0] and main.summary.get("algorithm") != "mosaic-mr":  # a lone baseline run
        learning_curves(plt, main, dest / "learning_curves.png", "Learning curves (%s)" % _title(main))
        add("learning_curves.png", "Cumulative reward per block (%s)" % _title(main))
    write_atomic(dest / "report.md", report(runs, images, Path(args.folder), reference))
    print("plot: wrote %d figures and report.md into %s" % (len(images), dest), file=out)
    return 0
