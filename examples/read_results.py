#!/usr/bin/env python3
"""Read an autogyro results database with Python's standard library only (docs/results-schema.md).

    python3 examples/read_results.py results/autogyro.db            # the jobs in the file
    python3 examples/read_results.py results/autogyro.db 1          # job 1: runs, metrics, one series
    python3 examples/read_results.py results/autogyro.db 1 --run 0 --series z_m

Prints the job's runs (index, seed, status, failure reason), each run's metrics, and one series
of one run decoded from its BLOB (little-endian float64) as "time_s value" lines. Numbers are
printed with repr(), which reads back to the same float, so the output can be compared exactly
with `autogyro export JOB --csv/--series`. The file is opened read-only.
"""
import argparse
import sqlite3
import struct
import sys

# Series names written before issue 14 (storage/series_names.h) and their current names.
LEGACY_SERIES = {"u_1_nm": "u_1_n_m", "u_2_nm": "u_2_n_m", "wind_mps": "wind_m_s", "mean_wind_mps": "mean_wind_m_s"}


def unsigned(value):
    """Seeds are 64-bit unsigned, stored as the signed integer with the same bits."""
    return value + (1 << 64) if value < 0 else value


def number(value):
    return "" if value is None else repr(float(value))


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("database")
    parser.add_argument("job", nargs="?", type=int)
    parser.add_argument("--run", type=int, help="run whose series to decode (default: the first with series)")
    parser.add_argument("--series", default="z_m", help="series to decode (default: z_m)")
    args = parser.parse_args()

    db = sqlite3.connect("file:%s?mode=ro" % args.database, uri=True)
    if args.job is None:
        for job_id, kind, name, status, runs in db.execute("SELECT id, kind, name, status, run_count FROM job ORDER BY id"):
            print("job %d %s %r %s runs=%d" % (job_id, kind, name, status, runs))
        return 0

    job = db.execute("SELECT kind, name, status, run_count FROM job WHERE id = ?", (args.job,)).fetchone()
    if job is None:
        print("no job %d in %s" % (args.job, args.database), file=sys.stderr)
        return 2
    print("job %d %s %r %s runs=%d" % (args.job, job[0], job[1], job[2], job[3]))

    print("runs:")
    for run_index, seed, status, reason in db.execute(
            "SELECT run_index, seed, status, failure_reason FROM run WHERE job_id = ? ORDER BY run_index", (args.job,)):
        print("run %d seed=%d status=%s reason=%s" % (run_index, unsigned(seed), status, reason or ""))

    print("metrics:")
    for run_index, name, value in db.execute(
            "SELECT run_index, name, value FROM metric WHERE job_id = ? ORDER BY run_index, name", (args.job,)):
        print("metric %d %s %s" % (run_index, name, number(value)))

    # The wanted channel, also under its legacy name in files written before the renames.
    names = [args.series] + [old for old, new in LEGACY_SERIES.items() if new == args.series]
    marks = ",".join("?" * len(names))
    query = ("SELECT run_index, channel, unit, t0, dt, sample_count, dtype, data FROM series "
             "WHERE job_id = ? AND channel IN (%s)" % marks)
    parameters = [args.job] + names
    if args.run is not None:
        query += " AND run_index = ?"
        parameters.append(args.run)
    row = db.execute(query + " ORDER BY run_index LIMIT 1", parameters).fetchone()
    if row is None:
        print("no series %s in job %d" % (args.series, args.job), file=sys.stderr)
        return 2
    run_index, channel, unit, t0, dt, count, dtype, data = row
    if dtype != "f64le" or len(data) != 8 * count:
        print("series %s of run %d: unknown encoding" % (channel, run_index), file=sys.stderr)
        return 2
    samples = struct.unpack("<%dd" % count, data)
    print("series run=%d name=%s unit=%s samples=%d" % (run_index, LEGACY_SERIES.get(channel, channel), unit, count))
    for k, value in enumerate(samples):
        print("%s %s" % (repr(t0 + k * dt), number(None if value != value else value)))
    return 0


if __name__ == "__main__":
    sys.exit(main())
