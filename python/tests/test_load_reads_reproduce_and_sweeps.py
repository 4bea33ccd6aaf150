"""floatsim.load reads a reproduce directory and a sweep (and a run), with pandas or without."""

import sys

import numpy as np
import pandas

import floatsim


def test_load_reads_a_reproduce_directory(tmp_path):
    r = floatsim.reproduce(duration=0.2, images=False, out=tmp_path / "rep", threads=2)
    assert isinstance(r, floatsim.Reproduction)
    again = floatsim.load(tmp_path / "rep")
    assert sorted(again.runs) == sorted(r.runs) and len(r.runs) == 6
    assert "S_VS-P-CMC" in r.runs
    one = r.runs["S_VS-P-CMC"]
    assert one.summary["stack"] == "(VS / P) << (CMC + JOINTS)"
    assert isinstance(one.timeseries, pandas.DataFrame)
    assert len(r.table) == 6


def test_load_reads_a_sweep(tmp_path):
    spec = {
        "base": {"duration": 0.2, "images": False},
        "axes": {"yaw_target": [0.6, 0.8]},
    }
    s = floatsim.sweep(spec, out=tmp_path / "sw", jobs=2)
    assert isinstance(s, floatsim.SweepResult)
    t = floatsim.load(tmp_path / "sw").table
    assert list(t["status"]) == ["done", "done"]
    assert sorted(t["yaw_target"]) == [0.6, 0.8]
    assert len(s.runs) == 2


def test_without_pandas_the_timeseries_is_a_dict_of_arrays(tmp_path, monkeypatch):
    floatsim.run(duration=0.2, images=False, out=tmp_path / "run")
    monkeypatch.setitem(sys.modules, "pandas", None)  # `import pandas` fails
    r = floatsim.load(tmp_path / "run")
    ts = r.timeseries
    assert isinstance(ts, dict)
    assert ts["time_s"].dtype == np.float64 and list(ts["time_s"]) == [0.0, 0.1, 0.2]
    assert ts["qp_status_level0"].dtype.kind == "U"
