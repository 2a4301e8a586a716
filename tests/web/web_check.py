#!/usr/bin/python3
"""The live web view in a real browser: headless Chromium driven by Selenium (Debian's
python3-selenium and chromium-driver). Loads the page, waits for pushed snapshots, checks
that the gliders' positions change between snapshots (and, as asked, that thermals, a time
series and a sweep's progress show), saves a screenshot, and prints what it saw as JSON.

Usage: web_check.py URL SCREENSHOT [--aircraft N] [--thermals] [--sweep]
Says "the page is live" on stderr once the event stream is open. --sweep records each
progress line shown until the sweep completes.
Exit 0 when every check holds; otherwise 1 and the reason on stderr."""
import argparse
import json
import sys
import tempfile
import time

from selenium import webdriver
from selenium.webdriver.chrome.service import Service
from selenium.webdriver.common.by import By
from selenium.common.exceptions import WebDriverException

parser = argparse.ArgumentParser()
parser.add_argument("url")
parser.add_argument("screenshot")
parser.add_argument("--aircraft", type=int, default=0)
parser.add_argument("--thermals", action="store_true")
parser.add_argument("--sweep", action="store_true")
args = parser.parse_args()

options = webdriver.ChromeOptions()
options.binary_location = "/usr/bin/chromium"
for flag in ("--headless=new", "--no-sandbox", "--disable-gpu", "--disable-dev-shm-usage", "--disable-quic",
             "--no-first-run", "--disable-background-networking", "--disable-component-update", "--disable-sync",
             "--window-size=1400,900"):
    options.add_argument(flag)
profile = tempfile.TemporaryDirectory()
options.add_argument(f"--user-data-dir={profile.name}")
driver = webdriver.Chrome(service=Service("/usr/bin/chromedriver"), options=options)
seen = {}


def fail(why):
    driver.save_screenshot(args.screenshot)
    print(json.dumps(seen))
    print(f"web_check: {why}", file=sys.stderr)
    driver.quit()
    sys.exit(1)


def wait_for(what, predicate, timeout_s=30):
    deadline = time.time() + timeout_s
    while time.time() < deadline:
        value = predicate()
        if value:
            return value
        time.sleep(0.1)
    fail(f"timed out waiting for {what}")


def text(element_id):
    return driver.execute_script("const e = document.getElementById(arguments[0]); return e ? e.textContent : '';",
                                 element_id)


def positions():
    # One script call reads the whole list: the page rebuilds it on every snapshot, so element handles go stale.
    rows = driver.execute_script(
        "return Array.from(document.querySelectorAll('#aircraft-list li'))"
        ".map(li => [li.dataset.id, li.dataset.x, li.dataset.y]);")
    return {row[0]: (row[1], row[2]) for row in rows}


try:
    deadline = time.time() + 30
    while True:  # the server may still be starting
        try:
            driver.get(args.url)
            break
        except WebDriverException:
            if time.time() > deadline:
                raise
            time.sleep(0.2)
    seen["title"] = driver.title
    wait_for("the event stream", lambda: driver.find_element(By.ID, "status").get_attribute("data-state") == "live")
    print("web_check: the page is live", file=sys.stderr, flush=True)
    if args.aircraft:
        wait_for("two snapshots", lambda: int(text("updates")) >= 2)
        wait_for(f"{args.aircraft} aircraft", lambda: int(text("aircraft-count")) >= args.aircraft)
        first = positions()
        seen["aircraft"] = len(first)
        moved = wait_for("a glider to move", lambda: [i for i, p in positions().items() if i in first and p != first[i]])
        seen["moved"] = sorted(moved)
        series = lambda: int(driver.find_element(By.ID, "series").get_attribute("data-points") or 0)
        wait_for("a time series", lambda: series() >= 2)
        seen["series_points"] = series()
    if args.thermals:
        seen["thermals"] = wait_for("the thermals' truth", lambda: int(text("thermal-count")))
    if args.sweep:
        # Every distinct progress line shown, until the sweep completes.
        shown = []
        def complete():
            if driver.find_element(By.ID, "sweep").is_displayed():
                line = text("sweep-text")
                if line and (not shown or shown[-1] != line):
                    shown.append(line)
            return shown and "(complete)" in shown[-1]
        wait_for("a sweep to complete", complete, timeout_s=240)
        seen["sweep"] = shown
    seen["updates"] = int(text("updates"))
    driver.save_screenshot(args.screenshot)
    print(json.dumps(seen))
finally:
    driver.quit()
