#!/usr/bin/env python3
"""A second, independent parser of vpsim's timeline (`--trace-timeline`).

Written from the Trace Event Format specification (the Chrome / Perfetto
trace-event JSON format), with Python's standard json module only, and
sharing no code with traces/timeline_writer.cpp or tests/traces_test.cpp.
Debian 12 packages no parser of the format (docs/traces.md says which
packages were looked for), hence this one.

  check_trace_events.py FILE...        check files; exit 1 naming the first problem
  check_trace_events.py --self-test F  every broken copy of F must be refused
  check_trace_events.py --vpsim BIN    run BIN on small volumes, check, self-test

What it holds the file to: strict JSON (no NaN or Infinity, no number out of
range, no duplicate key); the JSON Object Format without displayTimeUnit;
every event an object of the specification's fields, with name, ph, cat and
pid, a ts in microseconds (a finite number >= 0) on every event but metadata,
tid on every event bound to a thread; ph one of those vpsim writes or B/E;
'X' with dur >= 0 and properly nested per thread; 'B'/'E' balanced per thread
with non-decreasing ts; 'C' with args of finite numbers; 'M' one of the
specification's metadata names with its argument. And docs/traces.md's
promises: each cat the documented one of its phase, every track and process
named, each counter's samples in increasing time, the first time 0.
"""
import argparse
import copy
import json
import math
import os
import subprocess
import sys
import tempfile


class Bad(Exception):
    """A problem with the file."""


# The specification's event fields (anything else is a typo).
FIELDS = {"name", "cat", "ph", "ts", "tts", "pid", "tid", "args", "dur", "tdur", "id", "id2", "scope", "s",
          "bp", "cname", "sf", "stack", "esf", "estack", "bind_id", "flow_in", "flow_out"}
# The JSON Object Format's keys; "metadata" is the one Chrome itself writes.
TOP_KEYS = {"traceEvents", "systemTraceEvents", "otherData", "stackFrames", "samples", "metadata"}
# Phases vpsim writes (X complete, C counter, M metadata), and the duration
# pair B/E, whose rules this checks too.
PHASES = {"X", "C", "M", "B", "E"}
# docs/traces.md: the cat of each phase.
CATS = {"X": {"plane", "stall", "section"}, "B": {"plane", "stall", "section"}, "E": {"plane", "stall", "section"},
        "C": {"counter"}, "M": {"__metadata"}}
# The specification's metadata events and the argument each sets.
METADATA = {"process_name": ("name", str), "process_labels": ("labels", str),
            "process_sort_index": ("sort_index", int), "thread_name": ("name", str),
            "thread_sort_index": ("sort_index", int)}
# ts and dur are written to 6 decimals: one rounding unit each way.
EPS_US = 1.5e-6


def strict_json(text):
    def no_constant(name):
        raise Bad(f"not JSON: the constant {name}")

    def finite(s):
        v = float(s)
        if not math.isfinite(v):
            raise Bad(f"not a finite number: {s}")
        return v

    def no_duplicates(pairs):
        d = {}
        for k, v in pairs:
            if k in d:
                raise Bad(f"duplicate key {k!r}")
            d[k] = v
        return d

    def bounded(s):  # an integer a double holds exactly
        v = int(s)
        if abs(v) > 2**53:
            raise Bad(f"an integer beyond 2^53: {s[:40]}")
        return v

    try:
        return json.loads(text, parse_constant=no_constant, parse_float=finite, parse_int=bounded,
                          object_pairs_hook=no_duplicates)
    except json.JSONDecodeError as e:
        raise Bad(f"not JSON: {e}") from None


def is_number(v):
    return isinstance(v, (int, float)) and not isinstance(v, bool) and math.isfinite(v)


def is_int(v):
    return isinstance(v, int) and not isinstance(v, bool)


