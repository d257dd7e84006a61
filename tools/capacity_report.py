#!/usr/bin/env python3
"""Turns tools/capacity-sweep.sh's JSON into a CSV, a Markdown table and an SVG plot.

Usage: tools/capacity_report.py SWEEP.json [--csv OUT.csv] [--md OUT.md] [--svg OUT.svg]

The plot has two panels against the number of clients, one line per (world characters, fps,
format): the slowest client's received frames per second (with the asked-for fps dashed), and
the p99 of command -> frame latency (with one tick + 5 ms dashed, the target). Python 3 standard
library only.
"""
import argparse
import csv
import json
import sys

COLUMNS = [
    ("world_characters", "characters", lambda r: r["world_characters"]),
    ("tick_rate", "tick Hz", lambda r: r["tick_rate"]),
    ("clients", "clients", lambda r: r["load"]["clients"]),
    ("watch", "each watches", lambda r: r["load"]["watch"]),
    ("fps", "fps", lambda r: r["load"]["fps"]),
    ("format", "format", lambda r: r["load"]["format"]),
    ("client_fps_min", "slowest client fps", lambda r: r["load"]["client_fps"]["min"]),
    ("client_fps_median", "median client fps", lambda r: r["load"]["client_fps"]["median"]),
    ("drops", "drops", lambda r: r["load"]["drops"]),
    ("errors", "errors", lambda r: r["load"]["errors"]),
    ("latency_p50_ms", "frame latency p50 ms", lambda r: r["load"]["latency_ms"]["p50"]),
    ("latency_p99_ms", "frame latency p99 ms", lambda r: r["load"]["latency_ms"]["p99"]),
    ("event_p50_ms", "command -> frame p50 ms", lambda r: event(r, "p50")),
    ("event_p99_ms", "command -> frame p99 ms", lambda r: event(r, "p99")),
    ("event_samples", "commands", lambda r: event(r, "samples")),
    ("world_ms", "world ms/tick", lambda r: r["load"]["server"]["world_ms"]),
    ("fan_out_ms", "fan-out ms/tick", lambda r: r["load"]["server"]["fan_out_ms"]),
    ("tick_budget_ms", "budget ms", lambda r: r["load"]["server"]["tick_budget_ms"]),
    ("late_ticks", "late ticks", lambda r: r["load"]["server"]["late_ticks"]),
    ("character_cost_us", "us/character", lambda r: r["load"]["server"].get("character_cost_us", 0.0)),
    ("bytes_per_second", "MB/s", lambda r: r["load"]["bytes_per_second"]),
    ("load_average", "load avg", lambda r: r["load_average"]),
]
# The Markdown table's columns (the CSV has them all).
TABLE = ["world_characters", "tick_rate", "clients", "fps", "format", "client_fps_min", "drops", "latency_p99_ms",
         "event_p50_ms", "event_p99_ms", "world_ms", "fan_out_ms", "late_ticks", "load_average"]


def event(run, key):
    e = run["load"].get("event_latency_ms")
    if not e or (key != "samples" and not e["samples"]):
        return ""  # not measured (no --event-latency, or no command's effect was seen)
    return e[key]


def rows(runs):
    return [{name: get(r) for name, _, get in COLUMNS} for r in runs]


def fmt(name, v):
    if v == "":
        return "—"
    if name == "bytes_per_second":
        return "%.1f" % (v / 1e6)
    if isinstance(v, float):
        return "%.2f" % v if abs(v) < 1000 else "%.0f" % v
    return str(v)


def markdown(table):
    heads = {name: head for name, head, _ in COLUMNS}
    out = ["| " + " | ".join(heads[c] for c in TABLE) + " |", "|" + "---|" * len(TABLE)]
    for row in table:
        out.append("| " + " | ".join(fmt(c, row[c]) for c in TABLE) + " |")
    return "\n".join(out) + "\n"


def esc(text):
    return str(text).replace("&", "&amp;").replace("<", "&lt;").replace(">", "&gt;")


