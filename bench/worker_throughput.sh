#!/usr/bin/env bash
# Worker throughput, parallel efficiency and storage share (not part of CI; no pass/fail).
#
#   bench/worker_throughput.sh [BUILD_DIR] [RUNS] [DURATION_S] [REPEATS]   defaults: build-test 8 300 1
#
# Runs the same job (RUNS runs of DURATION_S simulated seconds each, the seed-paper controller at
# one turbulent wind level; every run samples its own turbulence intensity, mean wind and tether
# mass, so every run trims and computes its own altitude maxima, as a robustness job does) with
# `autogyro run --threads 1` and `--threads 2` into fresh databases, then prints:
#   throughput [runs/min] for each thread count (runs / worker wall time),
#   speedup = rate(2 threads) / rate(1 thread), parallel efficiency = speedup / 2,
#   CPU efficiency = CPU seconds of the 1-thread process / CPU seconds of the 2-thread process
#     (the parallel overhead alone; unlike the wall-clock figures it is not spoiled by other load),
#   storage share = time inside ResultsStore::store_results / worker wall time (and all store calls),
# and checks that both databases hold the same results (export CSVs identical).
# With REPEATS > 1 the thread counts alternate (1, 2, 1, 2, ...) and the fastest of each is kept.
# Wall-clock figures are only meaningful on an otherwise idle machine with >= 2 cores: the load
# average is printed with every measurement.
set -euo pipefail
cd "$(dirname "$0")/.."
build=${1:-build-test}
runs=${2:-8}
duration=${3:-300}
repeats=${4:-1}
autogyro="$build/jobs/autogyro"
[ -x "$autogyro" ] || { echo "no $autogyro: build first (cmake --build $build --target autogyro)" >&2; exit 2; }
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT

cat > "$work/bench.toml" <<EOF
[job]
name = "worker-throughput"
runs = $runs
seed = 20250917
sampling = "latin_hypercube"

[scenario]
name = "bench"
duration_s = $duration
[scenario.wind]
speeds_m_s = [10.0]
change_times_s = []
[scenario.wind.turbulence]
model = "kaimal"
intensity = 0.05
[scenario.controller]
mode = "adaptive"
hold_pitch_deg = 10.0
hold_until_s = 60.0

[[vary]]
key = "wind.turbulence.intensity"
distribution = "uniform"
low = 0.03
high = 0.08
[[vary]]
key = "wind.speeds_m_s[0]"
distribution = "uniform"
low = 9.5
high = 10.5
[[vary]]
key = "model.tether_mass_per_length_kg_m"
distribution = "normal"
mean = 0.01
sd = 0.001

[record]
series_period_s = 10.0
EOF

echo "host: $(hostname), $(nproc) cores, load average $(cut -d' ' -f1-3 /proc/loadavg)"
echo "job: $runs runs x $duration s simulated (rk4 at 10 ms), series every 10 s"
python3 - "$autogyro" "$work" "$runs" "$repeats" <<'EOF'
import os, re, resource, subprocess, sys
autogyro, work, runs, repeats = sys.argv[1], sys.argv[2], int(sys.argv[3]), int(sys.argv[4])
line_pattern = re.compile(r"failed in ([0-9.]+) s .*storage ([0-9.e+-]+) % of the time \(([0-9.]+) s storing results\)")
best = {}
for repeat in range(repeats):
    for threads in (1, 2):
        db = f"{work}/t{threads}.db"
        for suffix in ("", "-wal", "-shm"):
            if os.path.exists(db + suffix):
                os.remove(db + suffix)
        before = resource.getrusage(resource.RUSAGE_CHILDREN)
        out = subprocess.run([autogyro, "run", f"{work}/bench.toml", "--db", db, "--threads", str(threads)],
                             check=True, capture_output=True, text=True).stdout
        after = resource.getrusage(resource.RUSAGE_CHILDREN)
        cpu = (after.ru_utime - before.ru_utime) + (after.ru_stime - before.ru_stime)
        line = next(l for l in out.splitlines() if l.startswith("worker "))
        wall, storage, store = map(float, line_pattern.search(line).groups())
        load = open("/proc/loadavg").read().split()[0]
        print(f"threads {threads} (load {load}, {cpu:.1f} CPU s): {line}", flush=True)
        if threads not in best or wall < best[threads]["wall"]:
            best[threads] = dict(wall=wall, storage=storage, store=store, cpu=cpu)
        subprocess.run([autogyro, "export", "1", "--csv", f"{work}/t{threads}.csv", "--db", db], check=True,
                       capture_output=True)
one, two = best[1], best[2]
if repeats > 1:
    print(f"fastest of {repeats} for each thread count:")
r1, r2 = 60 * runs / one["wall"], 60 * runs / two["wall"]
print(f"throughput: {r1:.2f} runs/min on 1 thread, {r2:.2f} runs/min on 2 threads")
print(f"speedup 2 threads / 1 thread: {r2 / r1:.2f}; parallel efficiency: {100 * r2 / r1 / 2:.0f} %")
print(f"CPU efficiency (CPU s on 1 thread / CPU s on 2 threads): {100 * one['cpu'] / two['cpu']:.0f} %")
print(f"time in store_results / worker wall time: {100 * one['store'] / one['wall']:.3f} % (1 thread), "
      f"{100 * two['store'] / two['wall']:.3f} % (2 threads)")
print(f"all store calls (claims, heartbeats, stores, releases): {one['storage']} % and {two['storage']} % of the wall time")
EOF
if cmp -s "$work/t1.csv" "$work/t2.csv"; then
  echo "results: identical with 1 and 2 threads (export CSVs equal)"
else
  echo "results: DIFFER between 1 and 2 threads" >&2
  exit 1
fi
