#!/usr/bin/env python3
"""The paper's Fig. 6: Hopper learning curves of fp32 TD3 (TD3-ori, the golden agent: the CPU and
GPU stand-in) and TD3lite (BFP12-TS1), from sweep runs, over training episodes and over time.

    /usr/bin/python3 tools/plot_fig6.py docs/results/b100k --table3 reports/table3.csv --out reports
    (python3-matplotlib: tools/setup.sh --report; table3.csv: `td3sim report --out reports`)

Left: the evaluation return (mean over seeds, band: its 95% confidence interval) against the training
episodes completed (metrics.csv), each seed's curve interpolated onto a common episode grid up
to the episodes every seed has reached. Right: the same mean against time, where a run's time at
step s is s / FIPS (every step one full iteration, the random start steps included, alike for
every curve): TD3lite at its modelled FIPS on the U50 (table3.csv's td3lite row), and TD3-ori at
the paper's CPU and GPU FIPS (Table III) and, when the report timed it (`td3sim report
--cpu-iterations N`), at this CPU's measured FIPS (the fp32 golden agent per CPU second,
table3.csv's this_cpu row), labelled with when, on what and at which load it was measured (the
report's this_cpu.json beside table3.csv). Writes OUT/fig6.png and .svg; prints each file. Exit 2
on bad input.
"""
import argparse
import bisect
import csv
import json
import pathlib
import sys

from plotting import mean_ci, pyplot

CURVES = [("td3_ori", "fp32 TD3 (TD3-ori)"), ("bfp12_ts1", "TD3lite (BFP12-TS1)")]


def fail(message):
    print(f"plot_fig6: error: {message}", file=sys.stderr)
    sys.exit(2)


def read_seed(seed_dir):
    """(steps, returns, episodes completed at each evaluation) of one run."""
    steps, returns = [], []
    with (seed_dir / "eval.csv").open() as f:
        for row in csv.DictReader(f):
            steps.append(int(row["step"]))
            returns.append(float(row["mean_return"]))
    ends = []  # the step at which each training episode ended
    with (seed_dir / "metrics.csv").open() as f:
        for row in csv.DictReader(f):
            ends.append(int(row["step"]))
    episodes = [bisect.bisect_right(ends, s) for s in steps]
    return steps, returns, episodes


def interpolate(xs, ys, x):
    """ys at x, linearly between the points of the increasing xs (held flat past the ends)."""
    i = bisect.bisect_left(xs, x)
    if i == 0:
        return ys[0]
    if i == len(xs):
        return ys[-1]
    x0, x1, y0, y1 = xs[i - 1], xs[i], ys[i - 1], ys[i]
    return y0 if x1 == x0 else y0 + (y1 - y0) * (x - x0) / (x1 - x0)


def fips_of(table3):
    """{name: FIPS} from td3sim report's table3.csv: the model's td3lite and this_cpu, the
    paper's cpu and gpu."""
    fips = {}
    with open(table3) as f:
        for row in csv.DictReader(f):
            if row["row"] != "fips":
                continue
            if row["design"] in ("td3lite", "this_cpu") and row["model"]:
                fips[row["design"]] = float(row["model"])
            if row["design"] in ("cpu", "gpu") and row["paper"]:
                fips[row["design"]] = float(row["paper"])
    missing = {"td3lite", "cpu", "gpu"} - set(fips)
    if missing:
        fail(f"{table3}: no fips row for {', '.join(sorted(missing))} (allowed: the table3.csv "
             "that `td3sim report` writes)")
    return fips


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("runs", type=pathlib.Path, help="directory of sweep runs")
    parser.add_argument("--table3", type=pathlib.Path, required=True,
                        help="td3sim report's table3.csv (FIPS of the designs and baselines)")
    parser.add_argument("--env", default="hopper")
    parser.add_argument("--out", type=pathlib.Path, default=pathlib.Path("reports"))
    args = parser.parse_args()
    if not args.table3.is_file():
        fail(f"no such file: {args.table3}")
    fips = fips_of(args.table3)
    measured = "measured"
    conditions = args.table3.parent / "this_cpu.json"
    if "this_cpu" in fips and conditions.is_file():
        c = json.loads(conditions.read_text())
        measured = (f"{c['measured_at'][:10]}, {c['cpu']}, load {c['load_average']:.2f}, "
                    "per CPU second")
    runs = {}
    for variant, _ in CURVES:
        seeds = sorted((args.runs / args.env / variant).glob("seed*/eval.csv"))
        runs[variant] = [read_seed(p.parent) for p in seeds if (p.parent / "metrics.csv").is_file()]
        if not runs[variant]:
            fail(f"no {args.env}/{variant}/seed<k>/eval.csv with metrics.csv under '{args.runs}'")
    plt = pyplot("plot_fig6")
    if plt is None:
        return 2

    fig, (by_episode, by_time) = plt.subplots(1, 2, figsize=(12, 4.5))
    for variant, label in CURVES:
        seeds = runs[variant]
        last = min(e[-1] for _, _, e in seeds)
        grid = [round(last * i / 200) for i in range(201)]
        per_point = [[interpolate(e, r, x) for _, r, e in seeds] for x in grid]
        mean, low, high = zip(*[mean_ci(v) for v in per_point])
        count = f"{len(seeds)} seed" + ("s" if len(seeds) > 1 else "")
        line, = by_episode.plot(grid, mean, label=f"{label} ({count})")
        if len(seeds) > 1:
            by_episode.fill_between(grid, low, high, color=line.get_color(), alpha=0.2,
                                    linewidth=0)
        # Over time: the evaluation steps every seed reached (after step 0: a log axis), at each
        # platform's FIPS.
        n = min(len(s) for s, _, _ in seeds)
        points = [i for i in range(n) if seeds[0][0][i] > 0]
        steps = [seeds[0][0][i] for i in points]
        mean_by_step = [sum(r[i] for _, r, _ in seeds) / len(seeds) for i in points]
        platforms = ([("td3lite", "TD3lite, U50 (modelled)")] if variant == "bfp12_ts1" else
                     [("this_cpu", f"fp32, this CPU ({measured})"),
                      ("cpu", "fp32, the paper's CPU"), ("gpu", "fp32, the paper's GPU")])
        for key, name in platforms:
            if key not in fips:  # this CPU, when the report did not time it
                continue
            hours = [s / fips[key] / 3600 for s in steps]
            by_time.plot(hours, mean_by_step, label=f"{name}: {fips[key]:,.0f} FIPS",
                         linestyle="-" if key in ("td3lite", "this_cpu") else "--")
    by_episode.set_title(f"{args.env}: return over training episodes (band: 95% CI of the mean)")
    by_episode.set_xlabel("training episodes")
    by_episode.set_ylabel("mean return of the evaluation episodes")
    by_time.set_title(f"{args.env}: return over time (mean over seeds)")
    by_time.set_xlabel("time (hours) = steps / FIPS")
    by_time.set_ylabel("mean return of the evaluation episodes")
    by_time.set_xscale("log")
    for ax in (by_episode, by_time):
        ax.grid(alpha=0.3)
        ax.legend(fontsize="small")
    fig.tight_layout()
    args.out.mkdir(parents=True, exist_ok=True)
    for ext in ("png", "svg"):
        path = args.out / f"fig6.{ext}"
        fig.savefig(path, dpi=120)
        print(f"wrote {path}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
