#!/usr/bin/env python3
"""A deterministic mutation fuzzer for td3sim's config loader and --set, and the replay of its
corpus. Every input runs the real binary in a child process; an input passes when td3sim

  * exits 0, or exits 2 with exactly one stderr line that starts with "td3sim: error: "
    (bad input), and
  * neither crashes (a signal, an exit code other than 0 and 2), nor hangs (--timeout seconds).

Exit code 1 is td3sim's "internal error": for input that only describes a config, it is a
defect, so it fails too.

  fuzz_config.py replay CORPUS_DIR [--binary B]
      every *.yaml as `td3sim config -c FILE`; every line of every *.txt as
      `td3sim config --set LINE`; every line of every *.args as `td3sim ARGS` (@CORPUS@ is the
      corpus directory, @TMP@ a fresh temporary directory), run in a temporary working directory
  fuzz_config.py fuzz --runs N [--seed S] [--binary B] [--save DIR]
      N inputs mutated from the shipped configs and the corpus (seeded: the same N and S give
      the same inputs); failing inputs are written to --save
"""

import argparse
import os
import pathlib
import random
import subprocess
import sys
import tempfile

ROOT = pathlib.Path(__file__).resolve().parent.parent
DEFAULT_BINARY = ROOT / "build" / "release" / "src" / "top" / "td3sim"
CORPUS = ROOT / "tests" / "fuzz" / "corpus"


class Runner:
    def __init__(self, binary, timeout):
        self.binary, self.timeout = str(binary), timeout
        self.counts = {}
        self.failures = []

    def check(self, label, args, cwd, stdin_text=None):
        """Runs td3sim with `args`; records and returns the failure, or None."""
        try:
            p = subprocess.run([self.binary, "--log-level", "warn"] + args, cwd=cwd,
                               input=stdin_text, capture_output=True, text=True,
                               errors="replace", timeout=self.timeout)
        except subprocess.TimeoutExpired:
            return self._fail(label, args, f"hung (no exit in {self.timeout} s)")
        self.counts[p.returncode] = self.counts.get(p.returncode, 0) + 1
        err = p.stderr
        if p.returncode < 0:
            return self._fail(label, args, f"killed by signal {-p.returncode}: {err[-400:]}")
        if p.returncode not in (0, 2):
            return self._fail(label, args, f"exit {p.returncode}: {err[-400:]}")
        if p.returncode == 2:
            lines = err.splitlines()
            if len(lines) != 1 or not lines[0].startswith("td3sim: error: "):
                return self._fail(label, args,
                                  f"exit 2 with {len(lines)} stderr lines: {err[:400]!r}")
        return None

    def _fail(self, label, args, why):
        self.failures.append((label, args, why))
        return why


def replay(runner, corpus):
    n = 0
    with tempfile.TemporaryDirectory(prefix="td3sim_replay_") as cwd:
        for f in sorted(corpus.rglob("*")):
            if f.suffix == ".yaml":
                runner.check(str(f), ["config", "-c", str(f)], cwd)
                n += 1
            elif f.suffix in (".txt", ".args"):
                for line in f.read_text(errors="replace").splitlines():
                    if not line.strip() or line.startswith("#"):
                        continue
                    if f.suffix == ".txt":
                        args = ["config", "--set", line]
                    else:
                        tmp = tempfile.mkdtemp(dir=cwd)
                        line = line.replace("@CORPUS@", str(f.parent)).replace("@TMP@", tmp)
                        args = line.split()
                    runner.check(f"{f}: {line[:80]}", args, cwd, stdin_text="")
                    n += 1
    return n


# ---- mutations ------------------------------------------------------------------------------

TOKENS = [
    "{", "}", "[", "]", ":", ": ", "- ", "---\n", "...\n", "&a ", "*a", "<<: *a\n", "!!binary ",
    "!!str ", "? ", "|\n", ">\n", "#", "\t", "\"", "'", "\\", "%YAML 1.2\n", "null", "~",
    "true", "1e309", "-1", "0x7fffffff", "18446744073709551616", "-9223372036854775809", "nan",
    ".inf", "1.5", "0", "", "include: ", "include: /nonexistent.yaml\n", "include: ../../x.yaml\n",
    "x" * 300, "é", "\u2028", "\x00", "\r\n", "[" * 300 + "]" * 300, "{a: " * 200 + "1" + "}" * 200,
]


def seeds():
    files = sorted((ROOT / "configs").rglob("*.yaml")) + sorted(CORPUS.rglob("*.yaml"))
    return [(f, f.read_text(errors="replace")) for f in files]


