"""Results as data: `floatsim.load(dir)` reads a run, a reproduce directory or a sweep."""

import csv
import json
import os

import numpy as np

from ._floatsim import RunError, _toml_to_json


def _read_toml(path):
    with open(path, encoding="utf-8") as f:
        return json.loads(_toml_to_json(f.read()))


def _read_json(path):
    with open(path, encoding="utf-8") as f:
        return json.load(f)


def _read_table(path):
    """A CSV as a pandas DataFrame when pandas is installed, else a dict of numpy arrays
    (numbers as float64, anything else as str)."""
    try:
        import pandas
    except ImportError:
        pandas = None
    if pandas is not None:
        return pandas.read_csv(path)
    with open(path, newline="", encoding="utf-8") as f:
        rows = list(csv.reader(f))
    header, body = rows[0], rows[1:]
    out = {}
    for k, name in enumerate(header):
        col = [r[k] if k < len(r) else "" for r in body]
        try:
            out[name] = np.array([float(x) if x != "" else np.nan for x in col])
        except ValueError:
            out[name] = np.array(col, dtype=str)
    return out


class Result:
    """One run directory: `.summary` (dict), `.config` (dict), `.timeseries` (DataFrame or dict
    of arrays), `.timing`, `.path`."""

    def __init__(self, path):
        self.path = str(path)
        self.summary = _read_json(os.path.join(self.path, "summary.json"))
        self.config = _read_toml(os.path.join(self.path, "config.toml"))
        self._timeseries = None

    @property
    def timeseries(self):
        if self._timeseries is None:
            self._timeseries = _read_table(os.path.join(self.path, "timeseries.csv"))
        return self._timeseries

    @property
    def timing(self):
        return _read_json(os.path.join(self.path, "timing.json"))

    @property
    def report(self):
        return os.path.join(self.path, "report.html")

    def __repr__(self):
        return f"floatsim.Result({self.path!r}: {self.summary.get('stack')})"


class Reproduction:
    """A `floatsim reproduce` directory: `.summary` (the combined summary.json), `.runs` (a
    Result per stack name), `.table` (one row per stack: its summary's numbers)."""

    def __init__(self, path):
        self.path = str(path)
        self.summary = _read_json(os.path.join(self.path, "summary.json"))
        self.runs = {}
        for name in sorted(os.listdir(self.path)):
            d = os.path.join(self.path, name)
            if os.path.isfile(os.path.join(d, "summary.json")):
                self.runs[name] = Result(d)
        self.config = next(iter(self.runs.values())).config if self.runs else {}

    @property
    def table(self):
        rows = []
        for name, r in self.runs.items():
            row = {"name": name}
            row.update({k: v for k, v in r.summary.items() if isinstance(v, (int, float, str, bool)) or v is None})
            rows.append(row)
        try:
            import pandas

            return pandas.DataFrame(rows)
        except ImportError:
            keys = sorted({k for r in rows for k in r})
            return {k: np.array([r.get(k) for r in rows], dtype=object) for k in keys}

    @property
    def timeseries(self):
        return {name: r.timeseries for name, r in self.runs.items()}

    def __repr__(self):
        return f"floatsim.Reproduction({self.path!r}: {', '.join(self.runs)})"


class SweepResult:
    """A sweep directory (merged): `.table` (sweep.csv), `.summary` (sweep.json), `.config` (the
    spec), `.runs` (a Result per done run, by index)."""

    def __init__(self, path):
        self.path = str(path)
        if not os.path.isfile(os.path.join(self.path, "sweep.csv")):
            raise RunError(f"{self.path}: no sweep.csv (run `floatsim sweep merge {self.path}` first)")
        self.summary = _read_json(os.path.join(self.path, "sweep.json"))
        spec = os.path.join(self.path, "spec.toml")
        self.config = _read_toml(spec) if os.path.isfile(spec) else {}
        self.table = _read_table(os.path.join(self.path, "sweep.csv"))

    @property
    def runs(self):
        out = {}
        runs = os.path.join(self.path, "runs")
        for name in sorted(os.listdir(runs)) if os.path.isdir(runs) else []:
            d = os.path.join(runs, name)
            if os.path.isfile(os.path.join(d, "summary.json")):
                out[name] = Result(d)
        return out

    @property
    def timeseries(self):
        return {name: r.timeseries for name, r in self.runs.items()}

    def __repr__(self):
        return f"floatsim.SweepResult({self.path!r})"


def load(path):
    """Reads a run directory, a `reproduce` directory or a sweep directory back."""
    path = os.fspath(path)
    if not os.path.isdir(path):
        raise RunError(f"'{path}' is not a directory (a run, reproduce or sweep directory)")
    if os.path.isfile(os.path.join(path, "plan.json")):
        return SweepResult(path)
    if os.path.isfile(os.path.join(path, "config.toml")) and os.path.isfile(os.path.join(path, "summary.json")):
        return Result(path)
    if os.path.isfile(os.path.join(path, "summary.json")):
        return Reproduction(path)
    raise RunError(f"'{path}' holds no floatsim results (no summary.json, no plan.json)")
