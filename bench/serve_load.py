#!/usr/bin/python3
"""The cost of `autogyro serve` under polling (issue 27's targets), measured, not asserted:

  1. 50 clients polling /api/dashboard once a second (with the cursor, as the dashboard does) for
     SECONDS: the server's CPU time per wall second (target: under 10 % of one core);
  2. a worker's throughput on the same file with the server and the 50 pollers running against
     without them (target: within 5 %).

Usage: bench/serve_load.py AUTOGYRO DATABASE [SECONDS] [RUNS]
  DATABASE: the file to serve (e.g. the main job's results/autogyro.db); the throughput part
  works a new job of RUNS 20 s flights in a copy of it. Prints one line per figure.
"""
import http.client
import json
import os
import re
import shutil
import subprocess
import sys
import tempfile
import threading
import time

SPEC = """[job]
name = "throughput probe"
runs = {runs}
seed = 5
[[vary]]
key = "controller.adaptive.k1"
distribution = "uniform"
low = -0.0004
high = -0.0002
[scenario]
name = "short"
duration_s = 20.0
[scenario.wind]
speeds_m_s = [10.0]
change_times_s = []
[scenario.controller]
hold_pitch_deg = 10.0
hold_until_s = 10.0
"""


def cpu_seconds(pid):
    with open(f"/proc/{pid}/stat") as stat:
        fields = stat.read().rsplit(")", 1)[1].split()
    return (int(fields[11]) + int(fields[12])) / os.sysconf("SC_CLK_TCK")


def start_server(autogyro, db):
    server = subprocess.Popen([autogyro, "--quiet", "serve", "--db", db, "--listen", "127.0.0.1:0"],
                              stdout=subprocess.PIPE, stderr=subprocess.DEVNULL, text=True)
    port = int(re.search(r":(\d+)/", server.stdout.readline()).group(1))
    return server, port


def pollers(port, count, stop, answers):
    def poll():
        connection = http.client.HTTPConnection("127.0.0.1", port, timeout=30)
        cursor = ""
        while not stop.is_set():
            started = time.time()
            connection.request("GET", "/api/dashboard?after=" + cursor)
            body = json.loads(connection.getresponse().read())
            cursor = body["cursor"]
            answers.append(time.time() - started)
            stop.wait(max(0.0, 1.0 - (time.time() - started)))
    threads = [threading.Thread(target=poll, daemon=True) for _ in range(count)]
    for thread in threads:
        thread.start()
    return threads


def work(autogyro, db, runs):
    with open(os.path.join(os.path.dirname(db), "probe.toml"), "w") as spec:
        spec.write(SPEC.format(runs=runs))
    subprocess.run([autogyro, "submit", spec.name, "--db", db], check=True, capture_output=True)
    started = time.time()
    subprocess.run([autogyro, "--quiet", "worker", "--once", "--threads", "1", "--db", db], check=True, capture_output=True)
    return time.time() - started


def main():
    autogyro, database = sys.argv[1], sys.argv[2]
    seconds = float(sys.argv[3]) if len(sys.argv) > 3 else 30.0
    runs = int(sys.argv[4]) if len(sys.argv) > 4 else 200

    server, port = start_server(autogyro, database)
    stop, answers = threading.Event(), []
    threads = pollers(port, 50, stop, answers)
    time.sleep(2.0)  # every poller has asked once
    before, started = cpu_seconds(server.pid), time.time()
    time.sleep(seconds)
    used, wall = cpu_seconds(server.pid) - before, time.time() - started
    stop.set()
    for thread in threads:
        thread.join()
    server.terminate()
    server.wait()
    answers.sort()
    print(f"50 pollers, 1/s, {wall:.0f} s: server CPU {100 * used / wall:.1f} % of one core "
          f"({len(answers)} answers, median {1000 * answers[len(answers) // 2]:.1f} ms, "
          f"P95 {1000 * answers[int(0.95 * len(answers))]:.1f} ms)")

    scratch = tempfile.mkdtemp(prefix="autogyro-serve-load-")
    try:
        alone_db = os.path.join(scratch, "alone.db")
        shutil.copy(database, alone_db)
        alone = work(autogyro, alone_db, runs)
        loaded_db = os.path.join(scratch, "loaded.db")
        shutil.copy(database, loaded_db)
        server, port = start_server(autogyro, loaded_db)
        stop, answers = threading.Event(), []
        threads = pollers(port, 50, stop, answers)
        loaded = work(autogyro, loaded_db, runs)
        stop.set()
        for thread in threads:
            thread.join()
        server.terminate()
        server.wait()
        print(f"worker, 1 thread, {runs} flights of 20 s: {runs / alone:.1f} runs/s alone, {runs / loaded:.1f} runs/s with "
              f"the server and 50 pollers ({100 * (loaded / alone - 1):+.1f} % time)")
    finally:
        shutil.rmtree(scratch, ignore_errors=True)


if __name__ == "__main__":
    main()
