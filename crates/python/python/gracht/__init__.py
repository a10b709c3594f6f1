"""gracht from Python: interaction-aware MPPI for autonomous boats in canals.

- ``Map(source)``: a shipped map (``"prinsengracht"``, ``"PG"``, …), a gracht TOML or a ROS
  ``map_server`` YAML file.
- ``Autopilot(map, method="ia-mppi-lbm", ...)``: observation in, command out — ``set_goal``,
  then ``step(time_s, own, neighbours, ids)`` every control step (the GIL is released while it
  plans).
- ``Predictor("lbm" | "cvm")``: histories in, forecasts out, batched.
- ``run(map, method, vessels, regions, seed, ...)``: one episode as ``gracht run`` sails it; its
  ``summary.json`` as a dict and its trajectory. ``suite(name, out, ...)``: a suite as ``gracht
  suite`` runs it, its ``runs.csv`` rows as dicts. ``sweep(parameter, values, ...)``: ``run`` per
  value.
- ``Simulation``: the canal simulator stepped from Python; ``gracht.env.CanalEnv`` (PettingZoo
  ``ParallelEnv``) and ``gracht.env.SingleVesselEnv`` (Gymnasium) are built on it.

States are six numbers ``x, y, heading, vx, vy, yaw_rate`` (m, rad, m/s, rad/s; the map frame,
heading counter-clockwise from east), thrusts four (port surge, starboard surge, bow sway,
stern sway; N). Errors are ``GrachtError`` with the command line's messages.
"""

import csv as _csv
import json as _json
import pathlib as _pathlib

from gracht._gracht import (  # noqa: F401
    Autopilot,
    GrachtError,
    Map,
    Predictor,
    Simulation,
    shipped_maps,
    vessel_step,
)
from gracht._gracht import run as _run
from gracht._gracht import suite as _suite

#: Rows of ``RunResult.trajectory``.
TRAJECTORY_COLUMNS = ("t", "id", "x", "y", "heading", "vx", "vy", "yaw_rate")


class RunResult:
    """One episode: ``summary`` (``summary.json`` as a dict) and ``trajectory`` (an ``(n, 8)``
    array of ``TRAJECTORY_COLUMNS``, the numbers of ``trajectory.csv``)."""

    def __init__(self, summary, trajectory):
        self.summary = summary
        self.trajectory = trajectory

    @property
    def outcome(self):
        """``success``, ``collision`` or ``deadlock``."""
        return self.summary["outcome"]["outcome"]

    def __repr__(self):
        return f"RunResult({self.summary.get('caption', '')!r})"


def run(
    map,
    method="centralized",
    vessels=4,
    regions="high",
    seed=1,
    scenario=None,
    n_samples=None,
    n_steps=None,
    model=None,
):
    """Sails one episode as ``gracht run --map MAP --method METHOD --vessels N --regions R
    --seed S`` does (or ``--scenario FILE``) and returns a :class:`RunResult`."""
    summary, trajectory = _run(
        str(map),
        method=method,
        vessels=vessels,
        regions=regions,
        seed=seed,
        scenario=None if scenario is None else str(scenario),
        n_samples=n_samples,
        n_steps=n_steps,
        model=None if model is None else str(model),
    )
    return RunResult(_json.loads(summary), trajectory)


def suite(
    name,
    out,
    methods=None,
    experiments=None,
    maps=None,
    seed=1,
    n_samples=None,
    n_steps=None,
    threads=0,
    model=None,
):
    """Runs the suite ``name`` (``high``, ``low``, ``decoupled`` or ``mixed``) into the folder
    ``out`` as ``gracht suite NAME --out OUT`` does (an interrupted suite resumes there) and
    returns the rows of its ``runs.csv`` as a list of dicts (numbers as numbers)."""
    folder = _suite(
        name,
        str(out),
        methods=None if methods is None else list(methods),
        experiments=experiments,
        maps=None if maps is None else list(maps),
        seed=seed,
        n_samples=n_samples,
        n_steps=n_steps,
        threads=threads,
        model=None if model is None else str(model),
    )
    with open(_pathlib.Path(folder) / "runs.csv", newline="") as f:
        return [{k: _number(v) for k, v in row.items()} for row in _csv.DictReader(f)]


def _number(v):
    for kind in (int, float):
        try:
            return kind(v)
        except ValueError:
            pass
    return v


def sweep(parameter, values, **run_args):
    """``run`` once per value of ``parameter`` (a keyword of :func:`run`): a list of
    ``(value, RunResult)``."""
    return [(v, run(**{**run_args, parameter: v})) for v in values]


__all__ = [
    "Autopilot",
    "GrachtError",
    "Map",
    "Predictor",
    "RunResult",
    "Simulation",
    "TRAJECTORY_COLUMNS",
    "run",
    "shipped_maps",
    "suite",
    "sweep",
    "vessel_step",
]
