#!/usr/bin/python3
"""autogyro serve in a real browser: Debian's Chromium driven by Selenium (python3-selenium,
chromium-driver) opens the dashboard while a worker inside the server flies a job, sees the
progress advance without a reload, opens a job page, a campaign's live page and a comparison,
and finds no console errors.

Usage: dashboard_browser_test.py AUTOGYRO WORKDIR
Exit 0 pass, 1 fail, 77 skipped (Selenium, ChromeDriver or Chromium missing: says why).
Run with /usr/bin/python3, the interpreter that sees Debian's Python packages.
"""
import os
import re
import shutil
import signal
import subprocess
import sys
import time

SKIP = 77

BATCH = """[job]
name = "browser <b>batch</b>"
runs = 8
seed = 3
[scenario]
name = "short"
duration_s = 900.0
[scenario.wind]
speeds_m_s = [10.0]
change_times_s = []
[scenario.controller]
hold_pitch_deg = 10.0
hold_until_s = 60.0
"""

CAMPAIGN = """[campaign]
name = "browser campaign"
seed = 4
algorithm = "LN_COBYLA"
max_evaluations = 4
stages = [2]
validation_seeds = 2
[scenario]
name = "short"
duration_s = 60.0
[scenario.wind]
speeds_m_s = [10.0]
change_times_s = []
[scenario.controller]
hold_until_s = 20.0
[[variable]]
key = "kp2"
lower = 20
upper = 400
[objective]
metric = "altitude_deficit_mean_m"
"""


def run(command, **kwargs):
    result = subprocess.run(command, capture_output=True, text=True, **kwargs)
    if result.returncode != 0:
        raise SystemExit(f"FAIL: {' '.join(command)} exited {result.returncode}: {result.stderr[-2000:]}")
    return result


