"""The case as the fluid side gets it: typed, read-only records over the **resolved case** JSON
that the Rust side writes (``capsule check CASE --json``; the ``case`` field of the protocol's
``configure``; docs/CASE_FORMAT.md "The resolved case as JSON").

Rust (``capsule-case``) is the only owner of the case: the keys, the defaults, the checks, the
derived quantities (V̄ from Re, G_s, E, T0, ...) and the resolved inertia
(``derived.inertia``) are all computed there. This module validates nothing about the physics
and derives nothing; it only checks that the JSON has exactly the layout of
:data:`SCHEMA_VERSION` (every key present, no unknown key, each value of its type) and refuses
a JSON of another schema version with :class:`CaseError`.

:func:`from_json` reads the JSON text; :func:`resolve` gets it for a case file from the
``capsule`` binary (for the command-line tools and the tests); :func:`load` takes either.
"""

from __future__ import annotations

import json
import os
import re
import subprocess
from dataclasses import dataclass, fields
from pathlib import Path
from typing import Optional

#: The schema version of the resolved case JSON this module reads (Rust:
#: ``capsule_case::case::resolved::SCHEMA_VERSION``).
SCHEMA_VERSION = 6


class CaseError(ValueError):
    """A resolved case that cannot be used (another schema version, a missing or unknown key,
    a value of the wrong type), or a case file the ``capsule`` binary refused; the message
    names where, the key, the value and what was expected."""


@dataclass(frozen=True)
class Profile:
    """The shape of the wall (Rust: ``capsule_case::channel::Profile``): ``kind`` ``"cosine"``
    (Eq. 1 repeated ``throats`` times over the length) or ``"table"`` (the rows ``x``, ``h`` of
    ``file`` with the Hermite slopes ``slope`` that Rust computed, Fritsch–Carlson)."""

    kind: str
    throats: int = 1
    file: str = ""
    x: tuple = ()
    h: tuple = ()
    slope: tuple = ()


@dataclass(frozen=True)
class Channel:
    """The channel (m): ``hs`` = H(0), ``h0`` = min H, ``length`` L, the wall, and
    ``domain`` as written in the case (``auto``, ``half`` or ``full``; the solvers use
    ``derived.domain``)."""

    hs: float
    h0: float
    length: float
    profile: Profile
    domain: str

    @property
    def period(self):
        """One period of the cosine, ``L/throats`` (L for a table)."""
        return self.length / self.profile.throats if self.profile.kind == "cosine" else self.length

    def _interval(self, x):
        import numpy as np

        xs = np.asarray(self.profile.x)
        k = np.clip(np.searchsorted(xs, x, side="right"), 1, len(xs) - 1) - 1
        d = xs[k + 1] - xs[k]
        return k, d, (x - xs[k]) / d

    def height(self, x):
        """The wall ``H(x)`` (works on numpy arrays): Eq. 1, ``Hs/2 [(1+β) + (1−β)
        cos(2πx/ℓ)]`` with ``β = H0/Hs`` and ``ℓ`` the period, or the table's cubic Hermite
        (the same formula as Rust's ``WallTable::height``)."""
        import numpy as np

        x = np.asarray(x, dtype=float)
        if self.profile.kind == "cosine":
            b = self.h0 / self.hs
            return 0.5 * self.hs * ((1 + b) + (1 - b) * np.cos(2 * np.pi * x / self.period))
        h, m = np.asarray(self.profile.h), np.asarray(self.profile.slope)
        k, d, t = self._interval(x)
        t2, t3 = t * t, t * t * t
        return ((2 * t3 - 3 * t2 + 1) * h[k] + (t3 - 2 * t2 + t) * d * m[k]
                + (-2 * t3 + 3 * t2) * h[k + 1] + (t3 - t2) * d * m[k + 1])

    def slope(self, x):
        """``dH/dx`` of the wall (works on numpy arrays)."""
        import numpy as np

        x = np.asarray(x, dtype=float)
        if self.profile.kind == "cosine":
            k = 2 * np.pi / self.period
            return -0.5 * self.hs * (1 - self.h0 / self.hs) * k * np.sin(k * x)
        h, m = np.asarray(self.profile.h), np.asarray(self.profile.slope)
        k, d, t = self._interval(x)
        t2 = t * t
        return ((6 * t2 - 6 * t) * (h[k] - h[k + 1]) / d + (3 * t2 - 4 * t + 1) * m[k]
                + (3 * t2 - 2 * t) * m[k + 1])


