#!/usr/bin/env python3
"""Load a report page in headless Chromium through the DevTools protocol and
print, as one JSON object, what the page tests check:

    cdp_report_check.py CHROMIUM PAGE.html WORK_DIR  ->  JSON on stdout

- "console_errors", "external_requests": console errors and uncaught
  exceptions; every request other than the page itself, data:, about: and
  blob: (each is also failed, so nothing leaves the machine);
- "figures": per figure its name, plot count, legend entries, the area in
  px^2 where the legend overlaps a plot area, and the colours and luminance
  variance of its screenshot and of each plot area's;
- "zoom": every plot's time range before and after a mouse drag across the
  first plot, and after a double-click on the last;
- "toggle": the series shown before and after a click on the first legend
  entry of the first series figure, and the number of plots it touched;
- "export": per figure the start and length of its SVG and PNG exports and
  whether the SVG parses;
- "limit_labels": how many labels of limit lines are drawn, and how many of
  them reach outside their plot area (over the axes' numbers);
- "pwned": whether a script injected through the data ran;
- "box_plots", "box_hover", "box_away": on collect's page, the number of
  interactive box plots and the read-out with the pointer on the first dot
  and away from it.

python3-websocket (Debian) is the one module it needs beyond the standard
library. Exits 2 with one line on stderr when the browser cannot be driven.
"""
import base64
import json
import os
import subprocess
import sys
import time
import urllib.request

import websocket

from png_decode import png_rows


def fail(message):
    print(f"cdp_report_check.py: {message}", file=sys.stderr)
    sys.exit(2)


def png_pixels(data):
    """(width, height, rows of RGB tuples) of an 8-bit RGB/RGBA PNG."""
    try:
        width, height, channels, lines = png_rows(data)
    except ValueError as e:
        fail(f"screenshot: {e}")
    if channels not in (3, 4):
        fail(f"unsupported screenshot PNG ({channels} samples a pixel)")
    rows = [[tuple(line[x * channels:x * channels + 3]) for x in range(width)] for line in lines]
    return width, height, rows


def image_stats(png):
    w, h, rows = png_pixels(png)
    colours, n, s, s2 = set(), 0, 0.0, 0.0
    for row in rows:
        for r, g, b in row:
            colours.add((r, g, b))
            lum = 0.299 * r + 0.587 * g + 0.114 * b
            n += 1
            s += lum
            s2 += lum * lum
    mean = s / n if n else 0.0
    return {"width": w, "height": h, "colours": len(colours), "variance": s2 / n - mean * mean if n else 0.0}


