#!/usr/bin/env python3
"""Draws an `ambit --trace` file as a timeline PNG (the README's picture), offline.

    scripts/trace-timeline.py TRACE.json OUT.png [--zoom NAME]

One row per nesting depth of each thread, then the GPU track, as the trace viewers lay it
out; with --zoom, a second panel spans the last CPU event named NAME (e.g. "forward frame")
and shows what lies inside it. The picture is an SVG page screenshotted by headless
Chromium (scripts/install-deps.sh test installs it); the SVG is kept beside the PNG.
"""
import html
import json
import subprocess
import sys
import tempfile
from pathlib import Path

WIDTH = 1400
ROW = 22
LABEL = 170
COLORS = ["#4e79a7", "#f28e2b", "#59a14f", "#b07aa1", "#76b7b2", "#edc948", "#ff9da7",
          "#9c755f", "#bab0ac", "#e15759"]


def load(path):
    events = json.load(open(path))["traceEvents"]
    names = {e["tid"]: e["args"]["name"] for e in events
             if e["ph"] == "M" and e["name"] == "thread_name"}
    process = next(e["args"]["name"] for e in events if e["name"] == "process_name")
    spans = [e for e in events if e["ph"] == "X"]
    return process, names, spans


def rows(spans, names):
    """(track label, [(span, depth)]) per track: CPU threads first, then GPU tracks."""
    tracks = {}
    for s in sorted(spans, key=lambda s: (s["ts"], -s["dur"])):
        tracks.setdefault(s["tid"], []).append(s)
    out = []
    for tid in sorted(tracks, key=lambda t: (names.get(t, "").startswith("GPU"), t)):
        placed, stack = [], []
        for s in tracks[tid]:
            while stack and stack[-1]["ts"] + stack[-1]["dur"] <= s["ts"]:
                stack.pop()
            placed.append((s, len(stack)))
            stack.append(s)
        out.append((names.get(tid, str(tid)), placed))
    return out


def panel(y0, title, tracks, t0, t1):
    scale = (WIDTH - LABEL - 20) / max(t1 - t0, 1e-9)
    parts = [f'<text x="8" y="{y0 + 16}" font-size="15" font-weight="bold">'
             f'{html.escape(title)}</text>']
    y = y0 + 28
    # Time axis in ms.
    span_ms = (t1 - t0) / 1e3
    step = next(s for s in [0.01, 0.02, 0.05, 0.1, 0.2, 0.5, 1, 2, 5, 10, 20, 50, 100, 200, 500,
                            1000, 2000, 5000] if span_ms / s <= 12)
    k = 0
    while k * step <= span_ms:
        x = LABEL + k * step * 1e3 * scale
        parts.append(f'<line x1="{x:.1f}" y1="{y}" x2="{x:.1f}" y2="{y + 6}" stroke="#888"/>'
                     f'<text x="{x + 2:.1f}" y="{y + 16}" font-size="11" fill="#555">'
                     f'{k * step:g} ms</text>')
        k += 1
    y += 24
    for label, placed in tracks:
        depth = 1 + max((d for _, d in placed), default=0)
        gpu = label.startswith("GPU")
        parts.append(f'<rect x="0" y="{y - 2}" width="{WIDTH}" height="{depth * ROW + 4}" '
                     f'fill="{"#f3efe6" if gpu else "#eef2f6"}"/>'
                     f'<text x="8" y="{y + 15}" font-size="12">{html.escape(label[:26])}</text>')
        for s, d in placed:
            a, b = max(s["ts"], t0), min(s["ts"] + s["dur"], t1)
            if b < t0 or a > t1:
                continue
            x, w = LABEL + (a - t0) * scale, max((b - a) * scale, 1.0)
            color = COLORS[sum(map(ord, s["name"])) % len(COLORS)]
            parts.append(f'<rect x="{x:.1f}" y="{y + d * ROW}" width="{w:.1f}" '
                         f'height="{ROW - 3}" fill="{color}" rx="2"/>')
            text = f'{s["name"]} {s["dur"] / 1e3:.2f} ms'
            if w > 7 * len(text) * 0.62:
                parts.append(f'<text x="{x + 3:.1f}" y="{y + d * ROW + 14}" font-size="11" '
                             f'fill="white">{html.escape(text)}</text>')
            elif w > 30:
                parts.append(f'<text x="{x + 3:.1f}" y="{y + d * ROW + 14}" font-size="11" '
                             f'fill="white">{html.escape(s["name"][: int(w / 7)])}</text>')
        y += depth * ROW + 8
    return parts, y


def main():
    args = sys.argv[1:]
    zoom = None
    if "--zoom" in args:
        i = args.index("--zoom")
        zoom = args[i + 1]
        del args[i:i + 2]
    trace, out = Path(args[0]), Path(args[1])
    process, names, spans = load(trace)
    t0 = min(s["ts"] for s in spans)
    t1 = max(s["ts"] + s["dur"] for s in spans)
    parts, y = panel(0, f"{process}: the whole run ({trace.name})", rows(spans, names), t0, t1)
    if zoom:
        z = [s for s in spans if s["name"] == zoom]
        if not z:
            sys.exit(f"{trace}: no event named {zoom!r}")
        z = z[-1]
        a, b = z["ts"], z["ts"] + z["dur"]
        pad = (b - a) * 0.03
        inside = [s for s in spans if s["ts"] + s["dur"] >= a - pad and s["ts"] <= b + pad
                  and (s["dur"] < (b - a) * 3 or s is z)]
        more, y = panel(y + 10, f"zoom: the last {zoom!r} submission and its GPU passes",
                        rows(inside, names), a - pad, b + pad)
        parts += more
    svg = (f'<svg xmlns="http://www.w3.org/2000/svg" width="{WIDTH}" height="{y + 10}" '
           f'font-family="DejaVu Sans, sans-serif"><rect width="100%" height="100%" '
           f'fill="white"/>{"".join(parts)}</svg>')
    svg_path = out.with_suffix(".svg")
    svg_path.write_text(svg)
    with tempfile.TemporaryDirectory() as tmp:
        subprocess.run(["chromium", "--headless", "--no-sandbox", "--disable-gpu",
                        f"--user-data-dir={tmp}", "--hide-scrollbars",
                        f"--window-size={WIDTH},{y + 10}", f"--screenshot={out.resolve()}",
                        svg_path.resolve().as_uri()], check=True, capture_output=True)
    print(f"wrote {out} and {svg_path}")


if __name__ == "__main__":
    main()
