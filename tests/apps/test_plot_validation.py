#!/usr/bin/env python3
"""scripts/plot_validation.py over runs at two size ratios: the seed's Fig. 7b
(n+ and n- against alpha) with the least-squares line through the runs'
window averages, which the test sets (copies of the stored run with their
shares and size ratio changed): n+ = 30 % at alpha 2 and 36 % at alpha 5 is
26 % + 2 % per unit alpha; n- = 70 % and 64 %, 74 % - 2 %.

usage: test_plot_validation.py SOURCE_DIR WORK_DIR
"""

import json
import os
import re
import shutil
import subprocess
import sys

source, work = (os.path.abspath(a) for a in sys.argv[1:3])
shutil.rmtree(work, ignore_errors=True)
os.makedirs(work)
stored = os.path.join(source, "tests", "data", "dem_alpha5_n1000_seed1")
runs = []
for alpha, active in ((2, 0.30), (5, 0.36)):
    run = os.path.join(work, f"alpha{alpha}")
    shutil.copytree(stored, run)
    with open(os.path.join(run, "summary.json")) as handle:
        summary = json.load(handle)
    summary["parameters"]["Sample"]["Size ratio"] = alpha
    summary["dem"]["observables"]["average"]["active_share"] = active
    summary["dem"]["observables"]["average"]["passive_share"] = 1 - active
    with open(os.path.join(run, "summary.json"), "w") as handle:
        json.dump(summary, handle)
    runs.append(run)

result = subprocess.run([sys.executable, os.path.join(source, "scripts", "plot_validation.py")]
                        + runs + ["--figures", os.path.join(work, "validation")],
                        capture_output=True, text=True)
failures = []
if result.returncode != 0:
    failures.append(f"exit {result.returncode}: {result.stderr}")
for name, intercept, slope in (("active n+", 26, 2), ("passive n-", 74, -2)):
    pattern = rf"\| {re.escape(name)} against alpha \| ([-0-9.]+) % \| ([-+0-9.]+) % per unit"
    line = re.search(pattern, result.stdout)
    if not line:
        failures.append(f"no fitted line of {name} in: {result.stdout}")
    elif abs(float(line[1]) - intercept) > 1e-3 or abs(float(line[2]) - slope) > 1e-3:
        failures.append(f"{name}: {line[1]} % + {line[2]} % alpha, not {intercept} + {slope}")
if not os.path.getsize(os.path.join(work, "validation_shares_by_alpha.png")) > 1000:
    failures.append("validation_shares_by_alpha.png missing")
for failure in failures:
    print("FAIL:", failure)
print("ok" if not failures else f"{len(failures)} failure(s)")
sys.exit(1 if failures else 0)