@dataclass(frozen=True)
class Mesh:
    nx: int
    ny: int


@dataclass(frozen=True)
class Fluid:
    density: float
    viscosity: float
    discretisation: str
    viscous_form: str
    #: As written in the case (``auto`` included); the solvers use ``derived.inertia``.
    inertia: str
    time_scheme: str


@dataclass(frozen=True)
class Flow:
    reynolds: float
    mean_velocity: float
    initial: str


@dataclass(frozen=True)
class Capsule:
    radius_ratio: float
    radius: float
    unstressed_radius: float
    capillary_number: float
    shear_modulus: float
    youngs_modulus: float
    poisson_ratio: float
    thickness: float
    pre_inflation: float
    #: ``T0`` (Pa), Eq. 10; ``T0·h`` is the line tension.
    pre_stress: float
    line_stiffness: float
    points: int
    centre_x: float
    #: 0: on the axis (a half ring in the half domain); another value in the full channel,
    #: where the capsule is a closed ring of ``2(points − 1)`` nodes.
    centre_y: float
    area_correction: bool
    #: The membrane's tension law (``hookean``, ``neo-hookean``, ``skalak``), Skalak's ``C``
    #: and the bending modulus (N·m): the membrane's (Rust's) business, carried for the record.
    law: str
    skalak_c: float
    bending_modulus: float


@dataclass(frozen=True)
class Contact:
    """The repulsion between membranes and the wall (docs/PHYSICS.md §10): the membrane's
    (Rust's) business, carried for the record."""

    model: str
    range: float
    strength: float


@dataclass(frozen=True)
class Time:
    dt: float
    end: float


@dataclass(frozen=True)
class Coupling:
    scheme: str
    tolerance: float
    max_iterations: int
    relaxation: float
    reuse: int
    filter: float
    max_retries: int
    #: How the membrane velocity is sampled (``basis``, ``stream-function``), the stream
    #: function's spline (``interpolating``, ``quasi-interpolating``) and the forces
    #: spread (``adjoint``, ``basis``); the kink correction of the membrane velocity (``none``,
    #: ``local``: applied by the coupling on the membrane side, not here); the velocity
    #: predictor of the first iterate.
    sampling: str
    stream_spline: str
    spreading: str
    kink_correction: str
    predictor: str


@dataclass(frozen=True)
class Output:
    dir: str
    fields_every: int
    fields_at: tuple
    snapshots_every: int
    checkpoint_every: int


@dataclass(frozen=True)
class CapsuleDerived:
    small_strain_line_stiffness_n_per_m: float
    tangent_line_stiffness_n_per_m: float
    pre_tension_n_per_m: float
    laplace_pressure_pa: float
    membrane_time_s: float
    point_spacing_m: float
    wall_clearance_m: float
    inlet_clearance_m: float
    capsule_clearance_m: Optional[float]
    explicit_stability_dt_s: tuple
    dt_against_explicit_estimate: str


@dataclass(frozen=True)
class Derived:
    beta: float
    nodes: int
    cells: int
    cell_size_m: tuple
    steps: int
    viscous_time_s: float
    transit_time_s: float
    lubrication_pressure_pa: float
    #: The inertia the solvers use (``auto`` resolved by Rust's rule).
    inertia: str
    inertia_reason: str
    #: The simulated domain, ``half`` or ``full`` (``channel.domain`` resolved by Rust).
    domain: str
    domain_reason: str
    #: One per capsule, in the order of ``Case.capsules``.
    capsules: tuple


