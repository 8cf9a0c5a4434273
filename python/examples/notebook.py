"""What a notebook user writes with td3sim (docs/python.md): sweep the BFP mantissa width of
BFP12's calibrated U50 design, then set the FIPS/W of each width against the learning
performance that width lost in the committed results (docs/results/b100k, 10 seeds x 100k steps,
change against TD3-ori with its 95% interval).

    PYTHONPATH=build/release/python /usr/bin/python3 python/examples/notebook.py --out /tmp/nb

Writes sweep.csv (every width), joined.csv (the widths with learning results) and
fips_per_w_vs_learning.png. CI runs it (ctest -R Python.NotebookExample).
"""

import argparse
import csv
import os

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

import td3sim  # noqa: E402

parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
parser.add_argument("--out", default="reports/notebook", help="folder for the CSVs and figure")
parser.add_argument("--env", default="average", help="learning results of: hopper, walker2d, "
                    "or average (of the two)")
args = parser.parse_args()
os.makedirs(args.out, exist_ok=True)

# 1. Sweep a parameter: the mantissa width of every GEMM, on BFP12's U50 design with the array
#    count bought by BFP12's multiplier area (as configs/dse/mantissa.yaml does). Timing only:
#    the same FIPS, resources and power as a full estimate, in milliseconds.
sweep = []
for bits in (8, 10, 12, 16, 20, 24):
    report = td3sim.estimate(
        variant="bfp12", hw="u50/bfp12", timing_only=True, iterations=20,
        set={f"td3.numerics.{gemm}.mantissa_bits": bits
             for gemm in ("forward", "backward", "gradient")} | {
            "hw.array.count": 0, "hw.array.multiplier_budget": 692224})
    sweep.append({"mantissa_bits": bits, "pes": report["array"]["pe_count"],
                  "clock_mhz": report["clock_mhz"], "fips": report["fips"],
                  "power_w": report["power"]["total_w"],
                  "fips_per_w": report["power"]["fips_per_w"],
                  "fits": report["resources"]["fits"]})

# 2. The committed learning results: the change in learning performance of bfp24, bfp12 and
#    bfp10 against TD3-ori (Table I of the paper's experiments).
learning = {}
with open("docs/results/b100k/table1_stats.csv", newline="") as f:
    for row in csv.DictReader(f):
        if row["env"] == args.env and row["variant"].startswith("bfp"):
            learning[int(row["variant"][3:])] = row

# 3. Join on the width, and plot.
joined = [dict(s, learning_change_pct=float(learning[s["mantissa_bits"]]["change_pct"]),
               change_ci_low=float(learning[s["mantissa_bits"]]["change_ci_low"]),
               change_ci_high=float(learning[s["mantissa_bits"]]["change_ci_high"]))
          for s in sweep if s["mantissa_bits"] in learning]
for name, rows in (("sweep", sweep), ("joined", joined)):
    with open(os.path.join(args.out, f"{name}.csv"), "w", newline="") as f:
        writer = csv.DictWriter(f, fieldnames=list(rows[0]))
        writer.writeheader()
        writer.writerows(rows)

print(f"{'bits':>4} {'PEs':>6} {'MHz':>4} {'FIPS':>8} {'W':>6} {'FIPS/W':>7} {'learning':>9}")
for s in sweep:
    change = next((f"{j['learning_change_pct']:+.1f}%" for j in joined
                   if j["mantissa_bits"] == s["mantissa_bits"]), "")
    print(f"{s['mantissa_bits']:>4} {s['pes']:>6} {s['clock_mhz']:>4.0f} {s['fips']:>8.1f} "
          f"{s['power_w']:>6.2f} {s['fips_per_w']:>7.1f} {change:>9}")

fig, ax = plt.subplots(figsize=(6, 4))
x = [j["fips_per_w"] for j in joined]
y = [j["learning_change_pct"] for j in joined]
err = [[j["learning_change_pct"] - j["change_ci_low"] for j in joined],
       [j["change_ci_high"] - j["learning_change_pct"] for j in joined]]
ax.errorbar(x, y, yerr=err, fmt="o", capsize=4, label="95% interval of the change (10 seeds)")
for j in joined:
    ax.annotate(f"BFP{j['mantissa_bits']}", (j["fips_per_w"], j["learning_change_pct"]),
                textcoords="offset points", xytext=(6, 4))
ax.axhline(0, color="grey", lw=0.8)
ax.set_xlabel("FIPS/W on BFP12's U50 design (td3sim estimate, Hopper)")
ax.set_ylabel(f"learning performance vs TD3-ori (%, {args.env})")
ax.set_title("Mantissa width: efficiency against learning")
ax.legend(loc="upper right", fontsize=8)
fig.tight_layout()
figure = os.path.join(args.out, "fips_per_w_vs_learning.png")
fig.savefig(figure, dpi=120)
print(f"wrote {args.out}/sweep.csv, joined.csv and {os.path.basename(figure)}")
