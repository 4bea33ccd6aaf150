"""floatsim in Python: runs as functions, results as data, and a step-level simulation with
your own controller in the loop (MuJoCo's ground truth against *your* commands).

    import floatsim
    r = floatsim.run(duration=2, images=False)          # the CLI's `floatsim run`
    r.summary["final_visual_error_px"], r.timeseries     # dict, pandas DataFrame
    sim = floatsim.Simulation(duration=2, images=False)
    obs = sim.reset()
    while not sim.done:
        obs = sim.step(my_controller(obs))             # joint velocities [rad/s]
    sim.finish(out="runs/mine")                          # the same run directory, report included

Every error is a ``floatsim.Error`` with the CLI's message.
"""

from ._floatsim import (  # noqa: F401
    CommandError,
    ConfigError,
    Error,
    InternalError,
    ModelError,
    RunError,
    Stack,
    ThreadError,
    Observation,
    Command,
    Model,
)
from . import _floatsim
from ._results import Result, Reproduction, SweepResult, load

__all__ = [
    "Error",
    "ConfigError",
    "CommandError",
    "RunError",
    "ModelError",
    "InternalError",
    "ThreadError",
    "run",
    "reproduce",
    "sweep",
    "load",
    "Simulation",
    "Stack",
    "Observation",
    "Command",
    "Model",
    "Result",
    "Reproduction",
    "SweepResult",
]

__version__ = _floatsim._version()


def run(config=None, *, out=None, **keys):
    """`floatsim run`: one run of the run-config keys (a dict and/or keyword arguments, as in a
    run's config.toml) into `out` (new or empty; default runs/<stack>-NNN). Returns its Result."""
    return load(_floatsim._run(config, out=_path(out), **keys))


def reproduce(config=None, *, out=None, threads=None, **keys):
    """`floatsim reproduce`: the paper's four stacks and two with SCA, one report. Returns a
    Reproduction (its `.runs` by stack name)."""
    return load(_floatsim._reproduce(config, out=_path(out), threads=threads, **keys))


def sweep(spec, *, out=None, jobs=None):
    """`floatsim sweep SPEC --jobs N`: `spec` is a spec file's path or the spec as a dict
    ({"base": {...}, "axes": {...}, "repeats": 2, ...}). Returns a SweepResult (`.table`)."""
    if isinstance(spec, dict):
        text = _toml(spec)
        path = _floatsim._sweep(spec_text=text, out=_path(out), jobs=jobs)
    else:
        path = _floatsim._sweep(spec_path=_path(spec), out=_path(out), jobs=jobs)
    return load(path)


class Simulation(_floatsim.Simulation):
    """A run stepped from Python: `Simulation(**run_config_keys)`, `obs = sim.reset()`,
    `obs = sim.step(qdot)` per control tick, `sim.finish(out=DIR)`. See help(floatsim)."""

    def finish(self, out=None):
        """Ends the run and writes its directory (report included); returns its Result."""
        return load(super().finish(_path(out)))


def _path(p):
    return None if p is None else str(p)


def _toml(d, prefix=()):
    """A sweep spec dict as TOML text (top-level keys first, then tables)."""
    import json

    def value(v):
        if hasattr(v, "tolist"):
            v = v.tolist()
        if isinstance(v, bool):
            return "true" if v else "false"
        if isinstance(v, (int, float)):
            return repr(float(v)) if isinstance(v, float) else str(v)
        if isinstance(v, str):
            return json.dumps(v)
        if isinstance(v, (list, tuple)):
            return "[" + ", ".join(value(x) for x in v) + "]"
        if isinstance(v, dict):
            return "{ " + ", ".join(f"{k} = {value(x)}" for k, x in v.items()) + " }"
        if hasattr(v, "__fspath__"):
            return json.dumps(str(v))
        raise ConfigError(f"invalid value in the sweep spec: a {type(v).__name__}")

    lines, tables = [], []
    for k, v in d.items():
        if v is None:
            continue
        if isinstance(v, dict) and not prefix:
            tables.append((k, v))
        else:
            lines.append(f"{k} = {value(v)}")
    for k, v in tables:
        lines.append(f"\n[{k}]")
        for kk, vv in v.items():
            if vv is not None:
                lines.append(f"{kk} = {value(vv)}")
    return "\n".join(lines) + "\n"
