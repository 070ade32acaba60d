#!/usr/bin/env python3
"""Load `arcmas serve`'s page of a running run in headless Chromium through
the DevTools protocol and print, as one JSON object, what the serve page
test checks:

    cdp_serve_check.py CHROMIUM RUN_PAGE_URL WORK_DIR RUN_DIR  ->  JSON on stdout

- "console_errors", "external_requests": as cdp_report_check.py, except that
  requests to the server itself (the page's origin) are allowed;
- "charts": whether the page draws with the chart script; "static_note";
- "reads": two reads of the page a few seconds apart while the run writes:
  the rows it has read, the trajectory bytes its figure data covers, the
  filled columns of the first overlay series, and "prefix_mismatches": how
  many bucket values (min, max, last) of every overlay series differ from
  the same reduction computed here from the first that-many bytes of
  RUN_DIR/trajectory.csv (0: equal);
- "plot_area": colours and luminance variance of the first plot's area
  after the second read;
- "hover": the first panel's read-out with the pointer in the middle of
  what it has drawn;
- "zoom": every plot's time range before and after a drag across the first
  plot (the second quarter of what it shows so far), and again after the
  page has read more rows ("kept");
- "toggle": the series shown before and after a click on the first legend
  entry, and the entry's aria-pressed;
- "limit_labels": as cdp_report_check.py;
- "export": the start and length of the first figure's SVG and PNG;
- "final": once the run is complete and the page has read everything
  again, the page's figure data is written to WORK_DIR/page_figure_data.json
  and "final" holds its path, the page's row count and the bytes covered.

python3-websocket (Debian) is the one module it needs beyond the standard
library. Exits 2 with one line on stderr when the browser cannot be driven.
"""
import json
import os
import sys
import time

from cdp_report_check import LIMIT_LABELS, RECT, fail, image_stats, start_browser, stop_browser


def reduce_prefix(text, layout, signals):
    """min, max and last per bucket of each signal over the whole lines of
    @p text, as figure_data() and the page compute them."""
    lines = text.split("\n")
    header = lines[0].split(",")
    idx = {h: i for i, h in enumerate(header)}
    n, lo_t, hi_t = layout["columns"], 0.0, float(layout["t_to_s"])
    red = {s: ([None] * n, [None] * n, [None] * n) for s in signals if s in idx}
    for line in lines[1:]:
        if not line:
            continue
        f = line.split(",")
        try:
            t = float(f[0])
        except ValueError:
            continue
        if not (lo_t <= t <= hi_t):
            continue
        b = min(int((t - lo_t) / (hi_t - lo_t) * n), n - 1)
        for s, (mn, mx, last) in red.items():
            cell = f[idx[s]]
            try:
                y = float(cell) if cell != "" else float("nan")
            except ValueError:
                continue
            if y != y or y in (float("inf"), float("-inf")):
                continue
            if mn[b] is None or y < mn[b]:
                mn[b] = y
            if mx[b] is None or y > mx[b]:
                mx[b] = y
            last[b] = y
    return red


class ServePage:
    def __init__(self, page, origin):
        self.p = page
        self.origin = origin
        page.allowed = lambda url: url.startswith(origin + "/") or url.split(":", 1)[0] in ("data", "about", "blob")

    def wait_for(self, expr, seconds, what):
        end = time.time() + seconds
        while time.time() < end:
            if self.p.eval(expr):
                return
            self.p.pump(0.2)
        fail(f"{what}: not seen within {seconds} s")

    def read(self, run_dir):
        """One consistent read of the page's figure data, checked against the file's prefix."""
        snap = self.p.eval("JSON.stringify({rows: arcmasLive.rows, offset: arcmasLive.data_offset,"
                           " layout: arcmasLive.layout, data: arcmasLive.data})")
        snap = json.loads(snap)
        with open(os.path.join(run_dir, "trajectory.csv"), "rb") as f:
            text = f.read(snap["offset"]).decode("utf-8")
        overlay = next(f for f in snap["data"]["figures"] if f["name"] == "overlay")
        signals = sorted({s["signal"] for p in overlay["panels"] for s in p["series"]})
        red = reduce_prefix(text, snap["layout"], signals)
        mismatches, compared = 0, 0
        for p in overlay["panels"]:
            for s in p["series"]:
                mn, mx, last = red[s["signal"]]
                for page_values, ours in ((s["lo"], mn), (s["hi"], mx), (s["y"], last)):
                    compared += len(ours)
                    mismatches += sum(1 for a, b in zip(page_values, ours) if a != b)
        first = overlay["panels"][0]["series"][0]["y"]
        return {"rows": snap["rows"], "offset": snap["offset"], "text_rows": max(0, text.count("\n") - 1),
                "filled": sum(1 for v in first if v is not None), "compared": compared,
                "prefix_mismatches": mismatches}


