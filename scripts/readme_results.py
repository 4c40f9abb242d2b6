#!/usr/bin/env python3
"""Regenerate the README's results table from the commands it names.

Every row of the table is produced here by running its command (with `--json`) on the release
binary and formatting what it printed, so a figure in the README cannot drift from the code.

    python3 scripts/readme_results.py            # run every row, rewrite README.md's table
    python3 scripts/readme_results.py --check    # run, and fail if README.md's table differs
    python3 scripts/readme_results.py --only mission,tick   # some rows (the others kept)

The outputs of the commands are kept in target/readme-results/ (one JSON file per row). Timing
rows (detector, renderer, tick cost) vary by a few per cent from run to run and machine to
machine; accuracy rows are deterministic. ALIGHT_BIN names another binary than
target/release/alight. Standard library only.
"""

import argparse
import json
import os
import re
import subprocess
import sys
import tempfile

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
ALIGHT = os.environ.get("ALIGHT_BIN") or os.path.join(ROOT, "target", "release", "alight")
CACHE = os.path.join(ROOT, "target", "readme-results")
BEGIN = "<!-- results:begin (scripts/readme_results.py writes this table) -->"
END = "<!-- results:end -->"


def run_json(args):
    """Run `alight ARGS` and return its stdout's last JSON line."""
    out = subprocess.run([ALIGHT] + args, cwd=ROOT, check=True, capture_output=True, text=True)
    lines = [l for l in out.stdout.splitlines() if l.startswith("{")]
    if not lines:
        raise RuntimeError(f"alight {' '.join(args)} printed no JSON:\n{out.stdout}{out.stderr}")
    return json.loads(lines[-1])


def campaign(args):
    """A campaign in a fresh temporary directory; its summary."""
    with tempfile.TemporaryDirectory() as d:
        return run_json(["campaign"] + args + ["--out", os.path.join(d, "c"), "--json"])


def pct(x):
    return "—" if x is None else f"{100.0 * x:.1f} %"


def num(x, digits=1):
    return "—" if x is None else f"{x:.{digits}f}"


def row_mission():
    cmd = ["--scenario", "mbzirc2017", "--trials", "500"]
    s = campaign(cmd)
    lt, te = s["landing_time_s"], s["touchdown_error_m"]
    text = (f"{pct(s['success_rate'])} landed; median {num(lt['median'])} s, p90 {num(lt['p90'])} s; "
            f"touchdown error median {num(te['median'], 3)} m (the paper's fastest: 25.1 s)")
    return s, "`mbzirc2017` mission, 500 seeds", text, "alight campaign " + " ".join(cmd)


def row_baseline():
    cmd = ["--scenario", "mbzirc2017-baseline", "--trials", "500"]
    s = campaign(cmd)
    text = f"{pct(s['success_rate'])}; median {num(s['landing_time_s']['median'])} s"
    return s, "the paper's strategy (`mbzirc2017-baseline`)", text, "alight campaign " + " ".join(cmd)


def row_hard():
    out = {}
    for name in ["mbzirc2017-wind", "straight-road-50kmh", "unknown-road"]:
        out[name] = campaign(["--scenario", name, "--trials", "500"])
    text = " / ".join(pct(out[n]["success_rate"]) for n in out) + " (500 seeds each)"
    return (out, "wind 10 m/s / car at 50 km/h / unknown road", text,
            "alight campaign --scenario mbzirc2017-wind | straight-road-50kmh | unknown-road --trials 500")


def row_follow():
    r = run_json(["sim", "--scenario", "follow", "--json"])
    m = r["metrics"]
    text = f"RMS {num(m['follow_rms_error_m'], 3)} m, max {num(m['follow_max_error_m'], 3)} m"
    return r, "following the true car (`follow`)", text, "alight sim --scenario follow"


def row_estimation():
    r = run_json(["eval", "estimation", "--seeds", "10", "--json"])
    v = r["variants"]
    t = lambda name: v[name]["prediction_error_m"]["turns"]["2"]
    text = (f"{num(t('ukf+curvature+snap'), 3)} m with the track prior, {num(t('ukf'), 3)} m UKF, "
            f"{num(t('lkf'), 3)} m LKF")
    return r, "car UKF vs LKF, 2 s prediction in turns", text, "alight eval estimation --seeds 10"


def row_vision():
    r = run_json(["eval", "vision", "--frames", "5000", "--json"])
    text = (f"recall {pct(r['recall_full_view'])} (full view, 1.5–10 m), {pct(r['recall_partial_view'])} "
            f"partly in view below 2 m, {num(r['false_positives_per_1000_frames'])} false positives per "
            f"1000 frames; detector {num(r['detect_time_ms']['median'], 2)} ms, renderer "
            f"{num(r['render_time_ms']['median'], 2)} ms median a frame (one core)")
    return r, "landing-pattern detector on rendered frames", text, "alight eval vision --frames 5000"


