#!/usr/bin/env python3
"""The cost of recording a flight log: `alight sim --json` over seeds with and without `--log`
(stand-in camera, no images), each trial's own `wall_time_s` (the trial loop, writing included;
not the process start). Prints the medians and their ratio, and one JSON line.

    python3 scripts/log_overhead.py [--scenario mbzirc2017] [--seeds 20]

ALIGHT_BIN names another binary than target/release/alight. Standard library only.
"""

import argparse
import json
import os
import statistics
import subprocess
import tempfile

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
ALIGHT = os.environ.get("ALIGHT_BIN") or os.path.join(ROOT, "target", "release", "alight")


def wall(args):
    out = subprocess.run([ALIGHT, "sim", "--json"] + args, check=True, capture_output=True, text=True)
    return json.loads(out.stdout.strip().splitlines()[-1])["wall_time_s"]


def main():
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--scenario", default="mbzirc2017")
    p.add_argument("--seeds", type=int, default=20)
    a = p.parse_args()
    plain, logged, sizes = [], [], []
    with tempfile.TemporaryDirectory() as d:
        for seed in range(1, a.seeds + 1):
            base = ["--scenario", a.scenario, "--seed", str(seed)]
            plain.append(wall(base))
            path = os.path.join(d, f"{seed}.mcap")
            logged.append(wall(base + ["--log", path]))
            sizes.append(os.path.getsize(path))
    ratios = [l / p for p, l in zip(plain, logged)]
    result = {
        "scenario": a.scenario,
        "seeds": a.seeds,
        "plain_wall_s_median": statistics.median(plain),
        "logged_wall_s_median": statistics.median(logged),
        "ratio_median": statistics.median(ratios),
        "ratio_max": max(ratios),
        "log_bytes_median": statistics.median(sizes),
    }
    print(f"{a.scenario}, {a.seeds} seeds: without a log {result['plain_wall_s_median'] * 1e3:.1f} ms, "
          f"with {result['logged_wall_s_median'] * 1e3:.1f} ms a trial (median); ratio median "
          f"{result['ratio_median']:.2f}, max {result['ratio_max']:.2f}; "
          f"{result['log_bytes_median'] / 1e6:.1f} MB a log")
    print(json.dumps(result))


if __name__ == "__main__":
    main()
