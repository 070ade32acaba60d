#!/usr/bin/env python3
"""Writes the generated reference pages of the documentation site.

    gen_reference.py ARCMAS_CLI [--out DIR] [--check]

From the CLI it writes cli.md (every command's --help) and plugins.md
(`arcmas describe` of every shipped plugin) and metric-kinds.md (`arcmas
describe --metric-kinds`); into schemas/scenario.schema.json (and so
run.schema.json, tools/make_run_schema.py) the enum of metric kinds, from
the same registry; from schemas/ it writes
scenario.md, architecture.md and campaign.md (every key: path, type,
default, allowed values and description). DIR defaults to docs/reference.
With --check it writes into DIR (a scratch folder) and compares each page
with the committed one in docs/reference, naming every page that differs.
With --check-commands it checks instead that every `arcmas COMMAND
--option` in the code of README.md and the guides is a command and an
option that `--help` lists.
Python 3 standard library only.
"""
import argparse
import json
import os
import re
import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]
REFERENCE = ROOT / "docs" / "reference"
REGENERATE = "python3 tools/docs/gen_reference.py build/release/bin/arcmas"
KIND_ORDER = ["plant", "operator", "orchestrator", "supervisor", "controller", "llm"]


def banner(source):
    return (f"<!-- Generated from {source} by tools/docs/gen_reference.py: do not edit.\n"
            f"     Regenerate with: {REGENERATE} -->\n")


# --------------------------------------------------------------------------
# The CLI


def cli_output(cli, args):
    """The CLI's stdout for args, run as `arcmas` (the help text names its
    program by argv[0], which must not be a path of this machine)."""
    env = {k: v for k, v in os.environ.items() if k not in ("ARCMAS_PLUGIN_PATH", "COLUMNS")}
    r = subprocess.run(["arcmas", *args], executable=cli, capture_output=True, text=True, env=env,
                       timeout=60)
    if r.returncode != 0:
        sys.exit(f"error: arcmas {' '.join(args)} exited {r.returncode}: {r.stderr.strip()}")
    return r.stdout


def commands(top_help):
    """The subcommand names listed under SUBCOMMANDS in `arcmas --help`."""
    names = subcommands(top_help)
    if not names:
        sys.exit("error: `arcmas --help` lists no subcommands")
    return names


def subcommands(help_text):
    """The names listed under SUBCOMMANDS in a help text (none for a
    command that has no subcommands of its own)."""
    names, inside = [], False
    for line in help_text.splitlines():
        if re.match(r"^(SUBCOMMANDS|Subcommands):\s*$", line):
            inside = True
            continue
        if inside:
            m = re.match(r"^  (\S+)", line)
            if m:
                names.append(m.group(1))
            elif line.strip() and not line.startswith(" "):
                inside = False
    return names


def command_paths(cli, top):
    """["run", ..., "design", "design simc", ...]: every command and, after
    it, each of its own subcommands, with the help text of each."""
    out = []
    for name in commands(top):
        text = cli_output(cli, [name, "--help"])
        out.append((name, text))
        for sub in subcommands(text):
            out.append((f"{name} {sub}", cli_output(cli, [name, sub, "--help"])))
    return out


def cli_page(cli):
    top = cli_output(cli, ["--help"])
    out = ["# Command-line reference", "", banner("`arcmas --help` and `arcmas COMMAND --help`").rstrip(), "",
           "What each command prints for `--help`. `-q` (warnings and errors only) and `-v`",
           "(debug messages too) apply to every command and may come before or after its",
           "name. Exit codes: 0 complete, 1 run-time failure, 2 bad input.", "",
           "## arcmas", "", "```text", top.rstrip("\n"), "```", ""]
    for name, text in command_paths(cli, top):
        out += [f"## arcmas {name}", "", "```text", text.rstrip("\n"), "```", ""]
    return "\n".join(out)