def config_keys(runner, cwd):
    """Every key of the effective default config ("td3.hidden"), from `td3sim config`."""
    p = subprocess.run([runner.binary, "config"], cwd=cwd, capture_output=True, text=True)
    keys, path = [], []
    for line in p.stdout.splitlines():
        body = line.lstrip(" ")
        if not body or body.startswith("#") or ":" not in body:
            continue
        depth = (len(line) - len(body)) // 2
        path = path[:depth] + [body.split(":", 1)[0]]
        keys.append(".".join(path))
    return keys


def mutate(rng, text):
    lines = text.splitlines(keepends=True) or ["\n"]
    for _ in range(rng.randint(1, 4)):
        op = rng.randrange(7)
        i = rng.randrange(len(lines))
        if op == 0 and text:  # flip a byte
            b = bytearray(lines[i].encode("utf-8", "replace") or b" ")
            b[rng.randrange(len(b))] ^= 1 << rng.randrange(8)
            lines[i] = b.decode("utf-8", "replace")
        elif op == 1:
            del lines[i]
            lines = lines or ["\n"]
        elif op == 2:
            lines.insert(i, lines[rng.randrange(len(lines))])  # a duplicate key, often
        elif op == 3:
            j = rng.randrange(len(lines))
            lines[i], lines[j] = lines[j], lines[i]
        elif op == 4:  # a token inside a line
            at = rng.randrange(len(lines[i]) + 1)
            lines[i] = lines[i][:at] + rng.choice(TOKENS) + lines[i][at:]
        elif op == 5:  # a value replaced
            if ":" in lines[i]:
                key = lines[i].split(":", 1)[0]
                lines[i] = f"{key}: {rng.choice(TOKENS)}\n"
        else:  # indentation changed
            lines[i] = " " * rng.choice([0, 1, 2, 3, 4, 8]) + lines[i].lstrip(" ")
    return "".join(lines)


def set_line(rng, keys):
    key = rng.choice(keys)
    if rng.random() < 0.2:
        key = mutate(rng, key).strip("\n")
    if rng.random() < 0.1:
        key += "." + rng.choice(keys)
    value = rng.choice(TOKENS + ["[1, 2]", "[64,64]", "{a: 1}", "abc", "256", "0.5", "1e8"])
    line = f"{key}={value}" if rng.random() < 0.95 else key
    return line.replace("\x00", "")  # a command-line argument cannot hold a NUL byte


def fuzz(runner, runs, seed, save):
    rng = random.Random(seed)
    with tempfile.TemporaryDirectory(prefix="td3sim_fuzz_") as cwd:
        base = seeds()
        keys = config_keys(runner, cwd)
        for k in range(runs):
            before = len(runner.failures)
            if rng.random() < 0.7:
                origin, text = rng.choice(base)
                # Beside its origin, so that the origin's relative includes resolve.
                path = origin.parent / f".fuzz_{os.getpid()}_{origin.name}"
                data = mutate(rng, text)
                path.write_text(data, errors="replace")
                try:
                    runner.check(f"fuzz {k} ({origin.name})", ["config", "-c", str(path)], cwd)
                finally:
                    path.unlink(missing_ok=True)
                if save and len(runner.failures) > before:
                    save.mkdir(parents=True, exist_ok=True)
                    (save / f"fuzz_{seed}_{k}.yaml").write_text(data, errors="replace")
            else:
                line = set_line(rng, keys)
                runner.check(f"fuzz {k} (--set)", ["config", "--set", line], cwd)
                if save and len(runner.failures) > before:
                    save.mkdir(parents=True, exist_ok=True)
                    with open(save / f"fuzz_{seed}.txt", "a") as out:
                        out.write(line.replace("\n", " ") + "\n")
    return runs


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("mode", choices=["replay", "fuzz"])
    ap.add_argument("corpus", nargs="?", default=str(CORPUS))
    ap.add_argument("--binary", default=str(DEFAULT_BINARY))
    ap.add_argument("--runs", type=int, default=1000)
    ap.add_argument("--seed", type=int, default=1)
    ap.add_argument("--timeout", type=float, default=20.0)
    ap.add_argument("--save", default="", help="where failing fuzz inputs go")
    a = ap.parse_args()
    if not pathlib.Path(a.binary).is_file():
        sys.exit(f"fuzz_config.py: no td3sim binary at {a.binary} (build it, or give --binary)")
    runner = Runner(a.binary, a.timeout)
    if a.mode == "replay":
        n = replay(runner, pathlib.Path(a.corpus))
    else:
        n = fuzz(runner, a.runs, a.seed, pathlib.Path(a.save) if a.save else None)
    codes = ", ".join(f"exit {c}: {n}" for c, n in sorted(runner.counts.items()))
    print(f"fuzz_config: {a.mode}: {n} inputs ({codes}); {len(runner.failures)} failed")
    for label, args, why in runner.failures[:20]:
        print(f"FAILED {label}\n  td3sim {' '.join(args)[:300]}\n  {why}")
    return 1 if runner.failures else 0


if __name__ == "__main__":
    sys.exit(main())
