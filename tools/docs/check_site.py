#!/usr/bin/env python3
"""Builds the documentation site and checks it.

    check_site.py build SOURCE_DIR SCRATCH_DIR
    check_site.py links SOURCE_DIR SCRATCH_DIR

`build` runs `mkdocs build --strict` on SOURCE_DIR/mkdocs.yml into
SCRATCH_DIR/site: a page missing from the nav, a link to a missing page or
a broken setting fails it. `links` builds the site the same way and then
checks every internal href of every built page: the file it names must
exist and, where it has a #fragment, hold an element with that id
(MkDocs 1.4 does not check fragments), and so must README.md's links
into docs/. Exit 0 when all is well, 1 when
not, 77 (skipped) when mkdocs is not installed, unless the environment
variable CI is set: then a missing mkdocs fails.
Python 3 standard library only.
"""
import html.parser
import os
import shutil
import subprocess
import sys
from pathlib import Path
from urllib.parse import unquote, urlsplit

SKIPPED = 77


def build(source, scratch):
    mkdocs = shutil.which("mkdocs")
    if not mkdocs:
        if os.environ.get("CI"):
            print("error: mkdocs is not installed (Debian: apt-get install mkdocs mkdocs-material); CI is set, so this fails")
            sys.exit(1)
        print("skipped: mkdocs is not installed (Debian: apt-get install mkdocs mkdocs-material)")
        sys.exit(SKIPPED)
    site = scratch / "site"
    if site.exists():
        shutil.rmtree(site)
    scratch.mkdir(parents=True, exist_ok=True)
    r = subprocess.run([mkdocs, "build", "--strict", "--config-file", str(source / "mkdocs.yml"),
                        "--site-dir", str(site)], capture_output=True, text=True, timeout=300)
    if r.returncode != 0:
        print(r.stdout + r.stderr)
        print(f"error: mkdocs build --strict failed (exit {r.returncode}); reproduce with "
              f"`mkdocs build --strict` in the repository's root")
        sys.exit(1)
    # Warnings that --strict does not count still deserve a look.
    for line in (r.stdout + r.stderr).splitlines():
        if line.startswith("WARNING"):
            print(line)
    return site


class Page(html.parser.HTMLParser):
    def __init__(self):
        super().__init__(convert_charrefs=True)
        self.ids = set()
        self.hrefs = []  # (line, href)

    def handle_starttag(self, tag, attrs):
        a = dict(attrs)
        if a.get("id"):
            self.ids.add(a["id"])
        if tag == "a" and a.get("name"):
            self.ids.add(a["name"])
        if tag in ("a", "link", "area") and a.get("href") is not None:
            self.hrefs.append((self.getpos()[0], a["href"]))


def parse(path):
    p = Page()
    p.feed(path.read_text(encoding="utf-8", errors="replace"))
    return p


def check_links(site):
    pages = {path: parse(path) for path in site.rglob("*.html")}
    problems, checked = [], 0
    for path, page in sorted(pages.items()):
        rel = path.relative_to(site)
        for line, href in page.hrefs:
            parts = urlsplit(href)
            if parts.scheme or parts.netloc or href.startswith(("mailto:", "javascript:", "data:")):
                continue
            checked += 1
            if parts.path.startswith("/"):  # from the site's root (404.html)
                target = (site / unquote(parts.path).lstrip("/")).resolve()
            elif parts.path:
                target = (path.parent / unquote(parts.path)).resolve()
                if target.is_dir():
                    target = target / "index.html"
            else:
                target = path.resolve()
            try:
                target.relative_to(site.resolve())
            except ValueError:
                problems.append(f"{rel}:{line}: {href}: leaves the site")
                continue
            if not target.exists():
                problems.append(f"{rel}:{line}: {href}: no such file in the site")
                continue
            if parts.fragment:
                ids = pages[target].ids if target in pages else parse(target).ids if target.suffix == ".html" else set()
                if unquote(parts.fragment) not in ids:
                    problems.append(f"{rel}:{line}: {href}: no element with id '{parts.fragment}' in "
                                    f"{target.relative_to(site.resolve())}")
    return problems, checked, len(pages)


def check_readme(source, site):
    """README.md is not a page of the site, but its links into docs/ must
    name a built page and, with a #fragment, an id in it."""
    import re
    problems, checked = [], 0
    readme = source / "README.md"
    for n, line in enumerate(readme.read_text(encoding="utf-8").split("\n"), 1):
        for href in re.findall(r"\]\(([^)\s]+)\)", line):
            parts = urlsplit(href)
            if parts.scheme or not parts.path.startswith("docs/") or not parts.path.endswith(".md"):
                continue
            checked += 1
            target = site / (parts.path[len("docs/"):-len(".md")] + ".html")
            if not target.exists():
                problems.append(f"README.md:{n}: {href}: no such page in docs/")
            elif parts.fragment and unquote(parts.fragment) not in parse(target).ids:
                problems.append(f"README.md:{n}: {href}: no heading with id '{parts.fragment}' in {parts.path}")
    return problems, checked


def main():
    if len(sys.argv) != 4 or sys.argv[1] not in ("build", "links"):
        sys.exit(__doc__)
    source, scratch = Path(sys.argv[2]).resolve(), Path(sys.argv[3]).resolve()
    site = build(source, scratch)
    if sys.argv[1] == "build":
        print(f"mkdocs build --strict: {sum(1 for _ in site.rglob('*.html'))} pages built")
        return 0
    # Pages are found by their resolved paths.
    site = site.resolve()
    problems, checked, n_pages = check_links(site)
    readme_problems, readme_checked = check_readme(source, site)
    problems += readme_problems
    checked += readme_checked
    for p in problems:
        print(p)
    if problems:
        print(f"error: {len(problems)} broken links or anchors (the line numbers are of the built HTML; "
              f"fix the Markdown page of the same name under docs/)")
        return 1
    print(f"{checked} internal links and anchors in {n_pages} pages resolve")
    return 0


if __name__ == "__main__":
    sys.exit(main())
