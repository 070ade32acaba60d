"""The module's own pieces, without a run: CSV columns, error lines, overrides."""

import math

import numpy as np
import pytest

import arcmas
from arcmas import _overrides
from arcmas._records import columns_of, records_of


def test_csv_columns_numbers_and_text():
    cols = columns_of(b't,"a,b",name,empty\n0,1.5,x,\n2,,"y ""q""",\n')
    names = [n for n, _ in cols]
    assert names == ["t", "a,b", "name", "empty"]
    t, ab, name, empty = (v for _, v in cols)
    assert isinstance(t, np.ndarray) and t.tolist() == [0.0, 2.0]
    assert ab[0] == 1.5 and math.isnan(ab[1])
    assert name == ["x", 'y "q"'] and empty == ["", ""]
    assert records_of(cols)[0] == {"t": 0.0, "a,b": 1.5, "name": "x", "empty": ""}


def test_csv_numbers_round_trip_exactly():
    values = [0.1, 1 / 3, 2.5e-308, 1.7976931348623157e308, -0.0]
    text = "x\n" + "".join(repr(v) + "\n" for v in values)
    (_, col), = columns_of(text)
    assert [v.hex() for v in col.tolist()] == [v.hex() for v in values]


def test_config_error_parts():
    e = arcmas.ConfigError("dir/a.yaml:12:5: agents[3].plugin: unknown 'pii'; expected one of pi, rule, llm")
    assert (e.file, e.line, e.column, e.key) == ("dir/a.yaml", 12, 5, "agents[3].plugin")
    e = arcmas.ConfigError("--set duration=-5: duration: -5 must be greater than 0")
    assert (e.file, e.line, e.column, e.key) == ("--set duration=-5", None, None, "duration")
    e = arcmas.ConfigError("something without a place")
    assert (e.file, e.line, e.column, e.key) == (None, None, None, None)
    assert issubclass(arcmas.Interrupted, KeyboardInterrupt) and issubclass(arcmas.Interrupted, arcmas.RunError)


def test_overrides_are_the_cli_assignments():
    assert _overrides({"duration": 600, "a.b": 0.1, "flag": True, "name": "x", "l": [1, 2], "n": None}, None) == [
        "duration=600", "a.b=0.1", "flag=true", "name=x", "l=[1, 2]", "n=null"]
    assert _overrides(None, "metrics") == ["outputs.level=metrics"]
    assert _overrides(None, {"compression": "zstd", "compression_level": 3}) == [
        "outputs.compression=zstd", "outputs.compression_level=3"]


def test_home_names_the_build_tree():
    h = arcmas.home()
    assert h["installed"] is False
    for k in ("executable", "plugin_dir", "schema_dir"):
        assert h[k].startswith("/"), h