def svg(table):
    colours = ["#1f77b4", "#d62728", "#2ca02c", "#9467bd", "#ff7f0e", "#8c564b", "#e377c2", "#17becf"]
    series = {}
    for row in table:
        key = (row["world_characters"], row["tick_rate"], row["fps"], row["format"])
        series.setdefault(key, []).append(row)
    xs = sorted({row["clients"] for row in table}) or [1]
    x_lo, x_hi = 0, max(xs) * 1.05
    panels = [("slowest client's frames per second", "client_fps_min", None),
              ("command -> frame latency p99 (ms)", "event_p99_ms", None)]
    w, h, margin, gap = 820, 300, 60, 40
    total_h = len(panels) * (h + gap) + 70 + 18 * len(series)
    parts = ['<svg xmlns="http://www.w3.org/2000/svg" width="%d" height="%d" font-family="sans-serif" '
             'font-size="12">' % (w, total_h), '<rect width="100%" height="100%" fill="white"/>',
             '<text x="%d" y="20" font-size="15">guffd capacity sweep (tools/capacity-sweep.sh)</text>' % margin]
    for p, (title, column, _) in enumerate(panels):
        top = 40 + p * (h + gap)
        vals = [row[column] for row in table if row[column] != ""]
        targets = []
        if column == "client_fps_min":
            targets = sorted({row["fps"] for row in table})
        else:
            targets = sorted({1000.0 / row["tick_rate"] + 5.0 for row in table})
        y_hi = max(vals + targets + [1.0]) * 1.1
        px = lambda x: margin + (x - x_lo) / (x_hi - x_lo) * (w - 2 * margin)
        py = lambda y: top + h - y / y_hi * h
        parts.append('<text x="%d" y="%d" font-weight="bold">%s</text>' % (margin, top - 6, esc(title)))
        parts.append('<rect x="%d" y="%d" width="%d" height="%d" fill="none" stroke="#888"/>' %
                     (margin, top, w - 2 * margin, h))
        for i in range(6):
            y = y_hi * i / 5
            parts.append('<line x1="%d" x2="%d" y1="%.1f" y2="%.1f" stroke="#eee"/>' % (margin, w - margin, py(y), py(y)))
            parts.append('<text x="%d" y="%.1f" text-anchor="end">%.3g</text>' % (margin - 4, py(y) + 4, y))
        for x in xs:
            parts.append('<text x="%.1f" y="%d" text-anchor="middle">%d</text>' % (px(x), top + h + 14, x))
        parts.append('<text x="%d" y="%d" text-anchor="middle">clients</text>' % (w // 2, top + h + 30))
        for t in targets:
            label = "asked %g fps" % t if column == "client_fps_min" else "target %.1f ms" % t
            parts.append('<line x1="%d" x2="%d" y1="%.1f" y2="%.1f" stroke="#555" stroke-dasharray="5,4"/>' %
                         (margin, w - margin, py(t), py(t)))
            parts.append('<text x="%d" y="%.1f" text-anchor="end" fill="#555">%s</text>' %
                         (w - margin - 4, py(t) - 4, esc(label)))
        for s, (key, pts) in enumerate(sorted(series.items())):
            pts = sorted((r["clients"], r[column]) for r in pts if r[column] != "")
            if not pts:
                continue
            colour = colours[s % len(colours)]
            path = " ".join("%.1f,%.1f" % (px(x), py(y)) for x, y in pts)
            parts.append('<polyline points="%s" fill="none" stroke="%s" stroke-width="2"/>' % (path, colour))
            for x, y in pts:
                parts.append('<circle cx="%.1f" cy="%.1f" r="3" fill="%s"/>' % (px(x), py(y), colour))
    legend_top = 40 + len(panels) * (h + gap)
    for s, key in enumerate(sorted(series)):
        colour = colours[s % len(colours)]
        y = legend_top + 18 * s
        parts.append('<rect x="%d" y="%d" width="14" height="4" fill="%s"/>' % (margin, y - 4, colour))
        parts.append('<text x="%d" y="%d">%s characters at %s Hz, %g fps, %s</text>' %
                     (margin + 20, y, "{:,}".format(key[0]), key[1], key[2], esc(key[3])))
    parts.append("</svg>")
    return "\n".join(parts) + "\n"


def main(argv):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("sweep")
    ap.add_argument("--csv")
    ap.add_argument("--md")
    ap.add_argument("--svg")
    a = ap.parse_args(argv)
    with open(a.sweep) as f:
        runs = json.load(f)
    table = rows(runs)
    if a.csv:
        with open(a.csv, "w", newline="") as f:
            w = csv.writer(f)
            w.writerow([name for name, _, _ in COLUMNS])
            for row in table:
                w.writerow([row[name] for name, _, _ in COLUMNS])
    text = markdown(table)
    if a.md:
        with open(a.md, "w") as f:
            f.write(text)
    if a.svg:
        with open(a.svg, "w") as f:
            f.write(svg(table))
    sys.stdout.write(text)
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