def main():
    if len(sys.argv) != 5:
        fail("usage: cdp_serve_check.py CHROMIUM RUN_PAGE_URL WORK_DIR RUN_DIR")
    chromium, url, work, run_dir = sys.argv[1:5]
    origin = url.split("/run", 1)[0]
    browser, p = start_browser(chromium, work)
    try:
        page = ServePage(p, origin)
        p.page_url = url
        p.send("Page.navigate", url=url)
        for _ in range(600):
            if any(e.get("method") == "Page.loadEventFired" for e in p.events):
                break
            p.pump(0.1)
        out = {"charts": bool(p.eval("!!(window.arcmasLive && arcmasLive.charts)")),
               "static_note": p.eval("(document.getElementById('static-figures-note') || {}).textContent || ''")}
        if not out["charts"]:
            p.pump(2.5)
            out["console_errors"], out["external_requests"] = p.console_errors, p.external
            print(json.dumps(out))
            return
        page.wait_for("!!(arcmasLive.data && arcmasLive.rows > 0 && window.arcmasCharts)", 60, "the first figures")
        first = page.read(run_dir)
        # The run goes on writing; the page reads it on its next polls.
        page.wait_for(f"arcmasLive.data_offset > {first['offset']}", 30, "the figures growing")
        second = page.read(run_dir)
        out["reads"] = [first, second]
        out["figures"] = p.eval("arcmasCharts.figures.map(F => F.fig.name)")
        out["plot_area"] = image_stats(p.shot(p.eval(f"(e => {{ e.scrollIntoView(); return {RECT}(e); }})"
                                                     "(arcmasCharts.plots[0].u.over)")))

        out["limit_labels"] = p.eval(LIMIT_LABELS)
        ranges = "arcmasCharts.plots.map(p => [p.u.scales.x.min, p.u.scales.x.max])"
        before = p.eval(ranges)
        over = p.eval("(e => { e.scrollIntoView(); const r = e.getBoundingClientRect();"
                      " return {x: r.left, y: r.top, width: r.width, height: r.height}; })(arcmasCharts.plots[0].u.over)")
        # Across the second quarter of what has been drawn so far.
        drawn = p.eval("arcmasLive.last_t / 3600 / arcmasLive.data.t_to_h")
        y = over["y"] + over["height"] / 2
        p.mouse("mouseMoved", over["x"] + over["width"] * drawn * 0.5, y, 0)
        p.pump(0.3)
        out["hover"] = p.eval("arcmasCharts.figures[0].el.querySelector('.arcmas-readout').textContent")
        x0, x1 = over["x"] + over["width"] * drawn * 0.25, over["x"] + over["width"] * drawn * 0.5
        p.mouse("mouseMoved", x0, y, 0)
        p.mouse("mousePressed", x0, y, 1)
        for k in range(1, 11):
            p.mouse("mouseMoved", x0 + (x1 - x0) * k / 10, y, 1)
        p.mouse("mouseReleased", x1, y, 0)
        p.pump(0.3)
        after = p.eval(ranges)
        offset = p.eval("arcmasLive.data_offset")
        page.wait_for(f"arcmasLive.data_offset > {offset}", 30, "more rows after the zoom")
        p.pump(0.3)
        out["zoom"] = {"before": before, "after": after, "kept": p.eval(ranges)}

        shown = ("(F => Object.values(F.legend.entries).map(e => e.bound.map(b => b.ids.map(i => b.u.series[i].show))))"
                 "(arcmasCharts.figures[0])")
        before = p.eval(shown)
        b = p.eval("(e => { e.scrollIntoView(); const r = e.getBoundingClientRect();"
                   " return {x: r.left + r.width / 2, y: r.top + r.height / 2}; })"
                   "(arcmasCharts.figures[0].legend.box.querySelector('.arcmas-legend-entry'))")
        p.mouse("mouseMoved", b["x"], b["y"], 0)
        p.mouse("mousePressed", b["x"], b["y"], 1)
        p.mouse("mouseReleased", b["x"], b["y"], 0)
        p.pump(0.3)
        out["toggle"] = {"before": before, "after": p.eval(shown),
                         "pressed": p.eval("arcmasCharts.figures[0].legend.box.querySelector('.arcmas-legend-entry')"
                                           ".getAttribute('aria-pressed')")}
        name = out["figures"][0]
        svg = p.eval(f"arcmasCharts.exportFigure({json.dumps(name)}, 'svg')")
        png = p.eval(f"arcmasCharts.exportFigure({json.dumps(name)}, 'png')")
        parses = p.eval("(s => !new DOMParser().parseFromString(s, 'image/svg+xml').querySelector('parsererror'))("
                        + json.dumps(svg) + ")")
        out["export"] = {"svg_head": svg[:5], "svg_length": len(svg), "svg_parses": parses,
                         "png_head": png[:22], "png_length": len(png)}

        page.wait_for("arcmasLive.status === 'complete'", 300, "the run complete")
        p.eval("arcmasLive.refresh()")
        final = os.path.join(work, "page_figure_data.json")
        with open(final, "w", encoding="utf-8") as f:
            f.write(p.eval("JSON.stringify(arcmasLive.data)"))
        out["final"] = {"file": final, "rows": p.eval("arcmasLive.rows"), "offset": p.eval("arcmasLive.data_offset")}
        p.pump(0.3)
        out["console_errors"], out["external_requests"] = p.console_errors, p.external
        print(json.dumps(out))
    finally:
        stop_browser(browser)


if __name__ == "__main__":
    main()
