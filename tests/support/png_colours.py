#!/usr/bin/env python3
"""Per panel of every figure listed in DIR/figures.json, the number of
distinct colours drawn over at least MIN pixels inside the panel's box, read
back from the PNG with matplotlib's image reader.

    png_colours.py DIR [MIN]   prints "FILE<TAB>PANEL<TAB>COUNT" lines
"""
import collections
import json
import pathlib
import sys

import matplotlib.image

out = pathlib.Path(sys.argv[1])
least = int(sys.argv[2]) if len(sys.argv) > 2 else 20
for figure in json.loads((out / "figures.json").read_text())["figures"]:
    image = matplotlib.image.imread(out / figure["file"])
    for panel in figure["panels"]:
        left, top, right, bottom = panel["box"]
        pixels = image[top:bottom, left:right, :3].reshape(-1, 3)
        counts = collections.Counter(map(tuple, (pixels * 255).round().astype(int).tolist()))
        print(f"{figure['file']}\t{panel['title']}\t{sum(1 for n in counts.values() if n >= least)}")
