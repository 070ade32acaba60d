#!/usr/bin/env python3
"""Runs the shell blocks of the documentation that are marked runnable.

    run_blocks.py [--slow] ARCMAS_CLI SOURCE_DIR SCRATCH_DIR [PAGE...]

A block is marked by an HTML comment on the line right before its fence,
which the rendered page does not show:

    <!-- runnable -->
    ```sh
    arcmas run scenarios/cowbarn/case_iib.yaml scenarios/cowbarn/arc.yaml
    ```

`<!-- slow -->` marks a block that runs as written but takes longer than
60 s: it is not run, unless --slow is given. With --slow only the pages
that hold a slow block are run, their runnable and slow blocks in order (a
slow block may build on the runnable ones before it), a slow block within
30 min; the blocks that build or start the llama.cpp server of
tools/llama-peer.sh are left out, since the live_server tests run that
script. A usage synopsis is not marked.
A block marked `<!-- prints -->`, after a runnable block, is what that
block prints: each of its lines but `...` must appear in the output (stdout
and stderr together), in order, as part of a line; a `...` within a line
stands for what is left out there.

The pages are README.md and every docs/**/*.md (or the PAGEs given). Each
page's blocks run in order, in a scratch folder of their own that holds a
symbolic link to every top-level entry of the source tree but build/ and
runs/, and build/release linked to the build tree of the CLI (ARCMAS_CLI
is its bin/arcmas), with the CLI's folder first on PATH, each block under `bash -e -o
pipefail` within 60 s. Exit 0 when every block exits 0 and prints what it
says, 1 otherwise. Python 3 standard library only.
"""
import os
import re
import shutil
import subprocess
import sys
import time
from pathlib import Path

TIMEOUT_S = 60
SLOW_TIMEOUT_S = 1800
COVERED_ELSEWHERE = ("llama-peer.sh",)  # the live_server tests run it
MARK = re.compile(r"^<!--\s*(runnable|slow|prints)\s*-->\s*$")
FENCE = re.compile(r"^(\s*)(```+|~~~+)\s*([A-Za-z0-9_+-]*)")


def blocks(path):
    """(marker, first line number, text) of every marked fenced block."""
    lines = path.read_text(encoding="utf-8").split("\n")
    out, i = [], 0
    while i < len(lines):
        m = MARK.match(lines[i])
        f = FENCE.match(lines[i + 1]) if m and i + 1 < len(lines) else None
        if m and not f:
            sys.exit(f"error: {path}:{i + 1}: a <!-- {m.group(1)} --> marker must be right before a fenced block")
        if f:
            indent, fence = f.group(1), f.group(2)
            body, j = [], i + 2
            while j < len(lines) and not lines[j].strip().startswith(fence):
                body.append(lines[j][len(indent):] if lines[j].startswith(indent) else lines[j])
                j += 1
            if j == len(lines):
                sys.exit(f"error: {path}:{i + 2}: the fenced block is not closed")
            out.append((m.group(1), i + 2, "\n".join(body) + "\n"))
            i = j + 1
            continue
        i += 1
    return out


def scratch_for(source, scratch, page, build_dir):
    folder = scratch / re.sub(r"[^A-Za-z0-9_.-]", "_", str(page))
    if folder.exists():
        shutil.rmtree(folder)
    folder.mkdir(parents=True)
    for entry in source.iterdir():
        if entry.name in ("build", "runs") or entry.name.startswith("."):
            continue
        (folder / entry.name).symlink_to(entry)
    # build/release is the build tree the CLI comes from, as in the source
    # tree (a block may install from it); nothing else of build/ is there.
    (folder / "build").mkdir()
    (folder / "build" / "release").symlink_to(build_dir)
    return folder


def line_has(line, want):
    """want's parts between '...'s are in line, in order."""
    at = 0
    for part in (p.strip() for p in want.split("...")):
        at = line.find(part, at)
        if at < 0:
            return False
        at += len(part)
    return True


def prints_ok(expected, output):
    """Every expected line but '...' is part of an output line, in order;
    '...' inside a line stands for what is left out there."""
    got = [line.rstrip() for line in output.splitlines()]
    at = 0
    for want in expected.splitlines():
        want = want.rstrip()
        if not want or want.strip() == "...":
            continue
        while at < len(got) and not line_has(got[at], want):
            at += 1
        if at == len(got):
            return want
        at += 1
    return None


def main():
    args = sys.argv[1:]
    run_slow = bool(args) and args[0] == "--slow"
    if run_slow:
        args = args[1:]
    if len(args) < 3:
        sys.exit(__doc__)
    cli = Path(args[0]).resolve()
    source, scratch = Path(args[1]).resolve(), Path(args[2]).resolve()
    pages = [Path(p) for p in args[3:]] or [Path("README.md")] + sorted(
        p.relative_to(source) for p in (source / "docs").rglob("*.md"))
    env = dict(os.environ)
    env["PATH"] = f"{cli.parent}{os.pathsep}{env.get('PATH', '')}"
    env.pop("ARCMAS_PLUGIN_PATH", None)
    failures, ran, slow = [], 0, 0
    for page in pages:
        found = blocks(source / page)
        if run_slow:
            found = [(k, n, t) for k, n, t in found if not (k == "slow" and any(c in t for c in COVERED_ELSEWHERE))]
            if not any(kind == "slow" for kind, _, _ in found):
                continue
        elif not any(kind == "runnable" for kind, _, _ in found):
            slow += sum(kind == "slow" for kind, _, _ in found)
            continue
        folder = scratch_for(source, scratch, page, cli.parent.parent)
        last = None  # (line, output) of the last runnable block
        for kind, line, text in found:
            where = f"{page}:{line}"
            if kind == "slow" and not run_slow:
                slow += 1
                continue
            if kind == "prints":
                if last is None:
                    failures.append(f"{where}: a <!-- prints --> block with no runnable block before it")
                    continue
                missing = prints_ok(text, last[1])
                if missing is not None:
                    failures.append(f"{where}: the block at {page}:{last[0]} did not print: {missing}\n"
                                    f"--- its output ---\n{last[1][-3000:]}")
                continue
            ran += 1
            slow += kind == "slow"
            limit = SLOW_TIMEOUT_S if kind == "slow" else TIMEOUT_S
            started = time.monotonic()
            try:
                r = subprocess.run(["bash", "-e", "-o", "pipefail", "-c", text], cwd=folder, env=env,
                                   stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True,
                                   timeout=limit)
            except subprocess.TimeoutExpired as e:
                out = e.stdout.decode(errors="replace") if isinstance(e.stdout, bytes) else (e.stdout or "")
                failures.append(f"{where}: took longer than {limit} s (mark it <!-- slow -->?)\n{text}"
                                f"--- output ---\n{out[-3000:]}")
                last = (line, out)
                continue
            last = (line, r.stdout)
            if r.returncode != 0:
                failures.append(f"{where}: exited {r.returncode}\n{text}--- output ---\n{r.stdout[-3000:]}")
            else:
                print(f"ok {where} ({time.monotonic() - started:.1f} s)")
        if run_slow:
            shutil.rmtree(folder, ignore_errors=True)  # a campaign's runs are large
    for f in failures:
        print(f"FAILED {f}")
    if run_slow:
        print(f"{ran} blocks run ({slow} of them slow), {len(failures)} failed")
        return 1 if failures or slow == 0 else 0
    print(f"{ran} runnable blocks run, {len(failures)} failed; {slow} marked slow, not run")
    return 1 if failures or ran == 0 else 0


if __name__ == "__main__":
    sys.exit(main())