class Page:
    def __init__(self, url):
        self.ws = websocket.create_connection(url, timeout=60, suppress_origin=True)
        self.next_id = 0
        self.events = []
        self.page_url = None
        self.console_errors = []
        self.external = []

    def send(self, method, **params):
        self.next_id += 1
        me = self.next_id
        self.ws.send(json.dumps({"id": me, "method": method, "params": params}))
        while True:
            msg = json.loads(self.ws.recv())
            if msg.get("id") == me:
                if "error" in msg:
                    fail(f"{method}: {msg['error']}")
                return msg.get("result", {})
            self.on_event(msg)

    def on_event(self, msg):
        method, p = msg.get("method"), msg.get("params", {})
        if method == "Runtime.consoleAPICalled" and p.get("type") in ("error", "assert"):
            self.console_errors.append(" ".join(str(a.get("value", a.get("description", ""))) for a in p.get("args", [])))
        elif method == "Runtime.exceptionThrown":
            d = p.get("exceptionDetails", {})
            self.console_errors.append(d.get("exception", {}).get("description", d.get("text", "exception")))
        elif method == "Log.entryAdded" and p.get("entry", {}).get("level") == "error":
            self.console_errors.append(p["entry"].get("text", ""))
        elif method == "Network.requestWillBeSent":
            self.note_request(p.get("request", {}).get("url", ""))
        elif method == "Fetch.requestPaused":
            url = p.get("request", {}).get("url", "")
            if self.allowed(url):
                self.ws.send(json.dumps({"id": 0, "method": "Fetch.continueRequest", "params": {"requestId": p["requestId"]}}))
            else:
                self.note_request(url)
                self.ws.send(json.dumps({"id": 0, "method": "Fetch.failRequest",
                                         "params": {"requestId": p["requestId"], "errorReason": "BlockedByClient"}}))
        self.events.append(msg)

    def allowed(self, url):
        return url == self.page_url or url.split(":", 1)[0] in ("data", "about", "blob")

    def note_request(self, url):
        if not self.allowed(url) and url not in self.external:
            self.external.append(url)

    def pump(self, seconds):
        end = time.time() + seconds
        self.ws.settimeout(0.1)
        while time.time() < end:
            try:
                self.on_event(json.loads(self.ws.recv()))
            except websocket.WebSocketTimeoutException:
                pass
        self.ws.settimeout(60)

    def eval(self, expr):
        r = self.send("Runtime.evaluate", expression=expr, returnByValue=True, awaitPromise=True)
        if "exceptionDetails" in r:
            fail(f"evaluating {expr[:60]!r}: {r['exceptionDetails'].get('exception', {}).get('description')}")
        return r.get("result", {}).get("value")

    def mouse(self, kind, x, y, buttons):
        self.send("Input.dispatchMouseEvent", type=kind, x=x, y=y, button="left", buttons=buttons, clickCount=1)

    def shot(self, rect):
        r = self.send("Page.captureScreenshot", format="png", captureBeyondViewport=True,
                      clip={"x": rect["x"], "y": rect["y"], "width": rect["width"], "height": rect["height"], "scale": 1})
        return base64.b64decode(r["data"])


RECT = "(e => { const r = e.getBoundingClientRect(); return {x: r.left + scrollX, y: r.top + scrollY, width: r.width, height: r.height}; })"


# Every limit line's label drawn, and how many of them leave their plot area.
LIMIT_LABELS = ("(() => { let n = 0, out = 0; arcmasCharts.plots.forEach(p => { const r = devicePixelRatio, b = p.u.bbox;"
                " (p.u.arcmasLimitLabels || []).forEach(l => { n += 1; if (l.left < b.left / r || l.right > (b.left + b.width) / r"
                " || l.top < b.top / r || l.bottom > (b.top + b.height) / r) out += 1; }); });"
                " return {drawn: n, outside_plot_area: out}; })()")


def overlap(a, b):
    w = min(a["x"] + a["width"], b["x"] + b["width"]) - max(a["x"], b["x"])
    h = min(a["y"] + a["height"], b["y"] + b["height"]) - max(a["y"], b["y"])
    return max(0.0, w) * max(0.0, h)


