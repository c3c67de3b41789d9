#!/usr/bin/env python3
"""Verdicts of scripts/browser/check-replay.sh, Python standard library only.

  check_replay.py dom PAGE.dom TRACE.json CHROMIUM.log
      The page's own self-test (#selftest) passed: its verdict element says
      PASS; the number of hypotheses it drew at every step equals the trace's
      (the tree draws every live hypothesis; a single filter and a particle
      filter draw one estimate); the browser's console stayed empty (no
      message, no uncaught exception); with the active plan, it drew every
      candidate leg of every planner decision in the trace (and none without).

  check_replay.py png SHOT.png [MIN_COLOURS]
      The screenshot is a PNG with at least MIN_COLOURS (default 32)
      distinct colours and at least 2 % of its pixels not background.

Each prints one line, "ok …" or "FAIL …", and exits 1 on failure.
"""
import json
import re
import struct
import sys
import zlib

TREE = {"pos", "naps", "ums"}


def fail(message):
    print(f"FAIL  {message}")
    sys.exit(1)


def check_dom(dom_path, trace_path, log_path):
    dom = open(dom_path, encoding="utf-8").read()
    trace = json.load(open(trace_path, encoding="utf-8"))
    log = open(log_path, encoding="utf-8", errors="replace").read()
    m = re.search(r'<pre id="selftest"([^>]*)>([^<]*)</pre>', dom)
    if not m:
        fail(f"{dom_path}: no self-test verdict in the page (did the script run?)")
    attrs, text = m.group(1), m.group(2)
    verdict = text.strip().splitlines()
    if 'class="pass"' not in attrs or not verdict or "selftest: PASS" not in verdict[0]:
        fail(f"{dom_path}: the page's self-test failed:\n  " + "\n  ".join(verdict))
    drawn = re.search(r'data-drawn="([0-9,]*)"', attrs)
    drawn = [int(x) for x in drawn.group(1).split(",") if x] if drawn else []
    scorer = trace["record"]["scorer"]
    want = [s["hypotheses"] if scorer in TREE else 1 for s in trace["steps"]]
    if drawn != want:
        diff = next(i for i in range(max(len(drawn), len(want))) if drawn[i:i + 1] != want[i:i + 1])
        fail(f"{dom_path}: drawn hypotheses per step differ from the trace's from step index {diff}: "
             f"page {drawn[diff:diff + 5]}…, trace {want[diff:diff + 5]}…")
    # The active planner's decisions (mission.plan = "active"): the page drew one leg per
    # candidate at every step with a decision, and no leg elsewhere.
    plans = [s["decision"] for s in trace["steps"] if s.get("decision")]
    want_plan = (len(plans), sum(len(d["candidates"]) for d in plans))
    got = re.search(r"plan_steps=(\d+) legs=(\d+)", verdict[0])
    if not got or (int(got.group(1)), int(got.group(2))) != want_plan:
        fail(f"{dom_path}: planner steps and legs drawn {got.groups() if got else None}, the trace has {want_plan}")
    # The page writes nothing to the console when it works, so any console
    # line (Chromium logs every level as INFO:CONSOLE) or uncaught exception fails.
    bad = [line for line in log.splitlines() if "CONSOLE" in line or "Uncaught" in line]
    if bad:
        fail(f"{log_path}: the browser's console was not empty:\n  " + "\n  ".join(bad[:5]))
    plan = f", {want_plan[0]} planner decisions" if plans else ""
    print(f"ok    {scorer}: {verdict[0].strip()}; drawn per step = trace's ({len(want)} steps{plan})")


def png_pixels(path):
    """(width, height, rows of RGB tuples) of an 8-bit RGB or RGBA PNG."""
    data = open(path, "rb").read()
    if data[:8] != b"\x89PNG\r\n\x1a\n":
        fail(f"{path}: not a PNG")
    pos, idat, header = 8, b"", None
    while pos < len(data):
        length, kind = struct.unpack(">I4s", data[pos:pos + 8])
        body = data[pos + 8:pos + 8 + length]
        if kind == b"IHDR":
            header = struct.unpack(">IIBBBBB", body)
        elif kind == b"IDAT":
            idat += body
        pos += 12 + length
    width, height, depth, colour, _, _, interlace = header
    if depth != 8 or colour not in (2, 6) or interlace:
        fail(f"{path}: a PNG of depth {depth}, colour type {colour}, interlace {interlace}: expected 8-bit RGB(A)")
    bpp = 3 if colour == 2 else 4
    raw = zlib.decompress(idat)
    stride = width * bpp
    prev = bytearray(stride)
    rows = []
    for y in range(height):
        f = raw[y * (stride + 1)]
        line = bytearray(raw[y * (stride + 1) + 1:(y + 1) * (stride + 1)])
        for i in range(stride):
            a = line[i - bpp] if i >= bpp else 0
            b = prev[i]
            c = prev[i - bpp] if i >= bpp else 0
            if f == 1:
                line[i] = (line[i] + a) & 255
            elif f == 2:
                line[i] = (line[i] + b) & 255
            elif f == 3:
                line[i] = (line[i] + (a + b) // 2) & 255
            elif f == 4:
                p = a + b - c
                pa, pb, pc = abs(p - a), abs(p - b), abs(p - c)
                line[i] = (line[i] + (a if pa <= pb and pa <= pc else b if pb <= pc else c)) & 255
        rows.append([tuple(line[i:i + 3]) for i in range(0, stride, bpp)])
        prev = line
    return width, height, rows


def check_png(path, min_colours=32):
    width, height, rows = png_pixels(path)
    counts = {}
    for row in rows:
        for px in row:
            counts[px] = counts.get(px, 0) + 1
    background = max(counts.values())
    drawn = 1 - background / (width * height)
    if len(counts) < min_colours or drawn < 0.02:
        fail(f"{path}: {width}×{height}, {len(counts)} colours, {100 * drawn:.1f} % not background: blank?")
    print(f"ok    {path}: {width}×{height}, {len(counts)} colours, {100 * drawn:.1f} % not background")


if __name__ == "__main__":
    if len(sys.argv) == 5 and sys.argv[1] == "dom":
        check_dom(*sys.argv[2:5])
    elif len(sys.argv) in (3, 4) and sys.argv[1] == "png":
        check_png(sys.argv[2], int(sys.argv[3]) if len(sys.argv) == 4 else 32)
    else:
        print(__doc__)
        sys.exit(2)