def check_event(i, e):
    def bad(msg):
        raise Bad(f"event {i}: {msg}: {json.dumps(e)[:200]}")

    if not isinstance(e, dict):
        bad("not an object")
    extra = set(e) - FIELDS
    if extra:
        bad(f"not a trace-event field: {sorted(extra)}")
    for k in ("name", "ph", "cat", "pid"):
        if k not in e:
            bad(f"no {k}")
    ph = e["ph"]
    if ph not in PHASES:
        bad(f"ph {ph!r} is not one of {sorted(PHASES)}")
    if not isinstance(e["name"], str) or not e["name"]:
        bad("name is not a non-empty string")
    if e["cat"] not in CATS[ph]:
        bad(f"cat {e['cat']!r} is not the documented one for ph {ph!r} ({sorted(CATS[ph])})")
    if not is_int(e["pid"]):
        bad("pid is not an integer")
    if "tid" in e and not is_int(e["tid"]):
        bad("tid is not an integer")
    if "args" in e and not isinstance(e["args"], dict):
        bad("args is not an object")
    if ph != "M":
        if "ts" not in e:
            bad("no ts")
        if not is_number(e["ts"]) or e["ts"] < 0:
            bad("ts is not a number of microseconds >= 0")
    if ph in ("X", "B", "E") and "tid" not in e:
        bad("no tid on a thread's event")
    if ph == "X":
        if "dur" not in e or not is_number(e["dur"]) or e["dur"] < 0:
            bad("dur is not a number >= 0")
    elif "dur" in e:
        bad(f"dur on a {ph!r} event")
    if ph == "C":
        args = e.get("args")
        if not args:
            bad("a counter without series (args)")
        for k, v in args.items():
            if not is_number(v):
                bad(f"counter series {k!r} is not a finite number")
    if ph == "M":
        if e["name"] not in METADATA:
            bad(f"metadata name {e['name']!r} is not one of {sorted(METADATA)}")
        key, kind = METADATA[e["name"]]
        v = e.get("args", {}).get(key)
        if not (is_int(v) if kind is int else isinstance(v, kind)):
            bad(f"metadata {e['name']} without its args.{key}")
        if e["name"].startswith("thread_") and "tid" not in e:
            bad("thread metadata without tid")


def check_nesting(spans):
    """Complete events of one thread: each inside or after the one it starts in."""
    spans.sort(key=lambda x: (x[0], -x[1]))
    stack = []
    for ts, dur, i in spans:
        end = ts + dur
        while stack and ts >= stack[-1][0] - EPS_US:
            stack.pop()
        if stack and end > stack[-1][0] + EPS_US:
            raise Bad(f"event {i}: [{ts}, {end}] overlaps event {stack[-1][1]} on its thread without nesting in it")
        stack.append((end, i))


def check(doc):
    """Returns a one-line summary; raises Bad."""
    if not isinstance(doc, dict):
        raise Bad("not the JSON Object Format (an object with traceEvents)")
    if "displayTimeUnit" in doc:
        raise Bad("displayTimeUnit is set (ts is in microseconds, the format's unit; some viewers misread it)")
    extra = set(doc) - TOP_KEYS
    if extra:
        raise Bad(f"not a key of the JSON Object Format: {sorted(extra)}")
    events = doc.get("traceEvents")
    if not isinstance(events, list) or not events:
        raise Bad("traceEvents is not a non-empty array")
    spans, open_spans, last_be, last_counter = {}, {}, {}, {}
    named_threads, named_processes, threads, pids = set(), set(), set(), set()
    first_ts = None
    for i, e in enumerate(events):
        check_event(i, e)
        ph, pid = e["ph"], e["pid"]
        pids.add(pid)
        track = (pid, e.get("tid"))
        if ph != "M":
            first_ts = e["ts"] if first_ts is None else min(first_ts, e["ts"])
        if ph == "X":
            spans.setdefault(track, []).append((e["ts"], e["dur"], i))
            threads.add(track)
        elif ph in ("B", "E"):
            threads.add(track)
            if e["ts"] < last_be.get(track, 0):
                raise Bad(f"event {i}: duration events of thread {track} not in increasing ts")
            last_be[track] = e["ts"]
            stack = open_spans.setdefault(track, [])
            if ph == "B":
                stack.append(i)
            elif not stack:
                raise Bad(f"event {i}: an E without its B on thread {track}")
            else:
                stack.pop()
        elif ph == "C":
            series = (pid, e["name"])
            if series in last_counter and not e["ts"] > last_counter[series]:
                raise Bad(f"event {i}: counter {e['name']!r} sampled again at or before ts {last_counter[series]}")
            last_counter[series] = e["ts"]
        elif e["name"] == "thread_name":
            named_threads.add(track)
        elif e["name"] == "process_name":
            named_processes.add(pid)
    for track, stack in open_spans.items():
        if stack:
            raise Bad(f"event {stack[-1]}: a B without its E on thread {track}")
    for track in spans:
        check_nesting(spans[track])
    for track in sorted(threads - named_threads):
        raise Bad(f"thread {track} has events but no thread_name")
    for pid in sorted(pids - named_processes):
        raise Bad(f"process {pid} has events but no process_name")
    if first_ts is None or first_ts != 0:
        raise Bad(f"the first event is at ts {first_ts}, not 0 (the window's first cycle)")
    meta = doc.get("metadata", {})
    origin, window = meta.get("time_origin", {}), meta.get("window", {})
    if "cycle" in origin and origin.get("cycle") != window.get("begin_cycle"):
        raise Bad("metadata.time_origin.cycle is not metadata.window.begin_cycle")
    kinds = {}
    for e in events:
        kinds[e["ph"]] = kinds.get(e["ph"], 0) + 1
    return f"{len(events)} events (" + ", ".join(f"{k} {n}" for k, n in sorted(kinds.items())) + \
        f"), {len(threads)} threads, {len(last_counter)} counters"


