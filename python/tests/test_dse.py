"""td3sim.dse: the command's rows as dicts, from a spec file or a dict; resumable; Ctrl-C."""

import csv
import json
import os
import signal
import subprocess
import sys
import textwrap
import time

import pytest

import td3sim
from conftest import SOURCE, cli

SPEC = {
    "name": "python_small",
    "env": "hopper",
    "variant": "bfp12_ts1",
    "hw": "u50/td3lite",
    "iterations": 5,
    "parameters": {
        "hw.array.count": [4, 8],
        "size": {"keys": ["hw.array.rows", "hw.array.cols"], "values": [8, 16]},
    },
    "constraints": {"fits": True},
    "objectives": {"fips_per_w": "max", "lut": "min"},
}


def read_csv(path):
    with open(path, newline="") as f:
        return list(csv.DictReader(f))


def as_text(rows):
    return [{k: "" if v is None else v for k, v in row.items()} for row in rows]


def test_a_dict_spec_gives_the_rows_the_command_writes(tmp_path):
    result = td3sim.dse(SPEC, out=str(tmp_path / "python"))
    spec_file = tmp_path / "python_small.yaml"
    spec_file.write_text(json.dumps(SPEC))
    cli("dse", str(spec_file), "--out", str(tmp_path / "cli"))
    command = tmp_path / "cli" / "python_small"
    assert result.dir == str(tmp_path / "python" / "python_small")
    assert result.looked_at == 4 and result.timed == 4 and result.unmet == ""
    for name, rows in (("designs", result.designs), ("pareto", result.pareto)):
        mine = (tmp_path / "python" / "python_small" / f"{name}.csv").read_text()
        assert mine == (command / f"{name}.csv").read_text()
        assert len(rows) == len(read_csv(command / f"{name}.csv"))
    # Numbers come as numbers.
    first = result.designs[0]
    assert isinstance(first["fips"], float) and isinstance(first["pes"], int)
    assert result.feasible == sum(r["feasible"] for r in result.designs)
    assert len(result.pareto) == result.pareto_count >= 1
    assert {r["recheck"] for r in result.pareto} == {"equal"}


def test_a_second_call_resumes_from_the_record(tmp_path):
    first = td3sim.dse(SPEC, out=str(tmp_path))
    again = td3sim.dse(SPEC, out=str(tmp_path))
    assert again.timed == 0 and again.looked_at == first.looked_at
    assert again.designs == first.designs
    fresh = td3sim.dse(SPEC, out=str(tmp_path), fresh=True)
    assert fresh.timed == 4 and fresh.designs == first.designs


def test_a_spec_file_and_its_options(tmp_path):
    """The README's question on Walker2d at a 150 MHz clock, which none of its designs may take."""
    with pytest.warns(UserWarning, match="no design meets the constraints"):
        result = td3sim.dse("configs/dse/question.yaml", env="walker2d", out=str(tmp_path),
                            set={"hw.clock_mhz": 150}, jobs=2)
    assert result.looked_at == 96 and result.feasible == 0
    assert max(r["clock_mhz"] for r in result.designs) == 150
    assert "walker2d" in open(os.path.join(result.dir, "summary.md")).read().lower()


def test_bad_specs_raise_config_error(tmp_path):
    bad = dict(SPEC, parameters={"hw.array.rowz": [8]})
    with pytest.raises(td3sim.ConfigError, match="hw.array.rowz"):
        td3sim.dse(bad, out=str(tmp_path))
    with pytest.raises(td3sim.ConfigError, match="needs a name"):
        td3sim.dse({k: v for k, v in SPEC.items() if k != "name"}, out=str(tmp_path))
    with pytest.raises(td3sim.ConfigError, match="jobs 0"):
        td3sim.dse(SPEC, out=str(tmp_path), jobs=0)


def test_unmet_constraints_warn_and_keep_the_files(tmp_path):
    spec = dict(SPEC, name="unmet", constraints={"fips": {"min": 1e9}})
    with pytest.warns(UserWarning, match="constraints"):
        result = td3sim.dse(spec, out=str(tmp_path))
    assert result.feasible == 0 and result.unmet
    assert len(result.designs) == 4


def test_ctrl_c_stops_a_dse_and_keeps_what_was_timed(tmp_path):
    spec = {"name": "long", "iterations": 50, "hw": "u50/td3lite", "recheck": False,
            "parameters": {"count": {"key": "hw.array.count", "from": 1, "to": 32, "step": 1},
                           "rows": {"key": "hw.array.rows", "from": 4, "to": 64, "step": 4},
                           "cols": {"key": "hw.array.cols", "from": 4, "to": 64, "step": 4}},
            "objectives": {"fips": "max"}}
    script = textwrap.dedent(f"""
        import sys, td3sim
        try:
            td3sim.dse({spec!r}, out={str(tmp_path)!r})
        except KeyboardInterrupt as e:
            print("interrupted:", e, flush=True)
            sys.exit(3)
    """)
    child = subprocess.Popen([sys.executable, "-c", script], stdout=subprocess.PIPE,
                             stderr=subprocess.DEVNULL, text=True, cwd=SOURCE, env=os.environ)
    record = tmp_path / "long" / "evaluated.csv"
    deadline = time.monotonic() + 60
    while not (record.exists() and record.read_text().count("\n") > 2):
        assert child.poll() is None, "the DSE ended before it was stopped"
        assert time.monotonic() < deadline
        time.sleep(0.05)
    child.send_signal(signal.SIGINT)
    out, _ = child.communicate(timeout=60)
    assert child.returncode == 3
    assert "interrupted: dse long: stopped after" in out
    kept = read_csv(record)
    assert 0 < len(kept) < 32 * 16 * 16