@dataclass(frozen=True)
class Case:
    schema_version: int
    name: str
    source: str
    channel: Channel
    mesh: Mesh
    fluid: Fluid
    flow: Flow
    #: The capsules (each a half ring on the axis in the half channel, a closed ring of
    #: ``2(points − 1)`` nodes in the full one), in the case file's order; empty for a
    #: single-phase case. The fluid sees only their points, concatenated.
    capsules: tuple
    contact: Optional[Contact]
    time: Time
    coupling: Coupling
    output: Output
    derived: Derived
    warnings: tuple
    #: The JSON text the records were read from (what a server is configured with).
    text: str = ""

    @property
    def points(self) -> int:
        """The membrane points of all the capsules (what every step sends): ``points`` per
        half ring, ``2(points − 1)`` per closed ring of the full channel."""
        if self.domain == "full":
            return sum(2 * (c.points - 1) for c in self.capsules)
        return sum(c.points for c in self.capsules)

    @property
    def domain(self) -> str:
        """The resolved domain (``derived.domain``): ``half`` or ``full``."""
        return self.derived.domain

    @property
    def inertia(self) -> str:
        """The resolved inertia (``derived.inertia``): ``none``, ``unsteady`` or ``full``."""
        return self.derived.inertia

    @property
    def sampling(self) -> str:
        """``coupling.sampling``."""
        return self.coupling.sampling

    @property
    def spreading(self) -> str:
        """``coupling.spreading``."""
        return self.coupling.spreading


_NESTED = {"channel": Channel, "mesh": Mesh, "fluid": Fluid, "flow": Flow, "contact": Contact,
           "time": Time, "coupling": Coupling, "output": Output, "derived": Derived}
_OPTIONAL = {("", "contact"), ("derived.capsules", "capsule_clearance_m")}
#: Lists of records: (table, key) → the record of each element.
_LISTS = {("", "capsules"): Capsule, ("derived", "capsules"): CapsuleDerived}


def _value(where, key, kind, v):
    """``v`` as the field's type, or CaseError naming the key, the value and the type."""
    def bad(expected):
        return CaseError(f"{where}: `{key}` = {json.dumps(v)}: expected {expected}")

    if kind == "float":
        if isinstance(v, bool) or not isinstance(v, (int, float)):
            raise bad("a number")
        return float(v)
    if kind == "int":
        if isinstance(v, bool) or not isinstance(v, int):
            raise bad("an integer")
        return v
    if kind == "str":
        if not isinstance(v, str):
            raise bad("a string")
        return v
    if kind == "bool":
        if not isinstance(v, bool):
            raise bad("true or false")
        return v
    if kind == "tuple":
        if not isinstance(v, list):
            raise bad("a list")
        return tuple(v)
    raise AssertionError(kind)


def _record(cls, data, where, prefix=""):
    if not isinstance(data, dict):
        raise CaseError(f"{where}: `{prefix.rstrip('.') or 'the case'}` is {json.dumps(data)[:60]}: "
                        "expected a JSON object")
    names = [f.name for f in fields(cls) if f.name != "text"]
    unknown = sorted(set(data) - set(names))
    if unknown:
        raise CaseError(f"{where}: unknown key `{prefix}{unknown[0]}` (schema version "
                        f"{SCHEMA_VERSION} has {names})")
    values = {}
    for f in fields(cls):
        if f.name == "text":
            continue
        key = f"{prefix}{f.name}"
        if f.name not in data:
            raise CaseError(f"{where}: missing key `{key}`")
        v = data[f.name]
        table = prefix.rstrip(".")
        general = re.sub(r"\[\d+\]", "", table)
        if (general, f.name) in _OPTIONAL and v is None:
            values[f.name] = None
        elif cls is Channel and f.name == "profile":
            values[f.name] = _profile(v, where, f"{key}.")
        elif (table, f.name) in _LISTS:
            if not isinstance(v, list):
                raise CaseError(f"{where}: `{key}` = {json.dumps(v)[:60]}: expected a list")
            values[f.name] = tuple(_record(_LISTS[(table, f.name)], e, where, f"{key}[{k}].")
                                   for k, e in enumerate(v))
        elif f.name in _NESTED and table != "derived":
            values[f.name] = _record(_NESTED[f.name], v, where, f"{key}.")
        else:
            kind = f.type.replace("Optional[", "").rstrip("]")
            values[f.name] = _value(where, key, kind, v)
    return cls(**values)


#: The keys of each kind of ``channel.profile`` (a tagged union in the JSON).
_PROFILE_KEYS = {"cosine": {"kind": "str", "throats": "int"},
                 "table": {"kind": "str", "file": "str", "x": "tuple", "h": "tuple",
                           "slope": "tuple"}}


