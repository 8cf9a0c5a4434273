#!/usr/bin/env python3
"""Power analysis for Tables I and II's learning budget (issue 15), from a measured pilot.

Reads a pilot sweep's eval.csv files (TD3-ori, several seeds per robot) and a table of measured
training rates, and writes, for every budget the pilot covers:

* the seed spread (mean, sd, coefficient of variation) of the paper's learning performance (the
  maximum over evaluations of the mean evaluation return, the TD3 paper's metric) and of the final
  performance (the mean of the last evaluations);
* for each of the paper's learning claims, the power with which td3sim's verdict rule would see
  the claimed change at n seeds, and the seeds that 80% power needs;
* the wall time of the sweep at that budget.

The verdict rule (the one `td3sim report` applies): a variant's change against TD3-ori, averaged
over the robots, agrees with the paper when its 95% confidence interval lies wholly on the
paper's side of zero. Its standard error is modelled by the delta method: on robot r, with n seeds
per arm and the variant's coefficient of variation equal to TD3-ori's there,
  se_r = (1 + d) * cv_r * sqrt(2 / n),   se = sqrt(sum_r se_r^2) / R,
and the power is Phi(|d| / se - 1.96). The pilot's cv is itself an estimate from few seeds, and a
bootstrap interval over 5 seeds is narrower than a t interval, so the seed counts are lower
bounds; the document says so.

  tools/power_analysis.py docs/results/pilot docs/results/power/rates.csv \
      > docs/results/power/README.md
"""

import csv
import math
import pathlib
import statistics
import sys

# The paper's learning claims tested (Tables I and II): variant and kind ("large": to be
# detected, "small": to be bounded). Each claim's size is the paper's change against TD3-ori
# averaged over the robots the pilot covers, the average `td3sim report` compares against, read
# from configs/paper/tables.yaml.
CLAIMS = [
    ("table1", "bfp24", "small"),
    ("table1", "bfp12", "large"),
    ("table1", "bfp11", "large"),
    ("table1", "bfp10", "large"),
    ("table2", "ts1", "small"),
    ("table2", "bfp12_ts1", "small"),
    ("table2", "bfp12_ts2", "large"),
    ("table2", "bfp12_hs1_300", "large"),
]
LABELS = {"bfp24": "BFP24", "bfp12": "BFP12", "bfp11": "BFP11", "bfp10": "BFP10", "ts1": "TS1",
          "bfp12_ts1": "BFP12-TS1 (TD3lite)", "bfp12_ts2": "BFP12-TS2",
          "bfp12_hs1_300": "BFP12-HS1 (300)"}
PAPER_TABLES = pathlib.Path(__file__).resolve().parent.parent / "configs" / "paper" / "tables.yaml"
# The subset the issue names for a budget that does not fit every variant.
SUBSET = ["td3_ori", "bfp24", "bfp12", "bfp10", "ts1", "bfp12_ts1", "bfp12_hs1_300", "bfp12_ts2"]
FINAL_EVALS = 5  # "final performance": the mean of the last 5 evaluations (25k steps)
JOBS = 2
HOURS_AVAILABLE = 8.5  # "about eight hours" of this machine (issue 15)
POWER = 0.80
Z = 1.959964  # two-sided 95%


def phi(x):
    return 0.5 * (1.0 + math.erf(x / math.sqrt(2.0)))


def read_curve(path):
    with open(path) as f:
        return [(int(r["step"]), float(r["mean_return"])) for r in csv.DictReader(f)]


def paper_values(path):
    """{table: {env: {variant: value}}} from the `paper:` maps of tables.yaml (one flow map of
    numbers per robot, the file's only form for them)."""
    tables, table, in_paper = {}, None, False
    for line in path.read_text().splitlines():
        text = line.split("#", 1)[0].rstrip()
        if not text:
            continue
        indent = len(text) - len(text.lstrip())
        key, _, rest = text.strip().partition(":")
        if indent == 0:
            table, in_paper = key, False
        elif indent == 2:
            in_paper = key == "paper"
        elif in_paper and rest.strip().startswith("{"):
            cells = rest.strip().strip("{}").split(",")
            tables.setdefault(table, {})[key] = {
                name.strip(): float(value) for name, value in (c.split(":") for c in cells)}
    return tables


def claims(envs):
    """(variant, change, kind, label) per claim: the paper's change averaged over envs."""
    paper = paper_values(PAPER_TABLES)
    out = []
    for table, variant, kind in CLAIMS:
        rows = [paper[table][env] for env in envs]
        delta = statistics.mean(r[variant] / r["td3_ori"] - 1.0 for r in rows)
        label = f"Table {'I' if table == 'table1' else 'II'}: {LABELS[variant]}"
        out.append((variant, delta, kind, label))
    return out


def metrics(curve, budget):
    returns = [v for step, v in curve if step <= budget]
    return max(returns), statistics.mean(returns[-FINAL_EVALS:])


