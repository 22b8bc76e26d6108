#!/usr/bin/env python3
"""The picture of the rooms' links in docs/architecture.md is the CMakeLists'.

Reads every target_link_libraries of the project's own libraries (and the vpsim
command) from the CMakeLists.txt files, and every "a, b ─► c, d" line of the
first code block under "## Folders and dependencies", and prints each link one
has and the other lacks. Exit 1 if any.
"""
import pathlib
import re
import sys

ROOT = pathlib.Path(sys.argv[1] if len(sys.argv) > 1 else ".")
# Library -> its name in the picture: the room it is built in.
ROOMS = {
    "vpsim_golden": "golden", "vpsim_frame": "golden/frame", "vpsim_arith": "golden/arith",
    "vpsim_scene": "golden/scene", "vpsim_volumes": "golden/volumes", "vpsim_input": "golden/input",
    "vpsim_sim": "sim", "vpsim_hwmodel": "hwmodel", "vpsim_traces": "traces",
    "vpsim_files": "traces/files", "vpsim_images": "traces/images", "vpsim_summaries": "traces/summaries",
    "vpsim_fps_set": "fps_set", "vpsim_sweep": "sweep", "vpsim_python": "python", "vpsim": "vpsim",
}


def cmake_links():
    links = set()
    for path in ROOT.glob("**/CMakeLists.txt"):
        rel = path.relative_to(ROOT).parts
        if rel[0] in ("tests", ".git") or rel[0].startswith("build"):
            continue
        text = re.sub(r"#[^\n]*", "", path.read_text())
        for m in re.finditer(r"target_link_libraries\(\s*(\S+)([^)]*)\)", text):
            target, deps = m.group(1), m.group(2).split()
            if target not in ROOMS:
                continue
            for d in deps:
                if d in ROOMS:
                    links.add((ROOMS[target], ROOMS[d]))
    return links


def picture_links():
    doc = (ROOT / "docs" / "architecture.md").read_text()
    section = doc.split("## Folders and dependencies", 1)[1]
    block = section.split("```", 2)[1]
    links = set()
    for line in block.splitlines():
        body = line[19:] if len(line) > 19 else ""  # after the top-level folder's column
        if "─►" not in body:
            continue
        lhs, rhs = body.split("─►", 1)
        lhs = re.sub(r"\([^)]*\)", "", lhs)
        rhs = re.sub(r"\([^)]*\)", "", rhs)
        # "golden/{scene, volumes}" stands for golden/scene, golden/volumes
        rhs = re.sub(r"(\S+/)\{([^}]*)\}", lambda m: ", ".join(m.group(1) + x.strip() for x in m.group(2).split(",")), rhs)
        for a in (x.strip() for x in lhs.split(",")):
            for b in (x.strip() for x in rhs.split(",")):
                if a and b:
                    links.add((a, b))
    return links


def main():
    have, shown = cmake_links(), picture_links()
    if len(have) < 15:
        print(f"architecture_links: only {len(have)} links read from the CMakeLists")
        return 1
    problems = [f"CMake links {a} -> {b}; docs/architecture.md does not show it" for a, b in sorted(have - shown)]
    problems += [f"docs/architecture.md shows {a} -> {b}; no CMakeLists links it" for a, b in sorted(shown - have)]
    for p in problems:
        print("architecture_links:", p)
    if not problems:
        print(f"architecture_links: the picture's {len(shown)} links are the CMakeLists'")
    return 1 if problems else 0


if __name__ == "__main__":
    sys.exit(main())