def row_rendered():
    cmd = ["--scenario", "mbzirc2017", "--trials", "200", "--camera", "rendered"]
    s = campaign(cmd)
    text = f"{pct(s['success_rate'])} landed; median {num(s['landing_time_s']['median'])} s"
    return s, "`mbzirc2017` with the rendered camera and the stack's perception, 200 seeds", text, \
        "alight campaign " + " ".join(cmd)


def row_tick():
    r = run_json(["eval", "tick-cost", "--seeds", "20", "--json"])
    a = r["all"]
    text = (f"median {num(a['median_us'])} µs, p99 {num(a['p99_us'])} µs, max {num(a['max_us'])} µs "
            f"over {a['calls']} calls (target p99 ≤ 50 µs)")
    return r, "the stack's tick (`Autopilot::update`), whole missions", text, "alight eval tick-cost --seeds 20"


def criterion_median_us(group, bench):
    path = os.path.join(ROOT, "target", "criterion", group, bench, "new", "estimates.json")
    with open(path, encoding="utf-8") as f:
        return json.load(f)["median"]["point_estimate"] / 1e3


def row_mpc():
    cmd = ["cargo", "bench", "-p", "alight-control", "--bench", "control", "--", "mpc_iteration",
           "--warm-up-time", "1", "--measurement-time", "3"]
    subprocess.run(cmd, cwd=ROOT, check=True, capture_output=True)
    g = "mpc_iteration"
    seq = criterion_median_us(g, "sequential_following")
    exact = criterion_median_us(g, "exact_following")
    clar = criterion_median_us(g, "clarabel_following")
    data = {"sequential_following_us": seq, "exact_following_us": exact, "clarabel_following_us": clar}
    text = (f"{num(seq)} µs closed form, {num(exact)} µs exact constrained (following), "
            f"{clar / exact:.0f}× faster than Clarabel")
    return data, "MPC iteration (3 axes)", text, "cargo bench -p alight-control --bench control"


ROWS = {
    "mission": row_mission,
    "baseline": row_baseline,
    "hard": row_hard,
    "follow": row_follow,
    "estimation": row_estimation,
    "vision": row_vision,
    "rendered": row_rendered,
    "tick": row_tick,
    "mpc": row_mpc,
}


def table_lines(rows):
    out = ["| what | measured | command |", "|---|---|---|"]
    for key in ROWS:
        if key in rows:
            what, text, cmd = rows[key]
            out.append(f"| {what} | {text} | `{cmd}` |")
    return out


def read_table(readme):
    m = re.search(re.escape(BEGIN) + r"\n(.*?)\n" + re.escape(END), readme, re.S)
    if not m:
        raise RuntimeError("README.md has no results markers")
    return m


def main():
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--only", help="comma-separated rows: " + ", ".join(ROWS))
    p.add_argument("--check", action="store_true", help="fail if README.md's table differs")
    a = p.parse_args()
    subprocess.run(["cargo", "build", "--release", "-p", "alight", "--locked"], cwd=ROOT, check=True)
    os.makedirs(CACHE, exist_ok=True)
    keys = a.only.split(",") if a.only else list(ROWS)
    for k in keys:
        if k not in ROWS:
            sys.exit(f"unknown row {k} (rows: {', '.join(ROWS)})")
    readme_path = os.path.join(ROOT, "README.md")
    readme = open(readme_path, encoding="utf-8").read()
    m = read_table(readme)
    rows = {}
    for k in keys:
        print(f"row {k} …", file=sys.stderr, flush=True)
        data, what, text, cmd = ROWS[k]()
        with open(os.path.join(CACHE, f"{k}.json"), "w", encoding="utf-8") as f:
            json.dump(data, f, indent=1)
        rows[k] = (what, text, cmd)
    new_lines = table_lines(rows)
    if a.only:
        # Replace only the rows run now (matched by their command), keep the others.
        old = m.group(1).splitlines()
        for key, (what, text, cmd) in rows.items():
            line = f"| {what} | {text} | `{cmd}` |"
            for i, l in enumerate(old):
                if l.endswith(f"`{cmd}` |"):
                    old[i] = line
                    break
            else:
                old.append(line)
        new_lines = old
    new_table = "\n".join(new_lines)
    if a.check:
        if new_table != m.group(1):
            print("README.md's results table differs from the commands' output:", file=sys.stderr)
            print(new_table, file=sys.stderr)
            sys.exit(1)
        return
    readme = readme[: m.start(1)] + new_table + readme[m.end(1):]
    open(readme_path, "w", encoding="utf-8").write(readme)
    print(new_table)


if __name__ == "__main__":
    main()
