#!/usr/bin/env python3
"""Verdicts of scripts/browser/check-replay.sh, Python standard library only.

  check_replay.py dom PAGE.dom TRACE.json CHROMIUM.log
      The page's own self-test (#selftest) passed: its verdict element says
      PASS; the number of hypotheses it drew at every step equals the trace's
      (the tree draws every live hypothesis; a single filter and a particle
      filter draw one estimate); the browser's console stayed empty (no
      message, no uncaught exception); with the active plan, it drew every
      candidate leg of every planner decision in the trace (and none without).
      And the geometry of the step the page
      shows (opened at #selftest&step=LAST, the trace's last step): every
      drawn hypothesis ellipse has the centre, axes and rotation of the 95 %
      ellipse of the trace's pose and covariance (the tree's final hypotheses
      by rank; the ML of the step for the others), and every true detection is
      drawn where the trace says it points — computed here from the trace,
      not from the page's data, to the data's rounding (1 mm, 3 digits).

  check_replay.py png SHOT.png [MIN_COLOURS]
      The screenshot is a PNG with at least MIN_COLOURS (default 32)
      distinct colours and at least 2 % of its pixels not background.

Each prints one line, "ok …" or "FAIL …", and exits 1 on failure.
"""
import json
import math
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
    drawn_ok = check_geometry(dom, dom_path, trace, scorer)
    print(f"ok    {scorer}: {verdict[0].strip()}; drawn per step = trace's ({len(want)} steps{plan}); {drawn_ok}")


K95 = math.sqrt(5.991464547107979)  # the 95 % ellipse: χ²₂(0.95)
# The page's data is the trace rounded (crates/experiment/src/replay/mod.rs):
# positions to 1 mm, covariance entries to 3 significant digits. So a centre
# must be within 1 mm (+ rounding), and the covariance the drawn ellipse
# stands for within 0.6 % of the largest entry — far below a pixel.
CENTRE_TOL = 1.5e-3  # metres
COV_TOL = 6e-3  # relative to the largest |entry|: 3 significant digits are within 0.5 %
DETECTION_TOL = 3e-3  # metres: 1 mm of position and 10⁻⁴ rad of heading over up to 20 m


def attrs_of(tag):
    return dict(re.findall(r'([\w-]+)="([^"]*)"', tag))


def drawn_cov(rx, ry, deg):
    """The 2×2 covariance (sxx, sxy, syy) whose 95 % ellipse the page drew (North up)."""
    t = math.radians(deg)
    c, s_ = math.cos(t), math.sin(t)
    a, b = (rx / K95) ** 2, (ry / K95) ** 2
    return (a * c * c + b * s_ * s_, (a - b) * c * s_, a * s_ * s_ + b * c * c)


def check_geometry(dom, dom_path, trace, scorer):
    last = trace["steps"][-1]
    layer = re.search(r'<g id="layer-hyps"[^>]*>(.*?)</g>\s*<g id="layer-detections"', dom, re.S)
    if not layer:
        fail(f"{dom_path}: no hypothesis layer")
    drawn = {}
    for m in re.finditer(r'<g class="hyp[^"]*" data-rank="(\d+)">\s*<ellipse([^>]*)>', layer.group(1)):
        drawn[int(m.group(1))] = attrs_of(m.group(2))
    if scorer in TREE:
        want = {h["rank"]: (h["pose"], h["cov"]) for h in trace["final_hypotheses"]}
    else:
        want = {0: (last["ml_pose"], last["ml_cov"])}
    if sorted(drawn) != sorted(want):
        fail(f"{dom_path}: at step {last['step']} the page drew ranks {sorted(drawn)}, the trace has {sorted(want)}")
    for rank, (pose, cov) in want.items():
        a = drawn[rank]
        rot = re.match(r"rotate\(([-\d.e+]+) ([-\d.e+]+) ([-\d.e+]+)\)", a.get("transform", ""))
        if not rot:
            fail(f"{dom_path}: step {last['step']}, rank {rank}: no rotation in {a}")
        centre = (float(a["cx"]), -float(a["cy"]))
        got = drawn_cov(float(a["rx"]), float(a["ry"]), -float(rot.group(1)))
        want_cov = (cov[0], cov[1], cov[4])
        scale = max(abs(x) for x in want_cov)
        # An axis below the page's 1 mm floor is drawn at the floor.
        floor = (1e-3 / K95) ** 2
        if math.dist(centre, (pose["x"], pose["y"])) > CENTRE_TOL or any(
            abs(g - w) > COV_TOL * scale + floor for g, w in zip(got, want_cov)
        ):
            fail(f"{dom_path}: step {last['step']}, rank {rank}: drawn at {centre} with covariance {got}, "
                 f"the trace has {(pose['x'], pose['y'])} and {want_cov}")
    circles = [attrs_of(t) for t in re.findall(r'<circle class="detection-true"([^>]*)>', dom)]
    points = [(float(c["cx"]), -float(c["cy"])) for c in circles]
    wanted = [tuple(d["world"]) for d in last["detections"]]
    if len(points) != len(wanted) or any(math.dist(p, w) > DETECTION_TOL for p, w in zip(points, wanted)):
        fail(f"{dom_path}: step {last['step']}: true detections drawn at {points}, the trace has them at {wanted}")
    return f"step {last['step']}: {len(want)} ellipse(s) and {len(wanted)} detection(s) where the trace puts them"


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