def main():
    autogyro, workdir = sys.argv[1], sys.argv[2]
    try:
        from selenium import webdriver
        from selenium.webdriver.chrome.service import Service
        from selenium.webdriver.common.by import By
    except ImportError as error:
        print(f"SKIP: Selenium is not installed for {sys.executable} ({error}); scripts/install-deps installs python3-selenium")
        return SKIP
    driver_path = shutil.which("chromedriver") or "/usr/bin/chromedriver"
    browser_path = shutil.which("chromium") or "/usr/bin/chromium"
    if not os.path.exists(driver_path) or not os.path.exists(browser_path):
        print(f"SKIP: no ChromeDriver ({driver_path}) or Chromium ({browser_path}); scripts/install-deps installs them")
        return SKIP

    shutil.rmtree(workdir, ignore_errors=True)
    os.makedirs(workdir)
    db = os.path.join(workdir, "R.db")
    for name, text in (("batch.toml", BATCH), ("campaign.toml", CAMPAIGN)):
        with open(os.path.join(workdir, name), "w") as spec:
            spec.write(text)
    run([autogyro, "--quiet", "tune", os.path.join(workdir, "campaign.toml"), "--db", db, "--threads", "1"])  # job 1
    run([autogyro, "submit", os.path.join(workdir, "batch.toml"), "--db", db])  # job 2: the server's worker flies it
    run([autogyro, "submit", os.path.join(workdir, "batch.toml"), "--db", db])  # job 3, the same design, flown now
    run([autogyro, "--quiet", "worker", "--once", "--accept-failures", "--job", "3", "--db", db])

    server = subprocess.Popen([autogyro, "--quiet", "serve", "--db", db, "--listen", "127.0.0.1:0", "--workers", "1"],
                              stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    driver = None
    try:
        line = server.stdout.readline()
        match = re.search(r"http://127\.0\.0\.1:(\d+)/", line)
        if not match:
            raise SystemExit(f"FAIL: serve printed no address: {line!r} {server.stderr.read()[-2000:]}")
        base = f"http://127.0.0.1:{match.group(1)}"

        options = webdriver.ChromeOptions()
        options.binary_location = browser_path
        for flag in ("--headless", "--no-sandbox", "--disable-gpu", "--disable-quic", "--no-first-run",
                     "--disable-background-networking", "--disable-component-update", "--disable-sync",
                     f"--user-data-dir={os.path.join(workdir, 'chromium-profile')}"):
            options.add_argument(flag)
        options.set_capability("goog:loggingPrefs", {"browser": "ALL"})
        try:
            driver = webdriver.Chrome(service=Service(driver_path), options=options)
        except Exception as error:  # a driver that cannot start Chromium here
            print(f"SKIP: ChromeDriver could not start Chromium: {error}")
            return SKIP
        driver.set_page_load_timeout(60)

        def wait_for(condition, what, timeout=60):
            deadline = time.time() + timeout
            while time.time() < deadline:
                value = condition()
                if value:
                    return value
                time.sleep(0.25)
            raise SystemExit(f"FAIL: {what} within {timeout} s; page: {driver.page_source[:1500]}")

        def counts(job):
            rows = driver.find_elements(By.CSS_SELECTOR, f'#jobs-body tr[data-job="{job}"] .progress-counts')
            return rows[0].text if rows else ""

        def done_of(job):
            found = re.match(r"(\d+) done", counts(job))
            return int(found.group(1)) if found else -1

        # The dashboard: the batch's progress advances in place while the worker flies it.
        driver.get(base + "/")
        wait_for(lambda: counts(2), "the dashboard listing job 2")
        driver.execute_script("window.autogyroMarker = 'no reload';")
        first = done_of(2)
        wait_for(lambda: done_of(2) > first, f"job 2's done count rising past {first} without a reload", timeout=120)
        if driver.execute_script("return window.autogyroMarker;") != "no reload":
            raise SystemExit("FAIL: the dashboard reloaded to update")
        headline = driver.find_element(By.ID, "summary-headline").text
        if "3 jobs" not in headline:
            raise SystemExit(f"FAIL: the dashboard's answer does not count the jobs: {headline!r}")
        if "<b>" in driver.find_element(By.ID, "jobs-body").get_attribute("innerHTML").replace("&lt;b&gt;", ""):
            raise SystemExit("FAIL: a job name was inserted as HTML")
        print(f"dashboard: job 2 went from {first} to {done_of(2)} done without a reload; {headline}")

        # A job page, built on demand from the database.
        driver.get(base + "/jobs/2")
        wait_for(lambda: driver.find_elements(By.ID, "verdict"), "job 2's page with its verdict")
        if "Job 2" not in driver.title:
            raise SystemExit(f"FAIL: job page title {driver.title!r}")
        print(f"job page: {driver.title!r}, {len(driver.find_elements(By.TAG_NAME, 'svg'))} figures")

        # The campaign's live page draws its evaluations.
        driver.get(base + "/campaigns/1")
        wait_for(lambda: driver.find_elements(By.CSS_SELECTOR, "#chart circle"), "the campaign's evaluations drawn")
        best = wait_for(lambda: driver.find_element(By.ID, "campaign-best").text.startswith("best feasible") and
                        driver.find_element(By.ID, "campaign-best").text, "the campaign's best so far")
        print(f"campaign page: {len(driver.find_elements(By.CSS_SELECTOR, '#chart circle'))} evaluations drawn; {best}")

        # A comparison of the two batch jobs (same design).
        driver.get(base + "/compare?a=2&b=3")
        wait_for(lambda: driver.find_elements(By.ID, "verdict"), "the comparison page's verdict")
        print(f"comparison page: {driver.title!r}")

        errors = [entry for entry in driver.get_log("browser") if entry.get("level") == "SEVERE"]
        if errors:
            raise SystemExit(f"FAIL: console errors: {errors}")
        print("no console errors")
    finally:
        if driver is not None:
            driver.quit()
        server.send_signal(signal.SIGINT)
        try:
            code = server.wait(timeout=120)
        except subprocess.TimeoutExpired:
            server.kill()
            raise SystemExit("FAIL: serve did not stop on SIGINT")
    if code != 0:
        raise SystemExit(f"FAIL: serve exited {code} on SIGINT: {server.stderr.read()[-2000:]}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