def se(delta, cvs, n):
    return math.sqrt(sum(((1 + delta) * cv) ** 2 * 2.0 / n for cv in cvs)) / len(cvs)


def power(delta, cvs, n):
    return phi(abs(delta) / se(delta, cvs, n) - Z)


def seeds_needed(delta, cvs):
    n = 3  # fewer seeds than 3 give no usable spread
    while power(delta, cvs, n) < POWER and n < 1000:
        n += 1
    return n


def main():
    if len(sys.argv) != 3:
        sys.exit("usage: power_analysis.py PILOT_DIR RATES_CSV")
    pilot, rates_path = pathlib.Path(sys.argv[1]), pathlib.Path(sys.argv[2])
    curves = {}
    for f in sorted(pilot.glob("*/td3_ori/seed*/eval.csv")):
        curves.setdefault(f.parts[-4], []).append(read_curve(f))
    if not curves:
        sys.exit(f"power_analysis.py: no */td3_ori/seed*/eval.csv under {pilot}")
    envs = sorted(curves)
    with open(rates_path) as f:
        rates = {(r["env"], r["variant"]): float(r["seconds_per_1000_iterations"])
                 for r in csv.DictReader(f)}
    start_steps = 25000
    budgets = [50000, 100000, 150000, 200000]

    out = []
    w = out.append
    w("| budget | robot | seeds | learning performance (max) mean ± sd | cv | final (last 5) mean ± sd | cv |")
    w("|---|---|---|---|---|---|---|")
    cv = {}
    for b in budgets:
        for env in envs:
            m = [metrics(c, b) for c in curves[env]]
            mx, fin = [a for a, _ in m], [z for _, z in m]
            cv[(b, env, "max")] = statistics.stdev(mx) / statistics.mean(mx)
            cv[(b, env, "final")] = statistics.stdev(fin) / statistics.mean(fin)
            w(f"| {b // 1000}k | {env} | {len(m)} | {statistics.mean(mx):.1f} ± {statistics.stdev(mx):.1f} "
              f"| {cv[(b, env, 'max')]:.2f} | {statistics.mean(fin):.1f} ± {statistics.stdev(fin):.1f} "
              f"| {cv[(b, env, 'final')]:.2f} |")
    w("")

    def hours(b, n, variants):
        seconds = sum(rates[(env, v)] * (b - start_steps) / 1000.0 * n
                      for env in envs for v in variants)
        return seconds / JOBS / 3600.0

    w("Seeds per arm for 80% power, on the paper's metric (max over evaluations), averaged over "
      f"{' and '.join(envs)}:")
    w("")
    w("| claim | change | " + " | ".join(f"{b // 1000}k" for b in budgets) + " |")
    w("|---|---|" + "---|" * len(budgets))
    for variant, delta, _, label in claims(envs):
        cells = [str(seeds_needed(delta, [cv[(b, e, 'max')] for e in envs])) for b in budgets]
        w(f"| {label} | {delta:+.1%} | " + " | ".join(cells) + " |")
    w("")
    w(f"Wall time of the subset ({len(SUBSET)} variants: {', '.join(SUBSET)}) at {JOBS} jobs, "
      "in hours, by budget and seeds:")
    w("")
    seeds = [3, 4, 5, 6, 8, 10]
    w("| budget | " + " | ".join(f"{n} seeds" for n in seeds) + " |")
    w("|---|" + "---|" * len(seeds))
    for b in budgets:
        w(f"| {b // 1000}k | " + " | ".join(f"{hours(b, n, SUBSET):.1f}" for n in seeds) + " |")
    w("")
    w("Power of the verdict at each affordable (budget, seeds) within "
      f"{HOURS_AVAILABLE:.1f} h, paper's metric:")
    w("")
    options = [(b, n) for b in budgets for n in range(3, 11) if hours(b, n, SUBSET) <= HOURS_AVAILABLE]
    options = [(b, max(n for bb, n in options if bb == b)) for b in sorted({b for b, _ in options})]
    w("| claim | " + " | ".join(f"{b // 1000}k × {n} seeds ({hours(b, n, SUBSET):.1f} h)"
                                 for b, n in options) + " |")
    w("|---|" + "---|" * len(options))
    for variant, delta, _, label in claims(envs):
        cells = [f"{power(delta, [cv[(b, e, 'max')] for e in envs], n):.0%}" for b, n in options]
        w(f"| {label} | " + " | ".join(cells) + " |")
    w("")
    w("Half-width of the 95% interval of the average change (paper's metric), for the small "
      "claims:")
    w("")
    w("| claim | " + " | ".join(f"{b // 1000}k × {n}" for b, n in options) + " |")
    w("|---|" + "---|" * len(options))
    for variant, delta, kind, label in claims(envs):
        if kind != "small":
            continue
        cells = [f"±{Z * se(delta, [cv[(b, e, 'max')] for e in envs], n):.0%}" for b, n in options]
        w(f"| {label} | " + " | ".join(cells) + " |")
    print("\n".join(out))


if __name__ == "__main__":
    main()