PLUGINS_PREAMBLE = """\
Each section below is what `arcmas describe NAME` prints for one plugin
shipped with arcmas, read from the JSON Schema the plugin embeds: its kind
and version, what it does, and one row per parameter. Nested keys are
written `a.b` (a key of an object), `a[]` (the elements of a list) and
`a.<key>` (the values of a map whose keys you choose). `(required)` marks
a key that must be given; the keys of a list of alternatives (such as a
selector chain's stages) are never marked, since each element holds only
one of them.

Units come from the schema keyword `x-unit`, the one place a unit is
stated. "CV unit" and "MV unit" mean the unit the plant's `describe()`
gives that signal or input; "%" is a percentage of the MV's range. A
`duration` is a number of seconds or a string with its own unit (`ms`,
`s`, `min`, `h`, `d`), such as `90 s` or `2 min`. A default is the value an
absent key takes; a key with no default and no `(required)` is optional,
and its description says what its absence means.

`arcmas plugins` lists the plugins an installation can find, shipped or
not, and `arcmas describe` works on any of them.
"""


def shipped_plugins():
    """Every plugins/<kind>/<folder>/CMakeLists.txt's arcmas_builtin_plugin()
    name, plants first, then by kind and name."""
    call = re.compile(r"arcmas_builtin_plugin\(\s*([A-Za-z0-9_]+)")
    found = []
    for k, kind in enumerate(KIND_ORDER):
        for cml in sorted((ROOT / "plugins" / kind).glob("*/CMakeLists.txt")):
            m = call.search(cml.read_text())
            if not m:
                sys.exit(f"error: {cml.relative_to(ROOT)} declares no arcmas_builtin_plugin()")
            found.append((k, m.group(1)))
    return [name for _, name in sorted(found)]


def plugins_page(cli, plugin_dir):
    names = shipped_plugins()
    args = ["describe"]
    for name in names:
        so = plugin_dir / f"{name}.so"
        if not so.exists():
            sys.exit(f"error: {so} is not built (build the plugin targets, or is it in ARCMAS_SKIP_PLUGINS?)")
        args.append(str(so))
    text = cli_output(cli, args)
    for name in names:
        if f"\n## {name}\n" not in "\n" + text:
            sys.exit(f"error: `arcmas describe` printed no section for the shipped plugin {name}")
    return "\n".join(["# Shipped plugins", "", banner("the plugins' own schemas (`arcmas describe`)").rstrip(), "",
                      PLUGINS_PREAMBLE, text])


# --------------------------------------------------------------------------
# The schemas


def cell(text):
    return str(text).replace("|", "\\|").replace("\n", " ")


def code(value):
    return "`" + (json.dumps(value) if not isinstance(value, str) else value) + "`"


