#!/usr/bin/env python3
"""Design-space plots from `td3sim dse` output: FIPS against DSPs with the Pareto front marked,
and FIPS/W against DSPs. Points that do not fit the device are drawn hollow.

    /usr/bin/python3 tools/plot_dse.py reports/dse_mantissa.csv [--out reports]
    (python3-matplotlib: tools/setup.sh --report)

Writes OUT/<csv name>.png and .svg (OUT defaults to the CSV's folder); exit 2 on bad input.
"""
import argparse
import csv
import pathlib
import sys

from plotting import pyplot


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("csv", type=pathlib.Path)
    parser.add_argument("--out", type=pathlib.Path)
    args = parser.parse_args()
    try:
        with args.csv.open() as f:
            rows = list(csv.DictReader(f))
    except OSError as e:
        print(f"plot_dse: error: {e}", file=sys.stderr)
        return 2
    needed = {"fips", "fips_per_w", "dsp", "fits", "pareto_fips_dsp"}
    if not rows or not needed <= set(rows[0]):
        print(f"plot_dse: error: '{args.csv}' is not `td3sim dse` output (columns {sorted(needed)})",
              file=sys.stderr)
        return 2
    plt = pyplot("plot_dse")
    if plt is None:
        return 2
    keys = [k for k in rows[0] if k not in needed | {"power_w", "ff", "lut", "bram36"}]
    label = lambda r: ", ".join(f"{k.split(',')[0].split('.')[-1]}={r[k]}" for k in keys)
    fig, (ax1, ax2) = plt.subplots(1, 2, figsize=(12, 5))
    for r in rows:
        dsp, fips, eff = float(r["dsp"]), float(r["fips"]), float(r["fips_per_w"])
        face = "C0" if r["fits"] == "1" else "none"
        ax1.scatter(dsp, fips, facecolors=face, edgecolors="C0")
        ax2.scatter(dsp, eff, facecolors=face, edgecolors="C1")
        if r["pareto_fips_dsp"] == "1":
            ax1.annotate(label(r), (dsp, fips), fontsize=7, xytext=(4, 4),
                         textcoords="offset points")
    front = sorted((float(r["dsp"]), float(r["fips"])) for r in rows
                   if r["pareto_fips_dsp"] == "1")
    ax1.plot([d for d, _ in front], [f for _, f in front], "r--", label="Pareto front")
    ax1.set_xlabel("DSP48E2")
    ax1.set_ylabel("FIPS")
    ax1.set_title("FIPS against DSPs (hollow: does not fit)")
    ax1.legend(fontsize="small")
    ax2.set_xlabel("DSP48E2")
    ax2.set_ylabel("FIPS / W")
    ax2.set_title("energy efficiency")
    for ax in (ax1, ax2):
        ax.grid(alpha=0.3)
    fig.suptitle(args.csv.stem)
    fig.tight_layout()
    out = args.out or args.csv.parent
    out.mkdir(parents=True, exist_ok=True)
    for ext in ("png", "svg"):
        path = out / f"{args.csv.stem}.{ext}"
        fig.savefig(path, dpi=110)
        print(f"wrote {path}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
