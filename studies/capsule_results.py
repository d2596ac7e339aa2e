"""Readers for the files `capsule run` and `capsule sweep` write (docs/ARCHITECTURE.md,
"Run directory"), shared by the figure scripts fig3.py, fig4.py and fig5.py.

Everything is SI, as in the files: m, s, Pa, N/m.

- ``timeseries.csv``: ``step,t_s,dt_s,inlet_pressure_pa,area_m2,perimeter_m,front_x_m,
  rear_x_m,max_tension_pa,coupling_iterations,residual,step_wall_s``;
- ``membrane/membrane_NNNNNN.csv``: ``x_m,y_m,fx_n_per_m,fy_n_per_m,tension_pa`` (the
  simulated half membrane, both ends on the symmetry plane y = 0);
- ``summary.json``: ``peak_pressure_pa``, ``peak_time_s``, ``single_phase_pressure_pa``,
  ``blocking_factor``, ... and ``settings`` (the resolved case, with ``channel``);
- ``fields/*.vtu``: ASCII VTU with point data ``u`` (3 components) and ``p``;
- a sweep directory: ``sweep.csv`` (``run_id``, the swept dotted keys, the summary fields)
  and ``runs/<run_id>/`` (one run directory each).
"""

import csv
import json
import math
import re
import sys
import tomllib
import xml.etree.ElementTree as ET
from pathlib import Path

import numpy as np


class ResultsError(Exception):
    """A results file that is missing or cannot be read; the message names it."""


# --- the channel (Eq. 1) -------------------------------------------------------------------

class Channel:
    """The wall of a run's channel. Without ``profile`` (or with one cosine throat) Eq. 1 of
    the paper, ``H(x) = Hs/2 [(1+β) + (1−β) cos(2πx/L)]``, β = H0/Hs; with the ``profile`` of
    a resolved case (``{"kind": "cosine", "throats": N}`` or a table with its Hermite slopes,
    docs/CASE_FORMAT.md "The resolved case as JSON") the wall the solvers used, evaluated by
    ``fenicsx_fluid.case.Channel`` (numpy only)."""

    def __init__(self, hs, h0, length, profile=None):
        if not (hs > 0 and 0 < h0 <= hs and length > 0):
            raise ResultsError(f"channel hs={hs}, h0={h0}, length={length}: expected "
                               "hs > 0, 0 < h0 <= hs, length > 0")
        self.hs, self.h0, self.length = float(hs), float(h0), float(length)
        self.wall = None
        self.throats = 1
        if profile is not None and profile != {"kind": "cosine", "throats": 1}:
            sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "fenicsx-fluid"))
            from fenicsx_fluid.case import CaseError, Channel as Wall, _profile
            try:
                # Only the wall's height is used: the simulated domain does not matter here.
                self.wall = Wall(self.hs, self.h0, self.length,
                                 _profile(profile, "settings", "channel.profile."), "half")
            except CaseError as e:
                raise ResultsError(str(e)) from None
            self.throats = self.wall.profile.throats if profile["kind"] == "cosine" else 1

    @property
    def period(self):
        """One pore: ``L/throats`` for the cosine, ``L`` for a table."""
        return self.length / self.throats

    def half_height(self, x):
        if self.wall is not None:
            return self.wall.height(x)
        beta = self.h0 / self.hs
        x = np.asarray(x, dtype=float)
        return 0.5 * self.hs * ((1 + beta) + (1 - beta) * np.cos(2 * math.pi * x / self.length))


def _channel_from_table(table, source):
    try:
        return Channel(table["hs"], table["h0"], table["length"], table.get("profile"))
    except KeyError as e:
        raise ResultsError(f"{source}: the channel has no key {e}") from None