class SchemaPage:
    """Flattens one JSON Schema into tables: one for the top level, one for
    each definition with keys of its own (such as a profile or a metric)."""

    INLINE_NAMES = {"duration": "duration", "positive_duration": "duration > 0"}

    def __init__(self, schema):
        self.schema = schema
        self.defs = schema.get("definitions", {})
        self.sections = []  # definition names, in the order first linked

    def ref_name(self, node):
        ref = node.get("$ref", "")
        return ref.rsplit("/", 1)[-1] if ref.startswith("#/definitions/") else None

    def is_section(self, name):
        return "properties" in self.defs.get(name, {})

    def resolve(self, node):
        """node with scalar-like $refs and allOf merged in; the definition's
        name (for the type column) comes back too."""
        node = dict(node)
        label = None
        name = self.ref_name(node)
        if name and not self.is_section(name):
            target, _ = self.resolve(self.defs[name])
            node.pop("$ref")
            label = self.INLINE_NAMES.get(name)
            merged = dict(target)
            merged.update(node)
            if "description" not in node and name in self.INLINE_NAMES:
                merged.pop("description", None)
            node = merged
        for part in node.pop("allOf", []):
            sub, sub_label = self.resolve(part)
            label = label or sub_label
            for k, v in sub.items():
                node.setdefault(k, v)
        if label:
            node["x-label"] = label
        return node, label

    def type_text(self, node):
        name = self.ref_name(node)
        if name and self.is_section(name):
            if name not in self.sections:
                self.sections.append(name)
            return f"[{name}](#{name})"
        if "x-label" in node:
            base = node["x-label"]
        elif "const" in node:
            base = "constant"
        elif "enum" in node and "type" not in node:
            base = "string" if all(isinstance(v, str) for v in node["enum"]) else "value"
        elif "type" in node:
            t = node["type"]
            base = " or ".join(t) if isinstance(t, list) else t
            if base == "array":
                items = node.get("items")
                if isinstance(items, dict):
                    inner = self.type_text(self.resolve(items)[0])
                    base = f"list of ({inner})" if " or " in inner else f"list of {inner}"
                elif isinstance(items, list):
                    base = "[" + ", ".join(self.type_text(self.resolve(i)[0]) for i in items) + "]"
        elif "anyOf" in node or "oneOf" in node:
            alts = [self.resolve(a)[0] for a in node.get("anyOf", node.get("oneOf"))]
            parts = []
            for a in alts:
                t = self.type_text(a)
                if "enum" in a and "type" not in a and "x-label" not in a:
                    t = "one of " + ", ".join(code(v) for v in a["enum"])
                if t not in parts:
                    parts.append(t)
            base = " or ".join(parts)
        else:
            base = "any"
        return base

    def allowed_text(self, node):
        out = []
        if "enum" in node and "x-label" not in node:
            out.append(", ".join(code(v) for v in node["enum"]))
        for key, sign in (("minimum", "≥"), ("exclusiveMinimum", ">"), ("maximum", "≤"), ("exclusiveMaximum", "<")):
            if key in node and not (key == "exclusiveMinimum" and node.get("x-label") == "duration > 0"):
                out.append(f"{sign} {node[key]}")
        if node.get("minLength") == 1 or node.get("minItems") == 1:
            out.append("not empty")
        for key, what, noun in (("minLength", "at least", "character"), ("minItems", "at least", "item"),
                                ("maxItems", "at most", "item"), ("minProperties", "at least", "key")):
            n = node.get(key)
            if n is not None and not (key in ("minLength", "minItems") and n == 1):
                out.append(f"{what} {n} {noun}{'' if n == 1 else 's'}")
        if "pattern" in node and node.get("x-label") not in ("duration", "duration > 0"):
            out.append(f"matches `{node['pattern']}`")
        if "patternProperties" in node:
            out.append("names match " + ", ".join(f"`{p}`" for p in node["patternProperties"]))
        for key in ("anyOf", "oneOf"):
            for alt in node.get(key, []):
                sub = self.resolve(alt)[0]
                if "enum" in sub and "type" in sub:
                    out.append(", ".join(code(v) for v in sub["enum"]))
        return "; ".join(out)

    def rows(self, node, path, required, out):
        """One row for the key at path, then the keys below it."""
        name = self.ref_name(node)
        section = bool(name) and self.is_section(name)  # documented in a section of its own
        resolved, _ = self.resolve(node)
        default = code(resolved["default"]) if "default" in resolved else ""
        desc = resolved.get("description", "")
        if required:
            desc = ("(required) " + desc).strip()
        out.append((path, self.type_text(node if section else resolved), default,
                    self.allowed_text(resolved), desc))
        if not section:
            self.children(resolved, path, out)

    def children(self, node, path, out):
        prefix = path + "." if path else ""
        req = set(node.get("required", []))
        for key, sub in node.get("properties", {}).items():
            self.rows(sub, prefix + key, key in req, out)
        extra = node.get("additionalProperties")
        if isinstance(extra, dict) and extra:
            self.rows(extra, prefix + "<name>", False, out)
        for sub in node.get("patternProperties", {}).values():
            self.rows(sub, prefix + "<name>", False, out)
        items = node.get("items")
        if isinstance(items, dict):
            items_node, _ = self.resolve(items)
            name = self.ref_name(items)
            if "properties" in items_node and not (name and self.is_section(name)):
                self.children(items_node, path + "[]", out)
            elif name and self.is_section(name):
                self.type_text(items)  # the section is listed
        for key in ("oneOf", "anyOf"):
            for alt in node.get(key, []):
                alt_node, _ = self.resolve(alt)
                if "properties" in alt_node:
                    self.children(alt_node, path, out)

    @staticmethod
    def table(rows):
        out = ["| key | type | default | allowed | description |", "| --- | --- | --- | --- | --- |"]
        for path, typ, default, allowed, desc in rows:
            out.append(f"| `{cell(path)}` | {cell(typ)} | {cell(default)} | {cell(allowed)} | {cell(desc)} |")
        return out

    def render(self, title, source, intro):
        top = []
        self.children(self.schema, "", top)
        out = [f"# {title}", "", banner(f"`{source}`").rstrip(), ""]
        if self.schema.get("description"):
            out += [self.schema["description"], ""]
        out += [intro, "", "## Top-level keys", ""] + self.table(top) + [""]
        done = 0
        while done < len(self.sections):
            name = self.sections[done]
            done += 1
            d = self.defs[name]
            rows = []
            self.children(d, "", rows)
            out += [f"## {name}", ""]
            if d.get("description"):
                out += [d["description"], ""]
            out += self.table(rows) + [""]
        return "\n".join(out)


