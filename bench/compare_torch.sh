#!/usr/bin/env bash
# td3sim's golden agent against the PyTorch peer: full TD3 training iterations per second at
# batch 256 for the Hopper (11/3) and Ant (111/8) dimensions, each as a share of the core's fp32
# FMA peak (measured in the same run), and the target ratios, at one thread each:
#   fp32 / torch           >= 1.6   (td3sim fp32 over PyTorch)
#   BFP12-TS1 / fp32 time  <= 1.0   (TD3lite's cost over TD3-ori's)
#   BFP24 / fp32 time      <= 1.5
# Builds nothing: expects build/release/bench/td3_bench
#   (cmake --preset release && cmake --build --preset release --target td3_bench)
# and Debian's python3-torch with OpenBLAS (tools/setup.sh --bench). Run from anywhere:
#   bench/compare_torch.sh
# Environment: ROUNDS (default 3: every measurement is taken ROUNDS times, interleaved, and the
# best is kept, which tames a shared machine), PEER_ITERATIONS (300), PEER_THREADS ("1 2"),
# PEER_CORETYPE (SkylakeX: OPENBLAS_CORETYPE for the peer's command only; empty: autodetect),
# PEER_OMP_WAIT_POLICY (passive: OMP_WAIT_POLICY for the peer's command only; empty: libgomp's
# default spinning, which made 2 threads ~15x slower than 1 on a busy 2-core machine).
# Rates and ratios are wall-clock: td3sim's from Google Benchmark's real_time per iteration. In
# brackets the same per CPU second (td3sim's own `iterations/s` counter; the peer's process time),
# and ratios from those against the 1-thread peer, which a busy machine disturbs less.
set -euo pipefail

root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
bench="$root/build/release/bench/td3_bench"
peer="$root/bench/torch_td3.py"
py=/usr/bin/python3  # Debian's python with Debian's numpy and torch
rounds="${ROUNDS:-3}"
peer_iterations="${PEER_ITERATIONS:-300}"
peer_threads="${PEER_THREADS:-1 2}"
coretype="${PEER_CORETYPE-SkylakeX}"
omp_wait="${PEER_OMP_WAIT_POLICY-passive}"
peer_env=()  # the peer's command environment only; td3_bench runs without it
if [ -n "$coretype" ]; then peer_env+=("OPENBLAS_CORETYPE=$coretype"); fi
if [ -n "$omp_wait" ]; then peer_env+=("OMP_WAIT_POLICY=$omp_wait"); fi

if [ ! -x "$bench" ]; then
  echo "compare_torch.sh: $bench missing; build it with" >&2
  echo "  cmake --preset release && cmake --build --preset release --target td3_bench" >&2
  exit 1
fi
if ! "$py" -c "import torch" 2>/dev/null; then
  echo "compare_torch.sh: $py cannot import torch (tools/setup.sh --bench)" >&2
  exit 1
fi

tmp="$(mktemp -d)"
trap 'rm -rf "$tmp"' EXIT
# Every round runs one copy, so a rebuild during the run cannot mix two versions of td3sim.
cp -p "$bench" "$tmp/td3_bench"

echo "machine: $(grep -m1 'model name' /proc/cpuinfo | cut -d: -f2- | sed 's/^ //'), $(nproc) CPUs;" \
  "load average at start: $(cut -d' ' -f1-3 /proc/loadavg)"
echo "td3_bench: $bench (built $(date -u -r "$tmp/td3_bench" '+%F %T UTC')," \
  "md5 $(md5sum <"$tmp/td3_bench" | cut -c1-12))"
echo "peer: env ${peer_env[*]} $py $peer --iterations $peer_iterations --warmup 50 --obs O --act A --threads T"

for ((round = 1; round <= rounds; round++)); do
  echo "round $round/$rounds: td3_bench" >&2
  env -u OPENBLAS_CORETYPE -u OMP_WAIT_POLICY "$tmp/td3_bench" --benchmark_format=json \
    >"$tmp/bench.$round.json" 2>"$tmp/bench.$round.err" || {
    cat "$tmp/bench.$round.err" >&2
    exit 1
  }
  for shape in "11 3" "111 8"; do
    # shellcheck disable=SC2086  # split "obs act" into $1 $2
    set -- $shape
    for t in $peer_threads; do
      echo "round $round/$rounds: torch obs=$1 act=$2 threads=$t" >&2
      env "${peer_env[@]}" "$py" "$peer" --obs "$1" --act "$2" --threads "$t" \
        --iterations "$peer_iterations" --warmup 50 >>"$tmp/peer.txt"
    done
  done
