#!/usr/bin/env python3
"""Bar plots of Tables III and IV from `td3sim report` output, model beside paper: FIPS per
design (the paper's Fig. 7, with the paper's CPU and GPU and this machine's CPU when the report
timed it), power and FIPS/W with the model's power split into static and each module's dynamic
power, and resource utilisation of the device against its capacity.

    /usr/bin/python3 tools/plot_hardware.py reports [--out reports]
    (python3-matplotlib: tools/setup.sh --report)

Reads DIR/table3.csv and DIR/table4.csv; writes OUT/fips.png, power.png, resources.png (and
.svg). Exit 2 on bad input.
"""
import argparse
import csv
import pathlib
import sys

from plotting import pyplot

# The U50's capacity (Table IV's last row), for utilisation.
CAPACITY = {"ff": 1743360, "lut": 871680, "bram36": 1344, "dsp": 5952, "uram": 640}


def read_cells(path):
    """{(row, design): (model, paper)} from a report CSV, and the designs in order."""
    cells, designs = {}, []
    with path.open() as f:
        rows = list(csv.DictReader(f))
    if not rows or not {"row", "design", "model", "paper"} <= set(rows[0]):
        raise ValueError(f"'{path}' is not `td3sim report` output (row, design, model, paper)")
    for r in rows:
        paper = float(r["paper"]) if r["paper"] not in ("", "–") else None
        model = float(r["model"]) if r["model"] not in ("", "–") else None
        cells[(r["row"], r["design"])] = (model, paper)
        if model is not None and r["design"] != "this_cpu" and r["design"] not in designs:
            designs.append(r["design"])
    return cells, designs


def bars(ax, designs, model, paper, ylabel):
    x = range(len(designs))
    w = 0.4
    if all(p is None for p in paper):  # the model's alone (URAM: not in the paper)
        ax.bar(list(x), model, 2 * w, label="td3sim model")
    else:
        ax.bar([i - w / 2 for i in x], model, w, label="td3sim model")
        ax.bar([i + w / 2 for i in x], [p if p is not None else 0 for p in paper], w,
               label="paper")
    ax.set_xticks(list(x))
    ax.set_xticklabels(designs, rotation=20)
    ax.set_ylabel(ylabel)
    ax.legend()


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("reports", type=pathlib.Path)
    parser.add_argument("--out", type=pathlib.Path)
    args = parser.parse_args()
    out = args.out or args.reports
    try:
        t3, designs = read_cells(args.reports / "table3.csv")
        t4, _ = read_cells(args.reports / "table4.csv")
    except (OSError, ValueError) as e:
        print(f"plot_hardware: error: {e}", file=sys.stderr)
        return 2
    plt = pyplot("plot_hardware")
    if plt is None:
        return 2
    out.mkdir(parents=True, exist_ok=True)

    def save(fig, name):
        fig.tight_layout()
        for ext in ("png", "svg"):
            fig.savefig(out / f"{name}.{ext}", dpi=120)
        plt.close(fig)

    # FIPS: the FPGA designs, model and paper, and the CPU baselines.
    fig, ax = plt.subplots(figsize=(8, 4.5))
    bars(ax, designs, [t3[("fips", d)][0] for d in designs],
         [t3[("fips", d)][1] for d in designs], "full iterations per second (FIPS)")
    cpu = t3.get(("fips", "this_cpu"))
    if cpu:
        ax.axhline(cpu[0], color="gray", linestyle="--", label="this CPU, golden fp32")
    for platform, style in (("cpu", ":"), ("gpu", "-.")):
        if ("fips", platform) in t3:
            ax.axhline(t3[("fips", platform)][1], color="black", linestyle=style, linewidth=0.8,
                       label=f"paper's {platform.upper()}")
    ax.legend()
    ax.set_title("FIPS on Hopper (the paper's Fig. 7)")
    save(fig, "fips")

    fig, (left, middle, right) = plt.subplots(1, 3, figsize=(16, 4.8))
    bars(left, designs, [t3[("power_w", d)][0] for d in designs],
         [t3[("power_w", d)][1] for d in designs], "power (W)")
    left.set_title("Power (Table III)")
    bars(middle, designs, [t3[("fips_per_w", d)][0] for d in designs],
         [t3[("fips_per_w", d)][1] for d in designs], "FIPS / W")
    middle.set_title("FIPS per watt (Table III)")
    # The model's split: static, then each module's dynamic power, stacked.
    modules = sorted({row.split(".", 1)[1] for row, _ in t3 if row.startswith("dynamic_w.")})
    if ("static_w", designs[0]) in t3:
        bottom = [t3[("static_w", d)][0] for d in designs]
        right.bar(designs, bottom, label="static", color="lightgray")
        for m in modules:
            w = [t3.get((f"dynamic_w.{m}", d), (0.0, None))[0] for d in designs]
            if max(w) <= 0:
                continue
            right.bar(designs, w, bottom=bottom, label=m)
            bottom = [b + x for b, x in zip(bottom, w)]
        right.set_ylim(min(t3[("static_w", d)][0] for d in designs) * 0.95, max(bottom) * 1.02)
        right.set_ylabel("power (W), axis from near the static power")
        right.tick_params(axis="x", rotation=20)
        right.legend(fontsize="x-small", ncol=2)
    right.set_title("Model: static + dynamic per module")
    save(fig, "power")

    resources = [r for r in ("ff", "lut", "bram36", "dsp", "uram") if (r, designs[0]) in t4]
    fig, axes = plt.subplots(1, len(resources), figsize=(3.4 * len(resources), 4.5))
    for ax, resource in zip(axes, resources):
        bars(ax, designs, [100 * t4[(resource, d)][0] / CAPACITY[resource] for d in designs],
             [100 * t4[(resource, d)][1] / CAPACITY[resource]
              if t4[(resource, d)][1] is not None else None for d in designs],
             f"{resource} (% of the U50)")
        ax.axhline(100, color="red", linewidth=0.8, label="U50 capacity")
        ax.set_title(f"{resource.upper()} (Table IV)" if resource != "uram"
                     else "URAM (model only)")
        ax.legend(fontsize="small")
    save(fig, "resources")
    print(f"plot_hardware: wrote fips, power, resources (.png, .svg) to {out}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
