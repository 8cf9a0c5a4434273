"""td3sim from Python: configs, estimates, design-space explorations and the array's cycle model.

Each function runs the same C++ as the command line (docs/python.md):

    import td3sim
    c = td3sim.config(env="hopper", variant="td3_ori", hw="u50/td3_ori")
    r = td3sim.estimate(env="ant", set={"hw.array.rows": 32}, timing_only=True)
    print(r["fips"], r["power"]["total_w"])
    result = td3sim.dse("configs/dse/question.yaml")
    best = max(result.pareto, key=lambda row: row["fips_per_w"])

The BFP arithmetic is in td3sim.bfp. Bad input raises td3sim.ConfigError (a ValueError) with the
command line's one-line message, which names the key, the value and what is allowed. Long calls
release the GIL, and a Ctrl-C stops them with KeyboardInterrupt.
"""

import csv
import json
import os
import subprocess
import tempfile
import warnings

from . import _native
from ._native import ConfigError

__all__ = ["ConfigError", "DseResult", "config", "dse", "estimate", "gemm_cycles", "pe_level_gemm",
           "set_log_level", "bfp"]


def set_log_level(level):
    """How much the C++ side logs to stderr: trace, debug, info, warn (the default), error, off."""
    _native.set_log_level(level)


def _yaml_value(value):
    """A Python value as the YAML text that --set takes."""
    if isinstance(value, bool):
        return "true" if value else "false"
    if value is None:
        return "null"
    if isinstance(value, (int, float, str)):
        return str(value) if not isinstance(value, float) else repr(value)
    return json.dumps(value)  # lists and maps: JSON is YAML's flow style


def _sets(set):
    """{key: value} (or a list of "KEY=VALUE") as --set's KEY=VALUE texts, in order."""
    if set is None:
        return []
    if isinstance(set, dict):
        return [f"{key}={_yaml_value(value)}" for key, value in set.items()]
    return [str(s) for s in set]


def config(env=None, variant=None, hw=None, set=None, config=None):
    """The effective config, every key resolved, as a dict: what `td3sim config` prints.

    env, variant, hw: names of configs/envs/, configs/td3/ and configs/hw/ files (as --env,
    --variant, --hw); set: {key: value} overrides (as --set); config: the run config file
    (default: the shipped configs/default.yaml).
    """
    return json.loads(_native.config_json(config, env or "", variant or "", hw or "", _sets(set)))


def _warn_design(report):
    misfit = _native.design_misfit(json.dumps(report["resources"]))
    if misfit:
        warnings.warn(misfit, stacklevel=3)
    refusal = report["clock"]["refusal"]
    if refusal:
        warnings.warn(refusal, stacklevel=3)


def estimate(env=None, variant=None, hw=None, set=None, config=None, iterations=100, fill=None,
             timing_only=False, engine="plain"):
    """`td3sim estimate --json` as a dict: FIPS, cycles by phase and unit, resources, power, clock.

    iterations: full iterations timed after `fill` random steps (default: one batch).
    timing_only: the same schedule timed without the training math or MuJoCo (same figures).
    engine: "plain" runs the accelerator's models in this process (the DSE's engine; the same
    report as SystemC's, tests/cli/engine_test.cc); "systemc" runs the SystemC model in a child
    `td3sim` (SystemC elaborates once per process). The CPU baseline is not timed.
    A design that does not fit or does not close timing gives a warning, as the command does.
    """
    sets = _sets(set)
    fill = -1 if fill is None else int(fill)
    if engine == "plain":
        report = json.loads(_native.estimate_json(config, env or "", variant or "", hw or "", sets,
                                                  int(iterations), fill, bool(timing_only)))
    elif engine == "systemc":
        report = _estimate_in_child(env, variant, hw, sets, config, iterations, fill, timing_only)
    else:
        raise ConfigError(f"engine {engine!r}: not a known value (allowed: plain, systemc)")
    _warn_design(report)
    return report


def _estimate_in_child(env, variant, hw, sets, config, iterations, fill, timing_only):
    args = [_native.binary_path(), "--log-level", "error", "estimate", "--json",
            "--cpu-iterations", "0", "-n", str(int(iterations))]
    if fill >= 0:
        args += ["--fill", str(fill)]
    if timing_only:
        args.append("--timing-only")
    for flag, value in (("--config", config), ("--env", env), ("--variant", variant),
                        ("--hw", hw)):
        if value:
            args += [flag, value]
    for s in sets:
        args += ["--set", s]
    done = subprocess.run(args, capture_output=True, text=True)
    if done.returncode == 2:
        raise ConfigError(done.stderr.strip().removeprefix("td3sim: error: "))
    if done.returncode != 0:
        raise RuntimeError(f"td3sim estimate exited {done.returncode}: {done.stderr.strip()}")
    return json.loads(done.stdout)