done

echo "load average at end: $(cut -d' ' -f1-3 /proc/loadavg)"
"$py" - "$tmp" "$rounds" <<'EOF'
import glob, json, re, sys

tmp, rounds = sys.argv[1], int(sys.argv[2])
sim = {}  # (obs, act, variant) -> [wall it/s, counter it/s, threads, GFLOP/s], best over rounds
peak = 0.0  # the core's fp32 FMA peak, GFLOP/s, best over rounds
for path in sorted(glob.glob(f"{tmp}/bench.*.json")):
    for b in json.load(open(path))["benchmarks"]:
        if b.get("run_type") != "iteration":
            continue
        if b["name"].startswith("BM_CoreFmaPeak"):
            peak = max(peak, b["GFLOP/s"])
            continue
        m = re.search(r"obs:(\d+)/act:(\d+)/variant:(\d)/threads:(\d)", b["name"])
        if not m:
            continue
        key = tuple(int(g) for g in m.groups()[:3])
        threads = int(m.group(4))
        scale = {"ns": 1e9, "us": 1e6, "ms": 1e3, "s": 1.0}[b["time_unit"]]
        wall = scale / b["real_time"]
        best = sim.setdefault(key, [0.0, 0.0, 1, 0.0])
        if wall > best[0]:
            best[0], best[2] = wall, threads
        if threads == 1:
            best[1] = max(best[1], b["iterations/s"])
            best[3] = max(best[3], b["GFLOP/s"])
peer, blas = {}, set()  # (obs, act) -> {threads: [wall it/s, CPU it/s]}, best over rounds
for line in open(f"{tmp}/peer.txt"):
    f = dict(kv.split("=", 1) for kv in line.split()[1:])
    d = peer.setdefault((int(f["obs"]), int(f["act"])), {})
    t = int(f["threads"])
    best = d.setdefault(t, [0.0, 0.0])  # best wall-clock and best per-CPU-second rate
    best[0] = max(best[0], float(f["iterations/s"]))
    best[1] = max(best[1], float(f["cpu_iterations/s"]))
    blas.add(f"{f.get('blas')} core={f.get('core')} critic={f.get('critic')} "
             f"omp_wait={f.get('omp_wait')}")

print(f"peer BLAS: {', '.join(sorted(blas))}")
print(f"core fp32 FMA peak (BM_CoreFmaPeak): {peak:.1f} GFLOP/s")
print(f"best of {rounds} round(s). Each cell: it/s wall-clock at the best thread count (which), "
      "[it/s per CPU second at 1 thread: td3sim's counter, the peer's process time], "
      "{the 1-thread iteration's GEMM GFLOP/s per CPU second as a % of the core's peak}. "
      "Ratios: per CPU second at 1 thread each")
hdr = ("shape", "td3sim fp32", "td3sim BFP12-TS1", "td3sim BFP24", "torch (best threads)",
       "torch per threads", "fp32/torch (>= 1.6)", "BFP12-TS1/fp32 time (<= 1.0)",
       "BFP24/fp32 time (<= 1.5)")
rows = []
for (obs, act), name in (((11, 3), "Hopper 11/3"), ((111, 8), "Ant 111/8")):
    cells = [sim.get((obs, act, v)) for v in (0, 1, 2)]
    d = peer.get((obs, act), {})
    if not all(cells) or 1 not in d:
        rows.append((name, "missing") + ("",) * (len(hdr) - 2))
        continue
    fp32, lite, bfp24 = cells
    bt = max(d, key=lambda t: d[t][0])

    def cell(c):
        share = f" {{{100 * c[3] / peak:.0f}%}}" if peak else ""
        return f"{c[0]:.1f} ({c[2]} thr) [{c[1]:.1f}]{share}"

    rows.append((name, cell(fp32), cell(lite), cell(bfp24),
                 f"{d[bt][0]:.1f} ({bt} thr) [{d[1][1]:.1f}]",
                 " ".join(f"{t}:{d[t][0]:.1f}" for t in sorted(d)),
                 f"{fp32[1] / d[1][1]:.2f}", f"{fp32[1] / lite[1]:.2f}",
                 f"{fp32[1] / bfp24[1]:.2f}"))
widths = [max(len(r[i]) for r in rows + [hdr]) for i in range(len(hdr))]
for r in [hdr, tuple("-" * w for w in widths)] + rows:
    print("| " + " | ".join(c.ljust(w) for c, w in zip(r, widths)) + " |")
EOF