def check_text(text):
    return check(strict_json(text))


# ------------------------------------------------------------ self-test

def first(doc, ph, pred=lambda e: True):
    return next(e for e in doc["traceEvents"] if e["ph"] == ph and pred(e))


def mutations(text):
    """(what, broken text, a word the refusal must hold)."""
    doc = strict_json(text)

    def edit(f):
        d = copy.deepcopy(doc)
        f(d)
        return json.dumps(d)

    def x_with_dur(e):
        return e["dur"] > 0

    yield "a duplicate key", text.replace('{"ph":"X"', '{"ph":"X","ph":"X"', 1), "duplicate"
    yield "NaN", text.replace('"dur":', '"dur":NaN,"x":', 1), "NaN"
    yield "a number out of range", text.replace('"dur":', '"dur":1e999,"x":', 1), "finite"
    yield "an integer out of range", text.replace('"dur":', '"dur":' + "9" * 400 + ',"x":', 1), "2^53"
    yield "cut short", text[: len(text) // 2], "not JSON"
    yield "displayTimeUnit", edit(lambda d: d.update(displayTimeUnit="ns")), "displayTimeUnit"
    yield "an array, not an object", json.dumps(doc["traceEvents"]), "Object Format"
    yield "no cat", edit(lambda d: first(d, "X").pop("cat")), "no cat"
    yield "another cat", edit(lambda d: first(d, "C").update(cat="plane")), "cat"
    yield "no tid", edit(lambda d: first(d, "X").pop("tid")), "no tid"
    yield "ts as text", edit(lambda d: first(d, "X").update(ts="0")), "ts"
    yield "a negative dur", edit(lambda d: first(d, "X").update(dur=-1)), "dur"
    yield "an unknown phase", edit(lambda d: first(d, "X").update(ph="Q")), "ph"
    yield "a misspelt field", edit(lambda d: first(d, "X").update(druation=1)), "field"
    yield "a counter of text", edit(lambda d: first(d, "C").update(args={"entries": "1"})), "finite number"
    yield "a counter of a boolean", edit(lambda d: first(d, "C").update(args={"entries": True})), "finite number"
    yield "a counter sampled twice", edit(lambda d: d["traceEvents"].append(copy.deepcopy(first(d, "C")))), \
        "sampled again"

    def overlap(d):
        e = copy.deepcopy(first(d, "X", x_with_dur))
        e["ts"] += e["dur"] / 2
        d["traceEvents"].append(e)
    yield "partly overlapping spans", edit(overlap), "overlaps"

    def unmatched_b(d):
        e = copy.deepcopy(first(d, "X"))
        e.pop("dur")
        e["ph"] = "B"
        d["traceEvents"].append(e)
    yield "a B without its E", edit(unmatched_b), "without its E"
    yield "an unnamed thread", edit(lambda d: d["traceEvents"].remove(first(d, "M", lambda e: e["name"] == "thread_name"))), \
        "thread_name"
    yield "an unknown metadata event", edit(lambda d: first(d, "M").update(name="process_colour")), "metadata"

    def shifted(d):
        for e in d["traceEvents"]:
            if "ts" in e:
                e["ts"] += 1
    yield "time not from 0", edit(shifted), "ts 1"


def balanced_be(text):
    """A valid B/E pair on a new, named thread: the B/E rules accept it."""
    doc = strict_json(text)
    pid = first(doc, "X")["pid"]
    doc["traceEvents"] += [
        {"ph": "M", "cat": "__metadata", "name": "thread_name", "pid": pid, "tid": 9999, "args": {"name": "b/e"}},
        {"ph": "B", "cat": "plane", "name": "outer", "pid": pid, "tid": 9999, "ts": 0},
        {"ph": "B", "cat": "plane", "name": "inner", "pid": pid, "tid": 9999, "ts": 0.5},
        {"ph": "E", "cat": "plane", "name": "inner", "pid": pid, "tid": 9999, "ts": 0.75},
        {"ph": "E", "cat": "plane", "name": "outer", "pid": pid, "tid": 9999, "ts": 1}]
    return json.dumps(doc)


def self_test(path):
    with open(path, encoding="utf-8") as f:
        text = f.read()
    check_text(text)
    check_text(balanced_be(text))
    n = 0
    for what, broken, word in mutations(text):
        try:
            check_text(broken)
        except Bad as e:
            if word not in str(e):
                raise Bad(f"self-test: {what}: refused, but not for it: {e}") from None
            n += 1
            continue
        raise Bad(f"self-test: {what}: accepted")
    return f"{n} broken copies refused, a B/E pair accepted"


# ------------------------------------------------------------ driver

def run_vpsim(vpsim):
    """Timelines of small runs: whole, sectioned with 2 pipelines; a window with short stalls left out."""
    with tempfile.TemporaryDirectory(prefix="vpsim-trace-events-") as tmp:
        runs = {"whole.json": ["-H", "section_width=8", "-H", "pipelines=2"],
                "window.json": ["--trace-window", "300:1500", "--trace-min-stall", "2"]}
        for name, extra in runs.items():
            out = os.path.join(tmp, name)
            cmd = [vpsim, "run", "--volume", "builtin:sphere?n=16", "-p", "view.width=32", "-p", "view.height=32",
                   "--trace-timeline", out, "--out", os.path.join(tmp, name + ".out")] + extra
            r = subprocess.run(cmd, capture_output=True, text=True)
            if r.returncode != 0:
                raise Bad(f"{' '.join(cmd)}: exit {r.returncode}: {r.stderr.strip()}")
            with open(out, encoding="utf-8") as f:
                print(f"check_trace_events: {name}: ok, {check_text(f.read())}")
        print(f"check_trace_events: self-test: {self_test(os.path.join(tmp, 'whole.json'))}")


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("files", nargs="*")
    ap.add_argument("--self-test", metavar="FILE")
    ap.add_argument("--vpsim", metavar="BIN")
    a = ap.parse_args()
    if not (a.files or a.self_test or a.vpsim):
        ap.error("give FILE, --self-test FILE or --vpsim BIN")
    try:
        for path in a.files:
            with open(path, encoding="utf-8") as f:
                print(f"check_trace_events: {path}: ok, {check_text(f.read())}")
        if a.self_test:
            print(f"check_trace_events: self-test: {self_test(a.self_test)}")
        if a.vpsim:
            run_vpsim(a.vpsim)
    except Bad as e:
        print(f"check_trace_events: error: {e}", file=sys.stderr)
        return 1
    return 0


if __name__ == "__main__":
    sys.exit(main())