def gemm_cycles(rows, cols, m, k, n, count=1, split="batch", double_buffer=False,
                pipelined_folds=False, add_latency=1, mul_latency=0):
    """Cycles of one (m x k)·(k x n) GEMM on `count` arrays of rows x cols PEs (`td3sim gemm`).

    add_latency, mul_latency: the PE's pipeline (1, 0: BFP's one-cycle integer multiply-add;
    5, 4: fp32 HLS operators). split: how the arrays share the GEMM (batch, output, tiles).
    """
    return _native.gemm_cycles(rows, cols, m, k, n, count, split, double_buffer, pipelined_folds,
                               add_latency, mul_latency)


def pe_level_gemm(a, b, rows, cols, double_buffer=False, pipelined_folds=False, add_latency=1,
                  mul_latency=0):
    """Integer a (m x k) · b (k x n) run cycle by cycle on one array: (cycles, exact sums)."""
    return _native.pe_level_gemm(rows, cols, double_buffer, pipelined_folds, add_latency,
                                 mul_latency, a, b)


def _number(text):
    for kind in (int, float):
        try:
            return kind(text)
        except ValueError:
            pass
    return text


def _read_rows(path):
    """A CSV the DSE wrote, numbers as numbers and empty cells as None."""
    if not os.path.exists(path):
        return []
    with open(path, newline="") as f:
        return [{k: (None if v == "" else _number(v)) for k, v in row.items()}
                for row in csv.DictReader(f)]


class DseResult:
    """What td3sim.dse found: the rows of designs.csv and pareto.csv, and the run's figures.

    designs: every design the search looked at, in its order (feasible, broken, quantities);
    pareto: the feasible designs on the Pareto front (with the SystemC re-check); dir: the folder
    with every file the command writes; looked_at, timed, feasible, hypervolume, seconds; unmet:
    why no design meets the constraints ("" when some do).
    """

    def __init__(self, fields):
        self.__dict__.update(fields)
        self.designs = _read_rows(os.path.join(self.dir, "designs.csv"))
        self.pareto = _read_rows(os.path.join(self.dir, "pareto.csv"))

    def frame(self, which="designs"):
        """The rows as a pandas DataFrame (pandas must be installed): designs or pareto."""
        import pandas  # not one of td3sim's dependencies
        return pandas.read_csv(os.path.join(self.dir, f"{which}.csv"))

    def __repr__(self):
        return (f"DseResult({self.name!r}: {self.looked_at} designs, {self.feasible} feasible, "
                f"{self.pareto_count} on the Pareto front, in {self.dir})")


def _absolute_includes(node, base):
    """A dict spec's `include:` files, relative to `base` (the current folder) as in a file."""
    if isinstance(node, dict):
        return {k: (os.path.join(base, v) if k == "include" and isinstance(v, str)
                    and not os.path.isabs(v) else _absolute_includes(v, base))
                for k, v in node.items()}
    if isinstance(node, list):
        return [_absolute_includes(v, base) for v in node]
    return node


def dse(spec, env=None, out=None, set=None, jobs=1, fresh=False):
    """`td3sim dse SPEC`: a design-space exploration (docs/dse.md); returns a DseResult.

    spec: a spec file's path, or the spec as a dict of the file's keys (its `include:` files are
    then relative to the current folder; `name:` names the result folder). env, out, set, jobs,
    fresh: as --env, --out, --set, --jobs, --fresh. The folder's files are written as the command
    writes them, and a stopped DSE (Ctrl-C) resumes from its record when called again.
    """
    with tempfile.TemporaryDirectory(prefix="td3sim-dse-") as scratch:
        if isinstance(spec, dict):
            if "name" not in spec:
                raise ConfigError("spec: a dict spec needs a name: (the result folder's name)")
            path = os.path.join(scratch, f"{spec['name']}.yaml")
            with open(path, "w") as f:
                json.dump(_absolute_includes(spec, os.getcwd()), f, indent=1)
        else:
            path = os.fspath(spec)
        fields = _native.dse(path, env or "", out or "", _sets(set), int(jobs), bool(fresh),
                             _native.binary_path())
    if fields["stopped"]:
        raise KeyboardInterrupt(f"dse {fields['name']}: stopped after {fields['looked_at']} "
                                f"designs; what was timed is kept in {fields['dir']}")
    if fields["unmet"]:
        warnings.warn(f"dse {fields['name']}: constraints: {fields['unmet']}", stacklevel=2)
    if fields["recheck_differs"]:
        warnings.warn(f"dse {fields['name']}: {fields['recheck_differs']} Pareto designs differ "
                      "from the full model (pareto.csv: recheck)", stacklevel=2)
    fields["pareto_count"] = fields.pop("pareto")
    return DseResult(fields)


from . import bfp  # noqa: E402  (after the names bfp uses)