def channel_of_run(run_dir):
    """The channel of a run: the ``settings.channel`` of its summary, else the ``[channel]``
    of its ``case.toml`` copy (a sweep run), else the paper's channel if the case has no
    ``[channel]`` table (its documented default)."""
    run_dir = Path(run_dir)
    summary_path = run_dir / "summary.json"
    if summary_path.is_file():
        settings = read_summary(run_dir).get("settings") or {}
        if isinstance(settings, dict) and isinstance(settings.get("channel"), dict):
            return _channel_from_table(settings["channel"], summary_path)
    case_path = run_dir / "case.toml"
    if case_path.is_file():
        with open(case_path, "rb") as f:
            case = tomllib.load(f)
        if "channel" in case:
            return _channel_from_table(case["channel"], case_path)
        return Channel(0.5e-3, 0.215e-3, 4.5e-3)
    raise ResultsError(f"{run_dir}: neither summary.json with settings.channel nor case.toml: "
                       "cannot tell the channel (pass --channel HS,H0,L)")


# --- a run directory -----------------------------------------------------------------------

def read_summary(run_dir):
    path = Path(run_dir) / "summary.json"
    try:
        with open(path) as f:
            summary = json.load(f)
    except FileNotFoundError:
        raise ResultsError(f"{path}: no such file") from None
    except json.JSONDecodeError as e:
        raise ResultsError(f"{path}: not valid JSON: {e}") from None
    if not isinstance(summary, dict):
        raise ResultsError(f"{path}: expected a JSON object")
    return summary


def read_csv_columns(path, required=()):
    """A CSV file with a header as ``{column: numpy array of float}``."""
    path = Path(path)
    try:
        with open(path, newline="") as f:
            rows = list(csv.reader(f))
    except FileNotFoundError:
        raise ResultsError(f"{path}: no such file") from None
    if not rows:
        raise ResultsError(f"{path}: empty file, expected a header line")
    header, body = rows[0], [r for r in rows[1:] if r]
    missing = [c for c in required if c not in header]
    if missing:
        raise ResultsError(f"{path}: missing column(s) {', '.join(missing)}; has {', '.join(header)}")
    columns = {}
    for j, name in enumerate(header):
        try:
            columns[name] = np.array([float(r[j]) if r[j] != "" else math.nan for r in body])
        except (ValueError, IndexError) as e:
            raise ResultsError(f"{path}: column {name}: {e}") from None
    return columns


TIMESERIES_COLUMNS = ("step", "t_s", "dt_s", "inlet_pressure_pa", "area_m2", "perimeter_m",
                      "front_x_m", "rear_x_m", "max_tension_pa", "coupling_iterations",
                      "residual", "step_wall_s")


def read_timeseries(run_dir):
    return read_csv_columns(Path(run_dir) / "timeseries.csv",
                            required=("step", "t_s", "inlet_pressure_pa"))


MEMBRANE_COLUMNS = ("x_m", "y_m", "fx_n_per_m", "fy_n_per_m", "tension_pa")


def membrane_snapshots(run_dir):
    """``[(step, path)]`` of ``membrane/membrane_NNNNNN.csv``, sorted by step."""
    found = []
    for path in (Path(run_dir) / "membrane").glob("membrane_*.csv"):
        m = re.fullmatch(r"membrane_(\d+)\.csv", path.name)
        if m:
            found.append((int(m.group(1)), path))
    return sorted(found)


def read_membrane(path):
    return read_csv_columns(path, required=("x_m", "y_m"))


def time_of_step(timeseries, step):
    """The time of a step: from ``timeseries.csv``; step 0 is t = 0."""
    if step == 0:
        return 0.0
    hits = np.nonzero(timeseries["step"] == step)[0]
    if len(hits) == 0:
        raise ResultsError(f"step {step} is not in timeseries.csv")
    return float(timeseries["t_s"][hits[-1]])


def crossing_time(t, x, level):
    """The first time ``x(t)`` reaches ``level`` (linear interpolation), or None."""
    t, x = np.asarray(t, float), np.asarray(x, float)
    above = np.nonzero(x >= level)[0]
    if len(above) == 0:
        return None
    k = above[0]
    if k == 0:
        return float(t[0])
    return float(t[k - 1] + (level - x[k - 1]) * (t[k] - t[k - 1]) / (x[k] - x[k - 1]))


def peak_after(t, p, t_from):
    """``(max p, its time)`` over ``t ≥ t_from``."""
    t, p = np.asarray(t, float), np.asarray(p, float)
    keep = t >= t_from
    if not keep.any():
        raise ResultsError(f"no sample at t >= {t_from} s")
    k = np.argmax(np.where(keep, p, -np.inf))
    return float(p[k]), float(t[k])


