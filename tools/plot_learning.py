#!/usr/bin/env python3
"""Learning curves from sweep runs (the paper's Fig. 6): one figure per environment, one small
panel per variant on shared axes. Each panel draws the variant's mean over seeds of eval.csv's
mean_return against the step, with its 95% confidence interval of the mean (Student's t over the
seeds), and the reference variant (the first drawn: td3_ori when present) in grey behind it, so
every variant reads against the same baseline. Runs are found as a sweep lays them out:
RUNS/<env>/<variant>/seed<k>/.

    /usr/bin/python3 tools/plot_learning.py runs/sweeps/table2 --out reports
    /usr/bin/python3 tools/plot_learning.py runs/sweeps/reduced --name table1 \
        --variants td3_ori,bfp24,bfp20,bfp16,bfp12,bfp11,bfp10
    (python3-matplotlib: tools/setup.sh --report)

Writes OUT/<name>_<env>.png and .svg (name: "learning" unless given); prints each file. Exit 2 on
bad input.
"""
import argparse
import csv
import math
import pathlib
import sys

from plotting import mean_ci, pyplot


def read_curves(runs, variants=None):
    """{env: {variant: [(steps, returns) per seed]}} from every eval.csv in the sweep layout, of
    the given variants only when a list is given."""
    curves = {}
    for eval_csv in sorted(runs.glob("*/*/seed*/eval.csv")):
        seed_dir = eval_csv.parent
        variant, env = seed_dir.parent.name, seed_dir.parent.parent.name
        if variants is not None and variant not in variants:
            continue
        steps, returns = [], []
        with eval_csv.open() as f:
            for row in csv.DictReader(f):
                steps.append(int(row["step"]))
                returns.append(float(row["mean_return"]))
        if steps:
            curves.setdefault(env, {}).setdefault(variant, []).append((steps, returns))
    return curves


def mean_interval(seeds):
    """(steps, mean, low, high) over the steps every seed has reached: the mean over seeds and
    its 95% t interval (none with one seed: low = high = mean)."""
    n = min(len(s) for s, _ in seeds)
    steps = seeds[0][0][:n]
    mean, low, high = [], [], []
    for values in zip(*[r[:n] for _, r in seeds]):
        m, lo, hi = mean_ci(values)
        mean.append(m)
        low.append(lo)
        high.append(hi)
    return steps, mean, low, high


def variant_order(found, variants):
    """The variants to draw: --variants' order, else td3_ori first and the rest by name."""
    if variants:
        return [v for v in variants if v in found]
    return sorted(found, key=lambda v: (v != "td3_ori", v))


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("runs", type=pathlib.Path, help="directory of sweep runs")
    parser.add_argument("--out", type=pathlib.Path, default=pathlib.Path("reports"))
    parser.add_argument("--variants", help="comma-separated variants to draw, in this order "
                        "(default: every variant found)")
    parser.add_argument("--name", default="learning", help="file name prefix")
    args = parser.parse_args()
    variants = args.variants.split(",") if args.variants else None
    if not args.runs.is_dir():
        print(f"plot_learning: error: '{args.runs}' is not a directory of runs", file=sys.stderr)
        return 2
    plt = pyplot("plot_learning")
    if plt is None:
        return 2
    curves = read_curves(args.runs, variants)
    if not curves:
        which = f" of variants {args.variants}" if variants else ""
        print(f"plot_learning: error: no <env>/<variant>/seed<k>/eval.csv{which} under "
              f"'{args.runs}'", file=sys.stderr)
        return 2
    args.out.mkdir(parents=True, exist_ok=True)
    for env, found in sorted(curves.items()):
        order = variant_order(found, variants)
        cols = min(4, len(order))
        rows = math.ceil(len(order) / cols)
        fig, axes = plt.subplots(rows, cols, figsize=(3.2 * cols, 2.6 * rows + 0.7), sharex=True,
                                 sharey=True, squeeze=False)
        reference = order[0]
        ref = mean_interval(found[reference])
        for k, variant in enumerate(order):
            ax = axes[k // cols][k % cols]
            seeds = found[variant]
            steps, mean, low, high = mean_interval(seeds)
            if variant != reference:
                ax.plot(ref[0], ref[1], color="0.6", linewidth=1, label=f"{reference} (mean)")
            line, = ax.plot(steps, mean, color="C0", label="mean")
            if len(seeds) > 1:
                ax.fill_between(steps, low, high, color=line.get_color(), alpha=0.25,
                                linewidth=0, label="95% CI of the mean")
            ax.set_title(f"{variant}: {len(seeds)} seed{'s' if len(seeds) != 1 else ''}",
                         fontsize="medium")
            ax.grid(alpha=0.3)
            if k % cols == 0:
                ax.set_ylabel("evaluation return")
            if k // cols == rows - 1 or k + cols >= len(order):
                ax.set_xlabel("environment step")
                ax.xaxis.set_tick_params(labelbottom=True)
            if k == min(1, len(order) - 1):
                ax.legend(fontsize="x-small", loc="lower right")
        for k in range(len(order), rows * cols):
            axes[k // cols][k % cols].set_visible(False)
        fig.suptitle(f"{env}: evaluation return by variant (mean over seeds; band: 95% CI of the "
                     f"mean; grey: {reference})", fontsize="medium")
        fig.tight_layout()
        for ext in ("png", "svg"):
            path = args.out / f"{args.name}_{env}.{ext}"
            fig.savefig(path, dpi=120)
            print(f"wrote {path}")
        plt.close(fig)
    return 0


if __name__ == "__main__":
    sys.exit(main())
