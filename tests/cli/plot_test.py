"""tools/plot_learning.py on fake sweep runs: one PNG and one SVG per environment, a clear error
(exit 2) for a directory without runs; tools/plot_dse.py on a fake `td3sim dse` folder;
tools/plot_hardware.py on a fake `td3sim report` Table III/IV output; tools/plot_fig6.py on the
fake runs and Table III; tools/plot_codesign.py on a fake co-design folder."""
import json
import pathlib
import subprocess
import sys
import tempfile

script, dse_script = sys.argv[1], sys.argv[2]
with tempfile.TemporaryDirectory() as tmp:
    root = pathlib.Path(tmp)
    for env in ("hopper", "ant"):
        for variant in ("td3_ori", "bfp12_ts1"):
            for seed in (0, 1):
                d = root / "runs" / env / variant / f"seed{seed}"
                d.mkdir(parents=True)
                rows = "".join(f"{s},{s / 10 + seed},1,0,1,100\n" for s in range(0, 1001, 250))
                (d / "eval.csv").write_text(
                    "step,mean_return,std_return,min_return,max_return,mean_length\n" + rows)
                # Episodes of 50 steps, then 100.
                ends = list(range(50, 501, 50)) + list(range(600, 1001, 100))
                (d / "metrics.csv").write_text(
                    "episode,step,return,length,terminated,truncated\n" +
                    "".join(f"{i},{e},1,50,1,0\n" for i, e in enumerate(ends)))
    out = root / "plots"
    r = subprocess.run([sys.executable, script, str(root / "runs"), "--out", str(out)],
                       capture_output=True, text=True)
    assert r.returncode == 0, r.stderr
    for env in ("hopper", "ant"):
        png = (out / f"learning_{env}.png").read_bytes()
        assert png.startswith(b"\x89PNG") and len(png) > 5000, env
        svg = (out / f"learning_{env}.svg").read_text()
        assert "<svg" in svg, env
        # Small multiples: a panel per variant, td3_ori first and grey behind the others, the
        # band the 95% interval of the mean over seeds.
        assert "td3_ori: 2 seeds" in svg and "bfp12_ts1: 2 seeds" in svg, env
        assert "95% CI of the mean" in svg and "td3_ori (mean)" in svg, env
    # The interval: seeds of returns 1 and 3 at one step give 2 ± t(0.975, 1)·sd/√2 = 2 ± 12.706.
    sys.path.insert(0, str(pathlib.Path(script).parent))
    import plot_learning
    steps, mean, low, high = plot_learning.mean_interval([([0], [1.0]), ([0], [3.0])])
    assert steps == [0] and mean == [2.0], (steps, mean)
    assert abs(low[0] - (2 - 12.706)) < 1e-9 and abs(high[0] - (2 + 12.706)) < 1e-9, (low, high)
    # Five seeds 0..4: sd √2.5, t(0.975, 4) = 2.776.
    _, mean, low, high = plot_learning.mean_interval([([0], [float(v)]) for v in range(5)])
    assert abs(high[0] - mean[0] - 2.776 * (2.5 ** 0.5) / 5 ** 0.5) < 1e-9
    assert plot_learning.variant_order({"bfp12": 0, "td3_ori": 0, "bfp10": 0}, None) == \
        ["td3_ori", "bfp10", "bfp12"]
    # --variants draws only those (a variant not among the runs draws nothing: exit 2), --name
    # names the files.
    r = subprocess.run([sys.executable, script, str(root / "runs"), "--out", str(out), "--name",
                        "table2", "--variants", "bfp12_ts1"], capture_output=True, text=True)
    assert r.returncode == 0, r.stderr
    assert "td3_ori" not in (out / "table2_hopper.svg").read_text()
    assert "bfp12" in (out / "table2_hopper.svg").read_text()
    r = subprocess.run([sys.executable, script, str(root / "runs"), "--variants", "bfp10"],
                       capture_output=True, text=True)
    assert r.returncode == 2 and "of variants bfp10" in r.stderr, r.stderr
    dse = root / "dse" / "tiny"
    dse.mkdir(parents=True)
    (dse / "dse.json").write_text(json.dumps({
        "name": "tiny", "finished": True, "env": "hopper", "search": "grid",
        "parameters": ["hw.array.count"],
        "objectives": [{"quantity": "fips", "sense": "max"}, {"quantity": "dsp", "sense": "min"}],
        "device": {"name": "U50", "ff": 1e6, "lut": 8e5, "bram36": 1344, "uram": 640, "dsp": 5952}}))
    util = ",".join(f"{r}_util" for r in ("ff", "lut", "bram36", "uram", "dsp"))
    (dse / "designs.csv").write_text(
        f"hw.array.count,valid,feasible,broken,fips,fips_per_w,dsp,{util},pareto,error\n"
        "1,1,1,,90,7.5,273,0.1,0.1,0.2,0.1,0.05,1,\n2,1,1,,150,12.3,529,0.2,0.2,0.2,0.1,0.09,1,\n"
        "4,1,0,dsp <= 600,140,11.3,1041,0.3,0.3,0.2,0.1,0.17,0,\n3,0,0,,,,,,,,,,0,refused\n")
    r = subprocess.run([sys.executable, dse_script, str(dse)], capture_output=True, text=True)
    assert r.returncode == 0, r.stderr
    assert (dse / "tiny.png").read_bytes().startswith(b"\x89PNG")
    r = subprocess.run([sys.executable, dse_script, str(root / "runs")], capture_output=True,
                       text=True)
    assert r.returncode == 2 and "is not a finished `td3sim dse` folder" in r.stderr, r.stderr
    (root / "empty").mkdir()
    r = subprocess.run([sys.executable, script, str(root / "empty")], capture_output=True,
                       text=True)
    assert r.returncode == 2 and "no <env>/<variant>/seed<k>/eval.csv" in r.stderr, r.stderr
    # tools/plot_hardware.py on a fake `td3sim report` output.
    hw_script = sys.argv[3]
    reports = root / "reports"
    reports.mkdir()
    designs = ("td3_ori", "bfp12")
    (reports / "table3.csv").write_text(
        "row,design,variant,model,paper,change_pct\n" + "fips,cpu,,,123,\nfips,gpu,,,320,\n" +
        "".join(f"{row},{d},{d},{v},{v * 1.1},-9\n" for row, v in
                (("fips", 500), ("power_w", 25), ("fips_per_w", 20)) for d in designs) +
        "fips,this_cpu,td3_ori,150,,\n" +
        "".join(f"static_w,{d},{d},20,,\ndynamic_w,{d},{d},5,,\n"
                f"dynamic_w.systolic_array,{d},{d},4,,\ndynamic_w.wuu,{d},{d},1,,\n"
                for d in designs))
    (reports / "table4.csv").write_text(
        "row,design,variant,model,paper,change_pct\n" +
        "".join(f"{row},{d},{d},{v},{v},0\n" for row, v in
                (("ff", 6e5), ("lut", 7e5), ("bram36", 700), ("dsp", 3000)) for d in designs))
    r = subprocess.run([sys.executable, hw_script, str(reports)], capture_output=True, text=True)
    assert r.returncode == 0, r.stderr
    for name in ("fips", "power", "resources"):
        assert (reports / f"{name}.png").read_bytes().startswith(b"\x89PNG"), name
        assert "<svg" in (reports / f"{name}.svg").read_text(), name
    power_svg = (reports / "power.svg").read_text()
    for label in ("static + dynamic per module", "systolic_array", "wuu", "Power (Table III)"):
        assert label in power_svg, label
    assert "U50 capacity" in (reports / "resources.svg").read_text()
    r = subprocess.run([sys.executable, hw_script, str(root / "empty")], capture_output=True,
                       text=True)
    assert r.returncode == 2 and "plot_hardware: error" in r.stderr, r.stderr
    # tools/plot_fig6.py: Fig. 6 from the runs and Table III's FIPS.
    fig6_script = sys.argv[4]
    with (reports / "table3.csv").open("a") as f:
        f.write("fips,td3lite,bfp12_ts1,2400,2647,-9\n")
    r = subprocess.run([sys.executable, fig6_script, str(root / "runs"), "--table3",
                        str(reports / "table3.csv"), "--out", str(reports)],
                       capture_output=True, text=True)
    assert r.returncode == 0, r.stderr
    assert (reports / "fig6.png").read_bytes().startswith(b"\x89PNG")
    svg = (reports / "fig6.svg").read_text()
    for label in ("2,400 FIPS", "150 FIPS", "123 FIPS", "320 FIPS", "training episodes"):
        assert label in svg, label
    (reports / "bare.csv").write_text("row,design,variant,model,paper,change_pct\n")
    r = subprocess.run([sys.executable, fig6_script, str(root / "runs"), "--table3",
                        str(reports / "bare.csv")], capture_output=True, text=True)
    assert r.returncode == 2 and "no fips row for cpu, gpu, td3lite " in r.stderr, r.stderr
    # Without this CPU's baseline (a report that did not time it), the paper's platforms alone;
    # with it, its conditions in the legend.
    untimed = reports / "untimed"
    untimed.mkdir()
    (untimed / "table3.csv").write_text(
        "".join(line + "\n" for line in (reports / "table3.csv").read_text().splitlines()
                if "this_cpu" not in line))
    r = subprocess.run([sys.executable, fig6_script, str(root / "runs"), "--table3",
                        str(untimed / "table3.csv"), "--out", str(untimed)],
                       capture_output=True, text=True)
    assert r.returncode == 0, r.stderr
    svg = (untimed / "fig6.svg").read_text()
    assert "123 FIPS" in svg and "150 FIPS" not in svg and "this CPU" not in svg
    (reports / "this_cpu.json").write_text(json.dumps(
        {"fips": 150, "measured_at": "2026-12-25T12:00:00Z", "cpu": "Some CPU", "load_average": 0.5}))
    r = subprocess.run([sys.executable, fig6_script, str(root / "runs"), "--table3",
                        str(reports / "table3.csv"), "--out", str(reports)],
                       capture_output=True, text=True)
    assert r.returncode == 0, r.stderr
    assert "2026-12-25, Some CPU, load 0.50, per CPU second" in (reports / "fig6.svg").read_text()
    # tools/plot_codesign.py: learning against FIPS/W, a variant without results named, not placed.
    codesign_script = sys.argv[5]
    co = root / "dse" / "co"
    co.mkdir(parents=True)
    (co / "dse.json").write_text(json.dumps({
        "name": "co", "finished": True, "learning": "docs/results/b100k", "learning_env": "hopper",
        "parameters": ["design"]}))
    (co / "designs.csv").write_text(
        "design,valid,fips_per_w,learning_change_pct,learning_low_pct,learning_high_pct\n"
        "TD3-ori,1,27,0,0,0\nTD3lite,1,99,-0.5,-29,42\nBFP16,1,80,,,\n")
    r = subprocess.run([sys.executable, codesign_script, str(co)], capture_output=True, text=True)
    assert r.returncode == 0, r.stderr
    assert (co / "co_codesign.png").read_bytes().startswith(b"\x89PNG")
    r = subprocess.run([sys.executable, codesign_script, str(dse)], capture_output=True, text=True)
    assert r.returncode == 2 and "has no learning results" in r.stderr, r.stderr
print("plot_test: ok")
