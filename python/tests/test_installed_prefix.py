"""The module from an installed prefix that was moved after installation."""

import json
import os
import subprocess
import sys
import textwrap

import pytest

from conftest import BINARY

CMAKE = os.environ.get("CMAKE_COMMAND", "cmake")


@pytest.fixture(scope="module")
def moved_prefix(tmp_path_factory):
    tmp = tmp_path_factory.mktemp("prefix")
    first = tmp / "first"
    subprocess.run([CMAKE, "--install", str(BINARY), "--prefix", str(first)], check=True,
                   stdout=subprocess.DEVNULL)
    site = [p for p in first.glob("lib/python3*/site-packages/arcmas")]
    assert len(site) == 1, list(first.rglob("arcmas"))
    moved = tmp / "moved"
    os.rename(first, moved)
    return moved, site[0].parent.relative_to(first)


def run_python(code, site, cwd):
    env = {k: v for k, v in os.environ.items() if not k.startswith("ARCMAS_")}
    env["PYTHONPATH"] = str(site)
    return subprocess.run([sys.executable, "-c", textwrap.dedent(code)], env=env, cwd=cwd, capture_output=True,
                          text=True)


def test_compare_works_from_a_moved_prefix(moved_prefix, tmp_path):
    prefix, site_rel = moved_prefix
    # The build tree is out of reach: were the module to fall back on it,
    # the run would say so through arcmas.home().
    shared = prefix / "share" / "arcmas" / "scenarios" / "cowbarn"
    r = run_python(f"""
        import json, arcmas
        print(json.dumps(arcmas.home()))
        t = arcmas.compare({str(shared / 'case_iib.yaml')!r},
                           [{str(shared / 'arc.yaml')!r}, {str(shared / 'rule_mas.yaml')!r}],
                           set={{"duration": 600}}, jobs=2, out="cmp")
        print(json.dumps(list(t["architecture"])))
        print(t["completed"].tolist())
    """, prefix / site_rel, tmp_path)
    assert r.returncode == 0, r.stderr
    home, archs, completed = r.stdout.splitlines()[:3]
    home = json.loads(home)
    assert home["installed"] is True
    assert home["executable"] == str(prefix / "bin" / "arcmas")
    assert home["plugin_dir"] == str(prefix / "lib" / "arcmas" / "plugins")
    assert home["schema_dir"] == str(prefix / "share" / "arcmas" / "schemas")
    assert json.loads(archs) == ["arc", "rule_mas"]
    assert completed == "[1.0, 1.0]"
    assert (tmp_path / "cmp" / "table.csv").is_file()
    # In process too.
    r = run_python(f"""
        import arcmas
        r = arcmas.run({str(shared / 'case_iib.yaml')!r}, {str(shared / 'arc.yaml')!r}, set={{"duration": 60}})
        print(r.status, r.manifest["plugins"][0]["file"])
    """, prefix / site_rel, tmp_path)
    assert r.returncode == 0, r.stderr
    assert r.stdout == "complete cowbarn.so\n"

    # Its own plugins only: without the prefix's rule.so, rule_mas cannot
    # run, in process or in a worker, though the build tree has one.
    rule = prefix / "lib" / "arcmas" / "plugins" / "rule.so"
    os.rename(rule, rule.with_suffix(".away"))
    try:
        r = run_python(f"""
            import arcmas
            for call in (lambda: arcmas.run({str(shared / 'case_iib.yaml')!r}, {str(shared / 'rule_mas.yaml')!r}),
                         lambda: arcmas.compare({str(shared / 'case_iib.yaml')!r}, [{str(shared / 'rule_mas.yaml')!r}])):
                try:
                    call()
                    print("ran")
                except arcmas.ConfigError as e:
                    print("refused", e.key, "rule" in str(e))
        """, prefix / site_rel, tmp_path)
    finally:
        os.rename(rule.with_suffix(".away"), rule)
    assert r.returncode == 0, r.stderr
    lines = r.stdout.splitlines()
    assert len(lines) == 2 and all(l.startswith("refused") and l.endswith("True") for l in lines), r.stdout