# --- fields (ASCII VTU) --------------------------------------------------------------------

def read_vtu(path):
    """An ASCII VTU as ``{"points": (n, 3), "cells": [node lists], "point_data": {name:
    array}, "time": FieldData TimeValue or None}``."""
    try:
        root = ET.parse(path).getroot()
    except (ET.ParseError, FileNotFoundError) as e:
        raise ResultsError(f"{path}: cannot read the VTU: {e}") from None
    piece = root.find("./UnstructuredGrid/Piece")
    if piece is None:
        raise ResultsError(f"{path}: no UnstructuredGrid/Piece")

    def array(node, what):
        if node is None:
            raise ResultsError(f"{path}: no {what}")
        if node.get("format", "ascii") != "ascii":
            raise ResultsError(f"{path}: {what} is {node.get('format')}, only ascii is read")
        values = np.array(node.text.split(), dtype=float)
        ncomp = int(node.get("NumberOfComponents", "1"))
        return values.reshape(-1, ncomp) if ncomp > 1 else values

    points = array(piece.find("./Points/DataArray"), "Points")
    cells_node = piece.find("./Cells")
    conn = offsets = None
    for da in cells_node.findall("DataArray") if cells_node is not None else []:
        if da.get("Name") == "connectivity":
            conn = array(da, "connectivity").astype(int)
        elif da.get("Name") == "offsets":
            offsets = array(da, "offsets").astype(int)
    cells = []
    if conn is not None and offsets is not None:
        start = 0
        for end in offsets:
            cells.append(list(conn[start:end]))
            start = end
    point_data = {}
    pd = piece.find("./PointData")
    for da in pd.findall("DataArray") if pd is not None else []:
        point_data[da.get("Name")] = array(da, da.get("Name"))
    time = root.find("./UnstructuredGrid/FieldData/DataArray[@Name='TimeValue']")
    return {"points": points, "cells": cells, "point_data": point_data,
            "time": float(array(time, "TimeValue").ravel()[0]) if time is not None else None}


def vtu_time(path):
    """The ``TimeValue`` of a VTU file, or None."""
    return read_vtu(path)["time"]


def field_files(run_dir):
    """``[(step, path)]`` of the VTU files in ``fields/`` (step: the last number in the name)."""
    found = []
    for path in (Path(run_dir) / "fields").glob("*.vtu"):
        numbers = re.findall(r"\d+", path.stem)
        if numbers:
            found.append((int(numbers[-1]), path))
    return sorted(found)


# --- a sweep directory ---------------------------------------------------------------------

def read_sweep_table(sweep_dir):
    """``sweep.csv`` as a list of dicts (strings as written; empty cells as '')."""
    path = Path(sweep_dir) / "sweep.csv"
    try:
        with open(path, newline="") as f:
            rows = list(csv.DictReader(f))
    except FileNotFoundError:
        raise ResultsError(f"{path}: no such file (run `capsule sweep` first)") from None
    if rows and "run_id" not in rows[0]:
        raise ResultsError(f"{path}: no run_id column")
    return rows


def column_ending(rows, suffix, path="sweep.csv"):
    """The column whose (dotted) name ends with ``suffix`` (``capillary_number``)."""
    if not rows:
        raise ResultsError(f"{path}: no runs")
    names = [c for c in rows[0] if c == suffix or c.endswith("." + suffix)]
    if len(names) != 1:
        raise ResultsError(f"{path}: expected one column ending in {suffix!r}, found {names}")
    return names[0]


def number(cell):
    """A CSV cell as float (empty: nan)."""
    return float(cell) if cell not in ("", None) else math.nan


def monotone(values):
    """+1 strictly increasing, -1 strictly decreasing, 0 neither (nan values ignored)."""
    v = [x for x in values if not math.isnan(x)]
    if len(v) < 2:
        return 0
    d = np.diff(v)
    if (d > 0).all():
        return 1
    if (d < 0).all():
        return -1
    return 0