def _profile(data, where, prefix):
    if not isinstance(data, dict) or data.get("kind") not in _PROFILE_KEYS:
        raise CaseError(f"{where}: `{prefix}kind` of {json.dumps(data)[:60]}: expected "
                        f"one of {sorted(_PROFILE_KEYS)}")
    keys = _PROFILE_KEYS[data["kind"]]
    if set(data) != set(keys):
        raise CaseError(f"{where}: `{prefix.rstrip('.')}` has the keys {sorted(data)}, expected "
                        f"{sorted(keys)} for kind {data['kind']!r}")
    values = {k: _value(where, f"{prefix}{k}", kind, data[k]) for k, kind in keys.items()}
    if values["kind"] == "table":
        n = len(values["x"])
        if n < 2 or len(values["h"]) != n or len(values["slope"]) != n:
            raise CaseError(f"{where}: `{prefix}x`, `h`, `slope` must be lists of one length "
                            "≥ 2")
        for k in ("x", "h", "slope"):
            values[k] = tuple(_value(where, f"{prefix}{k}", "float", v) for v in values[k])
    return Profile(**values)


def from_json(text: str, where: str = "the resolved case") -> Case:
    """The records of a resolved case JSON text; :class:`CaseError` if it is not JSON, is of
    another schema version, or does not have exactly the layout of :data:`SCHEMA_VERSION`."""
    try:
        data = json.loads(text)
    except (TypeError, ValueError) as e:
        raise CaseError(f"{where}: not JSON: {e}") from None
    if not isinstance(data, dict):
        raise CaseError(f"{where}: expected a JSON object, got {type(data).__name__}")
    version = data.get("schema_version")
    if version != SCHEMA_VERSION or isinstance(version, bool):
        raise CaseError(
            f"{where}: `schema_version` = {json.dumps(version)}: this fluid reads schema version "
            f"{SCHEMA_VERSION} (docs/CASE_FORMAT.md \"The resolved case as JSON\"); the capsule "
            "binary and fenicsx_fluid are of different versions")
    case = _record(Case, data, where)
    return Case(**{f.name: getattr(case, f.name) for f in fields(Case) if f.name != "text"},
                text=text)


def capsule_binary() -> Path:
    """The ``capsule`` binary: ``CAPSULE_BIN``, else ``target/{debug,release}/capsule`` of the
    workspace this package lives in (the newer of the two)."""
    override = os.environ.get("CAPSULE_BIN")
    if override:
        return Path(override)
    target = Path(__file__).resolve().parents[2] / "target"
    found = [p for p in (target / "debug" / "capsule", target / "release" / "capsule")
             if p.is_file()]
    if not found:
        raise CaseError(f"cannot find the capsule binary in {target}/{{debug,release}}: build it "
                        "with `cargo build -p capsule --bin capsule` or set CAPSULE_BIN")
    return max(found, key=lambda p: p.stat().st_mtime)


def resolve(path, capsule_bin=None) -> Case:
    """The resolved case of the case file ``path``, from ``capsule check PATH --json``; the
    binary's refusal (exit 2, naming the file, the key and the value) is a :class:`CaseError`."""
    binary = Path(capsule_bin) if capsule_bin else capsule_binary()
    try:
        r = subprocess.run([str(binary), "check", str(path), "--json"], capture_output=True,
                           text=True, stdin=subprocess.DEVNULL)
    except OSError as e:
        raise CaseError(f"{binary}: cannot run the capsule binary: {e}") from None
    if r.returncode != 0:
        raise CaseError(r.stderr.strip() or f"`{binary} check {path} --json` exited "
                        f"{r.returncode}")
    return from_json(r.stdout, f"`capsule check {path} --json`")


def load(path, capsule_bin=None) -> Case:
    """A case from a file: a resolved case JSON (``*.json``), or a case file (TOML) resolved by
    the capsule binary."""
    path = Path(path)
    if path.suffix == ".json":
        try:
            return from_json(path.read_text(), str(path))
        except OSError as e:
            raise CaseError(f"{path}: cannot read: {e.strerror}") from None
    return resolve(path, capsule_bin)