SCHEMA_INTRO = ("Every key the schema accepts, with its path (`a.b` a key of an object, `a[]` the elements "
                "of a list, `a.<name>` the values of a map whose keys you choose), its type, its default, "
                "what values are allowed and the schema's description. A `duration` is seconds as a "
                "number, or a string with a unit (`ms`, `s`, `min`, `h`, `d`), such as `90 s`. A plugin's "
                "`params` are described on [Shipped plugins](plugins.md).")

SCHEMAS = [
    ("scenario.md", "scenario.schema.json", "Scenario keys"),
    ("architecture.md", "architecture.schema.json", "Architecture keys"),
    ("campaign.md", "campaign.schema.json", "Campaign keys"),
    ("design.md", "design.schema.json", "Design spec keys"),
]


# --------------------------------------------------------------------------
# The schemas' enum of metric kinds, written from the engine's registry


METRIC_ENUM = re.compile(r'(\n(\s*)"metric": \{\n(?:.*\n)*?\s*"kind": \{\n(\s*)"enum": \[\n)((?:.*\n)*?)(\s*\])')


def metric_kind_schemas(cli):
    """{file name: text} of scenario.schema.json with its enum of metric
    kinds set to the registry's names, and of run.schema.json made from it."""
    kinds = json.loads(cli_output(cli, ["describe", "--metric-kinds", "--json"]))
    names = [k["name"] for k in kinds]
    text = (ROOT / "schemas" / "scenario.schema.json").read_text()
    m = METRIC_ENUM.search(text)
    if not m:
        sys.exit("error: schemas/scenario.schema.json: no definitions.metric.properties.kind.enum to write")
    indent = m.group(3) + "  "
    items = ",\n".join(f"{indent}{json.dumps(n)}" for n in names) + "\n"
    scenario = text[:m.start(4)] + items + text[m.end(4):]
    sys.path.insert(0, str(ROOT / "tools"))
    import make_run_schema
    run = make_run_schema.build(scenario_text=scenario)
    return {"scenario.schema.json": scenario, "run.schema.json": run}


def schema_pages():
    pages = {}
    for page, source, title in SCHEMAS:
        schema = json.loads((ROOT / "schemas" / source).read_text())
        pages[page] = SchemaPage(schema).render(title, f"schemas/{source}", SCHEMA_INTRO)
    return pages


# --------------------------------------------------------------------------
# The commands the pages document


def help_flags(cli):
    """{command: set of its options}, '' for the options of every command."""
    top = cli_output(cli, ["--help"])
    flag = re.compile(r"(?<![\w-])(--?[A-Za-z][\w-]*)")
    out = {"": set(flag.findall(top))}
    for name, text in command_paths(cli, top):
        out[name] = set(flag.findall(text))
    return out


def code_texts(text):
    """The fenced blocks (continued lines joined) and the inline code spans
    of a Markdown page, each with its line number."""
    lines = text.split("\n")
    out, i = [], 0
    while i < len(lines):
        if re.match(r"^\s*```", lines[i]):
            j = i + 1
            while j < len(lines) and not re.match(r"^\s*```", lines[j]):
                j += 1
            block = "\n".join(lines[i + 1:j]).replace("\\\n", " ")
            out += [(i + 2 + k, line) for k, line in enumerate(block.split("\n"))]
            i = j + 1
            continue
        out += [(i + 1, span) for span in re.findall(r"`([^`]+)`", lines[i])]
        i += 1
    return out


