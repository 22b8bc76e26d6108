#!/usr/bin/env python3
"""A sweep run at once and as 3 shards through GNU parallel, merged: the same
table but for the host-measured column (wall_s). Also: the table loads with
the csv module (and pandas where python3-pandas is installed), its header
carries units, and `--list | parallel` runs every point.

Usage: parallel_shards.py --vpsim BUILD/tools/vpsim SWEEP.toml
"""
import argparse
import csv
import io
import pathlib
import shutil
import subprocess
import sys
import tempfile


def table(path):
    rows = list(csv.reader(io.StringIO(pathlib.Path(path).read_text())))
    head = rows[0]
    wall = head.index("wall_s [s]")
    return head, [r[:wall] + r[wall + 1:] for r in rows], rows


def run(cmd, **kw):
    print("+", " ".join(cmd) if isinstance(cmd, list) else cmd, flush=True)
    subprocess.run(cmd, check=True, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL, **kw)


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--vpsim", required=True)
    ap.add_argument("sweep")
    a = ap.parse_args()
    if not shutil.which("parallel"):
        print("parallel_shards: GNU parallel is not installed (tools/setup installs Debian's parallel)")
        return 1
    problems = []
    with tempfile.TemporaryDirectory(prefix="vpsim_sweep_shards_") as d:
        d = pathlib.Path(d)
        run([a.vpsim, "sweep", a.sweep, "--jobs", "2", "--out", str(d / "all")])
        run(["parallel", "-j", "3", a.vpsim, "sweep", a.sweep, "--jobs", "1", "--shard", "{}/3",
             "--out", str(d / "shard{}"), ":::", "1", "2", "3"])
        run([a.vpsim, "sweep", "merge", str(d / "shard1"), str(d / "shard2"), str(d / "shard3"),
             "--out", str(d / "merged")])
        listed = subprocess.run([a.vpsim, "sweep", a.sweep, "--list", "--out", str(d / "one")], check=True,
                                capture_output=True, text=True).stdout
        run(["parallel", "-j", "2"], input=listed.encode())
        points = sorted(str(p) for p in (d / "one").glob("point-*"))
        run([a.vpsim, "sweep", "merge", *points, "--out", str(d / "merged_points")])

        head, whole, raw = table(d / "all" / "results.csv")
        if len(whole) < 13:
            problems.append(f"{len(whole) - 1} rows, expected at least 12")
        for h in ("cycles [cycles]", "fps [frames/s]", "voxmem.bandwidth_gbs [GB/s]", "onchip_sram [bits]",
                  "status", "vpsim_version"):
            if h not in head:
                problems.append(f"no column {h!r}")
        statuses = {r[head.index("status")] for r in raw[1:]}
        if statuses != {"ok", "refused"}:
            problems.append(f"statuses {sorted(statuses)}, expected ok and refused")
        if "pareto" not in head:
            problems.append("no column 'pareto' (the sweep file names objectives)")
        else:
            marks = {(r[head.index("status")], r[head.index("pareto")]) for r in raw[1:]}
            if marks != {("ok", "true"), ("ok", "false"), ("refused", "false")}:
                problems.append(f"status and pareto {sorted(marks)}: expected ok points on and off the front, "
                                "refused ones off it")
        for other in ("merged", "merged_points"):
            _, rows, _ = table(d / other / "results.csv")
            if rows != whole:
                diff = [i for i in range(min(len(rows), len(whole))) if rows[i] != whole[i]]
                problems.append(f"{other}: differs from the unsharded table in rows {diff[:5]} ({len(rows)} rows)")
        for k in (1, 2, 3):
            _, rows, _ = table(d / f"shard{k}" / "results.csv")
            if len(rows) - 1 != 4:
                problems.append(f"shard {k}/3 has {len(rows) - 1} rows, expected 4")
        try:
            import pandas  # python3-pandas, when installed
            frame = pandas.read_csv(d / "all" / "results.csv")
            lines = pandas.read_json(d / "all" / "results.jsonl", lines=True)
            if list(frame.columns) != list(lines.columns) or len(frame) != len(lines):
                problems.append("pandas: results.csv and results.jsonl differ in columns or rows")
            print(f"parallel_shards: pandas reads {len(frame)} rows x {len(frame.columns)} columns")
        except ImportError:
            print("parallel_shards: pandas not installed; checked with the csv module")
    for p in problems:
        print("parallel_shards:", p)
    if not problems:
        print(f"parallel_shards: {len(whole) - 1} points, 3 shards and {len(points)} single points merged "
              "into the unsharded table")
    return 1 if problems else 0


if __name__ == "__main__":
    sys.exit(main())
