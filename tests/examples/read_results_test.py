#!/usr/bin/env python3
"""CTest ReadResults.MatchesExport: examples/read_results.py against `autogyro export`.

Builds a small results database with the real binary (a tiny job of two 20 s flights), runs the
reader on it and checks every run, metric and series sample it prints against the CSV files of
`autogyro export --csv` and `--series` (numbers compared as floats, exactly).

    read_results_test.py AUTOGYRO READER WORKDIR
"""
import csv
import os
import shutil
import subprocess
import sys

SPEC = """[job]
name = "reader"
runs = 2
seed = 11
sampling = "latin_hypercube"
[[vary]]
key = "controller.adaptive.k1"
distribution = "uniform"
low = -0.0004
high = -0.0002
[record]
series_period_s = 5.0
[scenario]
name = "reader"
duration_s = 20.0
[scenario.wind]
speeds_m_s = [10.0]
change_times_s = []
[scenario.wind.turbulence]
intensity = 0.02
[scenario.controller]
hold_pitch_deg = 10.0
hold_until_s = 10.0
"""


def run(arguments):
    result = subprocess.run(arguments, capture_output=True, text=True)
    if result.returncode != 0:
        sys.exit("%s: exit %d\n%s%s" % (" ".join(arguments), result.returncode, result.stdout, result.stderr))
    return result.stdout


def value(text):
    return None if text == "" else float(text)


def main():
    autogyro, reader, workdir = sys.argv[1:4]
    shutil.rmtree(workdir, ignore_errors=True)
    os.makedirs(workdir)
    spec = os.path.join(workdir, "reader.toml")
    with open(spec, "w") as f:
        f.write(SPEC)
    db = os.path.join(workdir, "R.db")
    run([autogyro, "run", spec, "--db", db, "--threads", "1"])
    run([autogyro, "export", "1", "--db", db, "--csv", os.path.join(workdir, "runs.csv"),
         "--series", os.path.join(workdir, "series.csv")])
    with open(os.path.join(workdir, "runs.csv")) as f:
        runs = list(csv.DictReader(f))
    with open(os.path.join(workdir, "series.csv")) as f:
        series = list(csv.DictReader(f))

    failures = []
    for run_index, channel in ((0, "z_m"), (1, "wind_m_s")):
        lines = run([sys.executable, reader, db, "1", "--run", str(run_index), "--series", channel]).splitlines()
        printed_runs = [line.split() for line in lines if line.startswith("run ")]
        printed_metrics = [line.split() for line in lines if line.startswith("metric ")]
        header = [line for line in lines if line.startswith("series ")]
        at = lines.index(header[0]) if header else len(lines)
        samples = [line.split(" ") for line in lines[at + 1:]]

        if len(printed_runs) != len(runs):
            failures.append("runs: printed %d, exported %d" % (len(printed_runs), len(runs)))
        for printed, exported in zip(printed_runs, runs):
            if printed[1] != exported["run_index"] or printed[2] != "seed=" + exported["seed"] or \
                    printed[3] != "status=" + exported["status"]:
                failures.append("run %s: %s against %s" % (exported["run_index"], printed, exported))
        exported_metrics = {(int(r["run_index"]), name): value(r[name]) for r in runs for name in r
                            if name not in ("run_index", "seed", "status", "failure_reason", "controller.adaptive.k1")}
        printed_table = {(int(m[1]), m[2]): value(m[3] if len(m) > 3 else "") for m in printed_metrics}
        if printed_table != exported_metrics:
            failures.append("metrics differ: %d printed, %d exported" % (len(printed_table), len(exported_metrics)))

        wanted = [r for r in series if int(r["run"]) == run_index and r["series"] == channel]
        if not header or header[0] != "series run=%d name=%s unit=%s samples=%d" % (
                run_index, channel, wanted[0]["unit"] if wanted else "?", len(wanted)):
            failures.append("series header %s, exported %d samples" % (header, len(wanted)))
        if len(samples) != len(wanted) or not wanted:
            failures.append("series %s run %d: printed %d samples, exported %d" % (channel, run_index, len(samples), len(wanted)))
        for printed, exported in zip(samples, wanted):
            if float(printed[0]) != float(exported["time_s"]) or value(printed[1]) != value(exported["value"]):
                failures.append("series %s run %d: %s against %s" % (channel, run_index, printed, exported))
                break
    if failures:
        sys.exit("\n".join(failures))
    print("read_results.py matches autogyro export: %d runs, %d series samples" % (len(runs), len(series)))


if __name__ == "__main__":
    main()