def check_commands(cli, pages):
    """Every `arcmas COMMAND --option` in a page's code names a command and
    options that `--help` lists."""
    flags = help_flags(cli)
    call = re.compile(r"(?:^|[\s;|&(])arcmas((?:\s+-[qv])*)\s+([a-z][a-z-]*)(.*)")
    problems, calls = [], 0
    for page in pages:
        for line, code_text in code_texts(page.read_text(encoding="utf-8")):
            for part in re.split(r"&&|\|\||;|\|(?!\s*arcmas)", code_text):
                m = call.search(part)
                if not m:
                    continue
                calls += 1
                name, rest = m.group(2), m.group(3)
                sub = re.match(r"\s+([a-z][a-z-]*)(.*)", rest)
                if sub and f"{name} {sub.group(1)}" in flags:
                    name, rest = f"{name} {sub.group(1)}", sub.group(2)
                where = f"{page.relative_to(ROOT)}:{line}"
                if name not in flags:
                    problems.append(f"{where}: `arcmas {name}`: no such command")
                    continue
                for opt in re.findall(r"(?:^|\s)(--?[A-Za-z][\w-]*)", rest):
                    if opt not in flags[name] and opt not in flags[""]:
                        problems.append(f"{where}: `arcmas {name}` has no option {opt}")
    return problems, calls


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("cli", help="the arcmas executable")
    ap.add_argument("--out", help="where to write the pages (default docs/reference)")
    ap.add_argument("--plugin-dir", help="the folder of the built plugins (default: the build tree's, beside the CLI)")
    ap.add_argument("--check", action="store_true",
                    help="write into --out and fail when a page differs from the committed one")
    ap.add_argument("--check-commands", action="store_true",
                    help="only check that every arcmas command and option in README.md and docs/ exists")
    a = ap.parse_args()
    cli = str(Path(a.cli).resolve())
    plugin_dir = Path(a.plugin_dir) if a.plugin_dir else Path(cli).parent.parent / "plugins"
    if a.check_commands:
        pages = [ROOT / "README.md"] + sorted(p for p in (ROOT / "docs").rglob("*.md")
                                              if REFERENCE not in p.parents)
        problems, calls = check_commands(cli, pages)
        for p in problems:
            print(p)
        if problems:
            print(f"error: {len(problems)} documented commands or options that `arcmas --help` does not list")
            return 1
        print(f"the {calls} arcmas commands in the code of {len(pages)} pages name commands and options that exist")
        return 0
    out = Path(a.out) if a.out else REFERENCE
    if a.check and out.resolve() == REFERENCE.resolve():
        sys.exit("error: --check needs an --out folder other than docs/reference")
    schemas = metric_kind_schemas(cli)
    stale_schemas = [name for name, text in schemas.items() if (ROOT / "schemas" / name).read_text() != text]
    if not a.check:
        for name in stale_schemas:
            (ROOT / "schemas" / name).write_text(schemas[name])
            print(f"wrote schemas/{name} (the metric kinds of the registry)")
    pages = {"cli.md": cli_page(cli), "plugins.md": plugins_page(cli, plugin_dir),
             "metric-kinds.md": cli_output(cli, ["describe", "--metric-kinds"])}
    pages.update(schema_pages())
    out.mkdir(parents=True, exist_ok=True)
    for name, text in pages.items():
        (out / name).write_text(text.rstrip("\n") + "\n")
    if not a.check:
        print(f"wrote {len(pages)} pages into {out}")
        return 0
    for name in stale_schemas:
        print(f"schemas/{name} does not list the registry's metric kinds; regenerate with: {REGENERATE}")
    stale = []
    for name in pages:
        committed = REFERENCE / name
        if not committed.exists() or committed.read_text() != (out / name).read_text():
            stale.append(name)
    for name in stale:
        print(f"docs/reference/{name} is out of date (compare it with {out / name}); regenerate with: {REGENERATE}")
    if stale or stale_schemas:
        return 1
    print(f"{len(pages)} generated pages match docs/reference, and the schemas list the registry's metric kinds")
    return 0


if __name__ == "__main__":
    sys.exit(main())
