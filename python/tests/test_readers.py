"""Readers: the project's files as numpy arrays, checked against the files' own JSON/CSV."""

import csv
import json

import numpy as np
import pytest

import pebble_contact as pc

R = pc.readers


def test_aggregate_arrays_equal_the_file(pebble):
    raw = json.loads(pebble.read_text())
    a = R.read_aggregate(pebble)
    n, m = len(raw["positions_cm"]), len(raw["contacts"])
    assert n > 10 and m > 0
    assert a["positions_cm"].shape == (n, 3) and a["contacts"].shape == (m, 2)
    # The file stores shortest round-trip floats: the arrays hold the same bits.
    assert np.array_equal(a["positions_cm"], np.array(raw["positions_cm"]))
    assert np.array_equal(a["contacts"], np.array([[c["i"], c["j"]] for c in raw["contacts"]]))
    assert np.array_equal(a["n_i"], np.array([c["n_i"] for c in raw["contacts"]]))
    assert np.all(a["contacts"][:, 0] < a["contacts"][:, 1])
    assert np.all(a["radii_cm"] == raw["material"]["r0_cm"])
    assert a["material"] == raw["material"] and a["box_side_cm"] is None


def test_collision_run(collision_run):
    run = R.read_collision(collision_run)
    assert run["summary"] == json.loads((collision_run / "summary.json").read_text())
    with open(collision_run / "contact_points.csv") as f:
        rows = list(csv.DictReader(f))
    cp = run["contact_points"]
    assert list(cp) == ["i", "j", "x_cm", "y_cm", "z_cm"] and cp.rows == len(rows)
    assert [float(r["x_cm"]) for r in rows] == list(cp["x_cm"])
    conn = run["connections"]
    with open(collision_run / "connections.csv") as f:
        assert conn.rows == sum(1 for _ in f) - 1 > 0


def test_sweep_points_table(sweep_dir):
    t = R.read_sweep(sweep_dir)
    with open(sweep_dir / "results" / "points.csv") as f:
        rows = list(csv.DictReader(f))
    assert t.rows == len(rows) > 0
    assert list(t["v0_cm_s"]) == [float(r["v0_cm_s"]) for r in rows]
    assert t["material"] == [r["material"] for r in rows]
    assert t.path.endswith("points.csv")
    assert t.fits is None or isinstance(t.fits, (dict, list))


def test_to_pandas_or_a_clear_import_error(sweep_dir):
    t = R.read_sweep(sweep_dir)
    try:
        import pandas  # noqa: F401
    except ImportError:
        with pytest.raises(ImportError, match="pandas"):
            t.to_pandas()
    else:
        df = t.to_pandas()
        assert list(df.columns) == list(t) and len(df) == t.rows


def test_missing_and_malformed_files(tmp_path):
    with pytest.raises(FileNotFoundError, match="nothing.json"):
        R.read_aggregate(tmp_path / "nothing.json")
    bad = tmp_path / "bad.json"
    bad.write_text('{"format_version": 1, "positions_cm": [[0, 0')
    with pytest.raises(ValueError, match="bad.json"):
        R.read_aggregate(bad)
    with pytest.raises(FileNotFoundError, match="summary.json"):
        R.read_collision(tmp_path)
    with pytest.raises(FileNotFoundError, match="no points table"):
        R.read_sweep(tmp_path)
    ragged = tmp_path / "r.csv"
    ragged.write_text("a,b\n1,2\n3\n")
    with pytest.raises(ValueError, match="line 3"):
        R.read_table(ragged)
