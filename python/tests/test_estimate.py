"""td3sim.estimate: `td3sim estimate --json` field for field, on every shipped design."""

import os
import signal
import subprocess
import sys
import textwrap
import threading
import time

import pytest

import td3sim
from conftest import SOURCE, cli_json

# The shipped designs (tests/cli/shipped_designs.h): the default, the paper read literally, and
# the calibrated U50 designs of Tables III-IV with their agents.
DESIGNS = [{}, {"hw": "literal"}, {"hw": "u50/td3_ori", "variant": "td3_ori"},
           {"hw": "u50/ts1", "variant": "ts1"}, {"hw": "u50/bfp24", "variant": "bfp24"},
           {"hw": "u50/bfp12", "variant": "bfp12"}, {"hw": "u50/td3lite", "variant": "bfp12_ts1"}]
ROBOTS = ["hopper", "half_cheetah", "walker2d", "ant"]


def flags(design, env):
    args = ["--env", env, "--cpu-iterations", "0"]
    for key in ("hw", "variant"):
        if key in design:
            args += [f"--{key}", design[key]]
    return args


def without_engine(report):
    return {k: v for k, v in report.items() if k != "engine"}


@pytest.mark.parametrize("env", ROBOTS)
@pytest.mark.parametrize("design", DESIGNS, ids=lambda d: d.get("hw", "default"))
def test_timing_only_equals_the_command(design, env):
    ours = td3sim.estimate(env=env, timing_only=True, iterations=20, **design)
    plain = cli_json("estimate", "--json", "--timing-only", "-n", "20", "--engine", "plain",
                     *flags(design, env))
    systemc = cli_json("estimate", "--json", "--timing-only", "-n", "20", *flags(design, env))
    assert ours == plain
    assert without_engine(ours) == without_engine(systemc)
    assert ours["fips"] > 0


@pytest.mark.parametrize("design", DESIGNS, ids=lambda d: d.get("hw", "default"))
def test_full_estimate_equals_the_command(design):
    """With the golden agent training and MuJoCo stepping, in process and through SystemC."""
    ours = td3sim.estimate(env="hopper", iterations=10, **design)
    plain = cli_json("estimate", "--json", "-n", "10", "--engine", "plain",
                     *flags(design, "hopper"))
    assert ours == plain
    systemc = td3sim.estimate(env="hopper", iterations=10, engine="systemc", **design)
    assert systemc == cli_json("estimate", "--json", "-n", "10", *flags(design, "hopper"))
    assert without_engine(ours) == without_engine(systemc)


def test_a_design_that_does_not_fit_warns():
    with pytest.warns(UserWarning, match="does not fit the Alveo U50: .*lut 3[0-9]{2}%"):
        r = td3sim.estimate(variant="td3_ori", hw="u50/td3lite", timing_only=True, iterations=5)
    assert r["resources"]["fits"] is False


def test_bad_input_raises_config_error():
    with pytest.raises(td3sim.ConfigError, match="iterations 0: out of range"):
        td3sim.estimate(iterations=0)
    with pytest.raises(td3sim.ConfigError, match="engine 'gpu'"):
        td3sim.estimate(engine="gpu")
    with pytest.raises(td3sim.ConfigError, match="hw.clock_mhz"):
        td3sim.estimate(set={"hw.clock_mhz": -1}, engine="systemc")


def test_the_gil_is_released_while_it_runs():
    """Another Python thread runs while an estimate trains (about half a second)."""
    worker = threading.Thread(target=lambda: td3sim.estimate(iterations=60))
    ticks = 0
    worker.start()
    while worker.is_alive():
        ticks += 1
        time.sleep(0.001)
    worker.join()
    assert ticks > 50  # held, the GIL would give this loop nothing until the estimate returned


def test_ctrl_c_stops_an_estimate():
    script = textwrap.dedent("""
        import sys, time, td3sim
        print("started", flush=True)
        try:
            td3sim.estimate(iterations=10_000_000)
        except KeyboardInterrupt:
            print("interrupted", flush=True)
            sys.exit(3)
    """)
    child = subprocess.Popen([sys.executable, "-c", script], stdout=subprocess.PIPE, text=True,
                             cwd=SOURCE, env=os.environ)
    assert child.stdout.readline().strip() == "started"
    time.sleep(2.0)  # the estimate is past its fill, its handler in place
    sent = time.monotonic()
    child.send_signal(signal.SIGINT)
    out, _ = child.communicate(timeout=60)
    assert "interrupted" in out
    assert child.returncode == 3
    assert time.monotonic() - sent < 10
