#!/usr/bin/python3
"""A small design-space sweep from Python: pipelines x section width, plotted.

Writes a sweep file, runs it with `vpsim sweep` (on every core), reads the
table with the vpsim module's read_sweep (a pandas DataFrame when pandas is
there, else a list of dicts) and draws fps against on-chip SRAM, one line per
section width, the Pareto front (max fps, min SRAM) marked.

    PYTHONPATH=build/python docs/examples/sweep_from_python.py --out /tmp/example
    # --size 32 for a quicker look; --vpsim PATH for another vpsim binary
"""
import argparse
import os
import subprocess
import sys

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
sys.path.append(os.path.join(ROOT, "build", "python"))  # after PYTHONPATH and the installed one: the build tree's

import vpsim  # noqa: E402

SWEEP = """description = "pipelines x section width (docs/examples/sweep_from_python.py)"
hw = "vp500"
volume = "builtin:marschner-lobb?n={size}&bits=12"

[[axis]]
hw = "pipelines"
values = [1, 2, 4]

[[axis]]
hw = "section_width"
values = [0, 16, 32]

[objectives]
maximise = ["fps"]
minimise = ["onchip_sram"]
"""


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--size", type=int, default=64, help="cubic volume size (default 64)")
    ap.add_argument("--out", default="sweep-example", help="folder of the sweep and its plot (default ./sweep-example)")
    ap.add_argument("--vpsim", default=os.path.join(ROOT, "build", "tools", "vpsim"), help="the vpsim binary")
    args = ap.parse_args()

    os.makedirs(args.out, exist_ok=True)
    sweep_file = os.path.join(args.out, "sweep.toml")
    with open(sweep_file, "w") as f:
        f.write(SWEEP.format(size=args.size))
    subprocess.run([args.vpsim, "sweep", sweep_file, "--out", os.path.join(args.out, "run")], check=True)

    table = vpsim.read_sweep(os.path.join(args.out, "run"))
    rows = table.to_dict("records") if hasattr(table, "to_dict") else table
    rows = [r for r in rows if r["status"] == "ok"]

    import matplotlib
    matplotlib.use(os.environ.get("MPLBACKEND") or "Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(6, 4))
    for width in sorted({r["section_width"] for r in rows}):
        line = sorted((r["onchip_sram [bits]"], r["fps [frames/s]"]) for r in rows if r["section_width"] == width)
        ax.plot([x / 1e6 for x, _ in line], [y for _, y in line], "o-", label=f"section_width={width or 'none'}")
    front = [r for r in rows if r["pareto"]]
    ax.scatter([r["onchip_sram [bits]"] / 1e6 for r in front], [r["fps [frames/s]"] for r in front], s=120,
               facecolors="none", edgecolors="tab:red", label="Pareto front", zorder=3)
    ax.set_xlabel("on-chip SRAM [Mbit]")
    ax.set_ylabel("frames/s")
    ax.set_title(f"vp500 at {args.size}^3: pipelines 1, 2, 4")
    ax.grid(True, alpha=0.3)
    ax.legend(fontsize=8)
    fig.tight_layout()
    png = os.path.join(args.out, "sweep.png")
    fig.savefig(png, dpi=100)
    print(f"sweep_from_python: {len(rows)} points, {len(front)} on the front -> {png}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