def start_browser(chromium, work):
    """Headless Chromium with its profile in WORK_DIR/profile: (the process,
    a Page on its first tab with the domains the checks use enabled and every
    request paused for Page.allowed)."""
    profile = os.path.join(work, "profile")
    os.makedirs(profile, exist_ok=True)
    port_file = os.path.join(profile, "DevToolsActivePort")
    if os.path.exists(port_file):
        os.remove(port_file)
    browser = subprocess.Popen([chromium, "--headless", "--no-sandbox", "--disable-gpu", "--no-first-run",
                                "--remote-debugging-port=0", "--remote-allow-origins=*", f"--user-data-dir={profile}",
                                "--window-size=1400,1000", "about:blank"],
                               stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    try:
        for _ in range(300):
            if os.path.exists(port_file) and open(port_file).read().count("\n") >= 1:
                break
            time.sleep(0.1)
        else:
            fail("chromium wrote no DevToolsActivePort in 30 s")
        port = int(open(port_file).read().split("\n")[0])
        targets = json.load(urllib.request.urlopen(f"http://127.0.0.1:{port}/json/list", timeout=30))
        target = next(t for t in targets if t.get("type") == "page")
        p = Page(target["webSocketDebuggerUrl"])
        for m in ("Runtime.enable", "Log.enable", "Network.enable", "Page.enable"):
            p.send(m)
        p.send("Fetch.enable", patterns=[{"urlPattern": "*"}])
        p.send("Emulation.setDeviceMetricsOverride", width=1400, height=1000, deviceScaleFactor=1, mobile=False)
        return browser, p
    except BaseException:
        stop_browser(browser)
        raise


def stop_browser(browser):
    browser.terminate()
    try:
        browser.wait(10)
    except subprocess.TimeoutExpired:
        browser.kill()


def main():
    if len(sys.argv) != 4:
        fail("usage: cdp_report_check.py CHROMIUM PAGE.html WORK_DIR")
    chromium, page_file, work = sys.argv[1], os.path.abspath(sys.argv[2]), sys.argv[3]
    browser, p = start_browser(chromium, work)
    try:
        p.page_url = "file://" + page_file
        p.send("Page.navigate", url=p.page_url)
        for _ in range(600):
            if any(e.get("method") == "Page.loadEventFired" for e in p.events):
                break
            p.pump(0.1)
        p.pump(0.5)
        out = {"console_errors": p.console_errors, "external_requests": p.external,
               "charts": bool(p.eval("!!window.arcmasCharts")),
               "pwned": p.eval("window.__pwned === undefined ? null : String(window.__pwned)"),
               "static_note": p.eval("(document.getElementById('static-figures-note') || {}).textContent || ''"),
               "figures": [], "export": []}
        if p.eval("!!window.arcmasBoxPlots"):
            # collect's box plots: hover the first dot of the first plot.
            out["box_plots"] = p.eval("arcmasBoxPlots.length")
            out["box_static_hidden"] = p.eval("[...document.querySelectorAll('.arcmas-box-static')]"
                                              ".every(e => e.style.display === 'none')")
            dot = p.eval("(B => { B.u.root.scrollIntoView(); const r = B.u.over.getBoundingClientRect();"
                         " const g = B.data.groups.findIndex(g => g.points.length);"
                         " const v = B.data.groups[g].points[0][0];"
                         " return {x: r.left + B.u.valToPos(v, 'x'), y: r.top + B.rowY(g) / devicePixelRatio - B.u.bbox.top / devicePixelRatio,"
                         " name: B.data.groups[g].points[0][1]}; })(arcmasBoxPlots[0])")
            p.mouse("mouseMoved", dot["x"], dot["y"], 0)
            p.pump(0.3)
            out["box_hover"] = {"name": dot["name"], "readout": p.eval("arcmasBoxPlots[0].readout.textContent")}
            p.mouse("mouseMoved", dot["x"], dot["y"] - 60, 0)
            p.pump(0.2)
            out["box_away"] = p.eval("arcmasBoxPlots[0].readout.textContent")
        if not out["charts"]:
            out["console_errors"], out["external_requests"] = p.console_errors, p.external
            print(json.dumps(out))
            return
        names = p.eval("arcmasCharts.figures.map(f => f.fig.name)")
        out["legend_heads"] = p.eval("[...document.querySelectorAll('.arcmas-legend-head')].map(e => e.textContent)")
        for i, name in enumerate(names):
            fig_rect = p.eval(f"{RECT}(arcmasCharts.figures[{i}].el)")
            legend_rect = p.eval(f"{RECT}(arcmasCharts.figures[{i}].legend.box)")
            areas = p.eval(f"arcmasCharts.figures[{i}].plots.map(P => {RECT}(P.u.over))")
            entries = p.eval(f"arcmasCharts.figures[{i}].el.querySelectorAll('.arcmas-legend-entry').length")
            stats = image_stats(p.shot(fig_rect))
            # The plot areas alone: a figure whose drawing failed still has
            # its title, axes text and legend, but blank plot areas.
            plot_areas = [image_stats(p.shot(a)) for a in areas]
            out["figures"].append({"name": name, "plots": len(areas), "legend_entries": entries,
                                   "legend_overlap_px2": sum(overlap(legend_rect, a) for a in areas),
                                   "legend_width": legend_rect["width"], "legend_height": legend_rect["height"],
                                   "screenshot": stats, "plot_areas": plot_areas})
            svg = p.eval(f"arcmasCharts.exportFigure({json.dumps(name)}, 'svg')")
            png = p.eval(f"arcmasCharts.exportFigure({json.dumps(name)}, 'png')")
            parses = p.eval("(s => !new DOMParser().parseFromString(s, 'image/svg+xml').querySelector('parsererror'))("
                            + json.dumps(svg) + ")")
            out["export"].append({"name": name, "svg_head": svg[:5], "svg_length": len(svg), "svg_parses": parses,
                                  "png_head": png[:22], "png_length": len(png)})

        out["limit_labels"] = p.eval(LIMIT_LABELS)
        ranges = "arcmasCharts.plots.map(p => [p.u.scales.x.min, p.u.scales.x.max])"
        before = p.eval(ranges)
        over = p.eval(f"(e => {{ e.scrollIntoView(); const r = e.getBoundingClientRect(); return {{x: r.left, y: r.top, width: r.width, height: r.height}}; }})(arcmasCharts.plots[0].u.over)")
        y = over["y"] + over["height"] / 2
        x0, x1 = over["x"] + over["width"] * 0.25, over["x"] + over["width"] * 0.5
        p.mouse("mouseMoved", x0, y, 0)
        p.mouse("mousePressed", x0, y, 1)
        for k in range(1, 11):
            p.mouse("mouseMoved", x0 + (x1 - x0) * k / 10, y, 1)
        p.mouse("mouseReleased", x1, y, 0)
        p.pump(0.3)
        after = p.eval(ranges)
        # A double-click on another plot (the last: a raster) zooms every plot out.
        last = p.eval(f"(e => {{ e.scrollIntoView(); const r = e.getBoundingClientRect(); return {{x: r.left + r.width / 2, y: r.top + r.height / 2}}; }})(arcmasCharts.plots[arcmasCharts.plots.length - 1].u.over)")
        for clicks in (1, 2):
            p.send("Input.dispatchMouseEvent", type="mousePressed", x=last["x"], y=last["y"], button="left", buttons=1, clickCount=clicks)
            p.send("Input.dispatchMouseEvent", type="mouseReleased", x=last["x"], y=last["y"], button="left", buttons=0, clickCount=clicks)
        p.pump(0.3)
        out["zoom"] = {"before": before, "after": after, "reset": p.eval(ranges)}

        first = p.eval("arcmasCharts.figures.findIndex(f => f.fig.kind === 'series')")
        shown = (f"(F => Object.values(F.legend.entries).map(e => e.bound.map(b => b.ids.map(i => b.u.series[i].show))))"
                 f"(arcmasCharts.figures[{first}])")
        before = p.eval(shown)
        b = p.eval(f"(e => {{ e.scrollIntoView(); const r = e.getBoundingClientRect(); return {{x: r.left + r.width / 2, y: r.top + r.height / 2}}; }})"
                   f"(arcmasCharts.figures[{first}].legend.box.querySelector('.arcmas-legend-entry'))")
        p.mouse("mouseMoved", b["x"], b["y"], 0)
        p.mouse("mousePressed", b["x"], b["y"], 1)
        p.mouse("mouseReleased", b["x"], b["y"], 0)
        p.pump(0.3)
        out["toggle"] = {"figure": names[first], "before": before, "after": p.eval(shown),
                         "pressed": p.eval(f"arcmasCharts.figures[{first}].legend.box.querySelector('.arcmas-legend-entry').getAttribute('aria-pressed')")}
        p.pump(0.3)
        out["console_errors"], out["external_requests"] = p.console_errors, p.external
        print(json.dumps(out))
    finally:
        stop_browser(browser)


if __name__ == "__main__":
    main()
