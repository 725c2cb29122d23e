"""The model table: what a TOML model file holds (:mod:`.toml` reads the file), and what the
sidecar TOML beside an MJCF file holds (:mod:`.mjcf_file`), built into a :class:`HandModel`.

```toml
name = "two-joint-finger"
joints = ["mcp", "pip"]
tendons = ["flexor", "extensor", "pip_flexor"]
coupling = [[0.008, 0.006], [-0.008, -0.006], [0.0, 0.005]]   # m x n, metres (tau = P^T f)
f_min = 5.0                  # N, one number or one per tendon
f_max = [100.0, 100.0, 80.0]
q_nominal = [0.0, 0.0]       # optional

[springs.default]            # used by every tendon without its own entry
law = "quadratic"            # f(h) = k0 h + c h^2
k0 = 1000.0
c = 4.0e6

[springs.pip_flexor]
law = "table"                # calibration points (h in m, f in N), both increasing
file = "pip_flexor.csv"      # two columns h,f (a header line is allowed), relative to this file
# or: points = [[0.0, 0.0], [0.001, 5.0], ...]
# or: law = "polynomial", coefficients = [a0, a1, ...] of f(h), h_max = 0.01
```
Instead of ``coupling``: ``[routing.<tendon>]`` tables of per-joint pulleys or via points (a
q-dependent P, :mod:`forcedist.models.routing`), or ``mjcf = "hand.xml"``, an MJCF file whose
hinge joints and tendons give names and geometry (:mod:`forcedist.models.mjcf`; ``joints`` and
``tendons`` are then optional and choose and order the MJCF's; ``q_nominal`` defaults to its
reference position).

Every problem is reported as a :class:`~forcedist.errors.FieldError` naming the field. Input
rules (:mod:`forcedist.validate`): ``name``, joint and tendon names match
:data:`~forcedist.validate.NAME_PATTERN` (``name`` defaults to the file name made into one);
every number is a TOML integer or float (not a string or boolean), finite, of magnitude at most
:data:`~forcedist.validate.MAGNITUDE_LIMIT`; a table ``file`` is a regular file inside this
file's folder; files are UTF-8 (a byte order mark is skipped) of at most
:data:`~forcedist.validate.TEXT_FILE_LIMIT` bytes; an ``mjcf`` file is read under the same
rules, cleaned and bounded before MuJoCo compiles it (:mod:`forcedist.models.mjcf_source`: MuJoCo
opens no file it names); P at ``q_nominal`` is finite (no tendon segment of zero length there).
"""

from __future__ import annotations

import re
from pathlib import Path
from typing import Any

import numpy as np

from forcedist.errors import FieldError
from forcedist.model import ConstantCoupling, Coupling, HandModel
from forcedist.models.mjcf import MjcfHand, load_mjcf
from forcedist.models.routing import Crossing, Pulley, Routing, ViaPoints
from forcedist.springs import PiecewiseSpring, QuadraticSpring, SpringLaw
from forcedist.validate import (
    NAME_LIST_LIMIT,
    check_name,
    inside,
    read_text,
    real,
    real_array,
    slug,
)

_LAW_KEYS = {
    "quadratic": {"law", "k0", "c"},
    "polynomial": {"law", "coefficients", "h_max"},
    "table": {"law", "points", "file"},
}
_TOP_LEVEL = {
    "name",
    "joints",
    "tendons",
    "coupling",
    "mjcf",
    "routing",
    "f_min",
    "f_max",
    "q_nominal",
    "springs",
}


def model_from_dict(
    data: dict[str, Any],
    src: str = "<dict>",
    base: Path = Path(),
    description: str | None = None,
) -> HandModel:
    """Build a model from the parsed TOML table (see the module docstring); ``description``
    replaces "user model from ``src``"."""
    unknown = sorted(set(data) - _TOP_LEVEL)
    if unknown:
        raise FieldError(unknown[0], f"unknown field (known: {', '.join(sorted(_TOP_LEVEL))})", src)
    q_range, mjcf = None, None
    description = f"user model from {src}" if description is None else description
    if "mjcf" in data:
        hand = _mjcf(data, src, base)
        joints, tendons, coupling, q_nominal = hand.joints, hand.tendons, hand.coupling, hand.q_ref
        q_range, mjcf, rank_field = hand.q_range, hand.path, "mjcf"
        if hand.ignored:
            description += f" (MJCF, ignored: {', '.join(hand.ignored)})"
    else:
        joints = _names(data, "joints", src)
        tendons = _names(data, "tendons", src)
        q_nominal, rank_field = np.zeros(len(joints)), "coupling"
        if "routing" in data:
            if "coupling" in data:
                raise FieldError("coupling", "give either 'coupling' or 'routing', not both", src)
            coupling, rank_field = _routing(data["routing"], joints, tendons, src), "routing"
        else:
            P = _matrix(
                _require(data, "coupling", src), (len(tendons), len(joints)), "coupling", src
            )
            coupling = ConstantCoupling(P)
    n, m = len(joints), len(tendons)
    f_min, f_max = _force_limits(data, m, src)
    if "q_nominal" in data:
        q_nominal = _per_tendon(data["q_nominal"], n, "q_nominal", src, scalar=False)
    springs = _springs(data.get("springs"), tendons, src, base)
    name = check_name(data["name"], "name", src) if "name" in data else slug(Path(src).stem)
    model = HandModel(
        name=name,
        joints=joints,
        tendons=tendons,
        f_min=f_min,
        f_max=f_max,
        springs=springs,
        coupling=coupling,
        q_nominal=q_nominal,
        description=description,
        source=src,
        q_range=q_range,
        mjcf=mjcf,
    )
    _check_coupling(model, rank_field, src)
    return model


def _force_limits(data: dict[str, Any], m: int, src: str) -> tuple[np.ndarray, np.ndarray]:
    """``f_min`` and ``f_max``, each one number or one per tendon: 0 <= f_min < f_max."""
    f_min = _per_tendon(_require(data, "f_min", src), m, "f_min", src)
    f_max = _per_tendon(_require(data, "f_max", src), m, "f_max", src)
    if np.any(f_min < 0):
        raise FieldError("f_min", "must be >= 0 for every tendon (a tendon only pulls)", src)
    if np.any(f_min >= f_max):
        raise FieldError("f_max", "must be greater than f_min for every tendon", src)
    return f_min, f_max


def _check_coupling(model: HandModel, field: str, src: str) -> None:
    """P at q_nominal is finite (every tendon has a moment arm there) and of rank n (every
    joint torque can be produced); a problem names ``field`` (the coupling, routing or mjcf;
    ``routing.<tendon>`` for a routed tendon without a moment arm)."""
    P = model.P(model.q_nominal)
    broken = np.flatnonzero(~np.isfinite(P).all(axis=1))
    if broken.size:  # sqrt(0) has no derivative: coinciding via points or sites
        tendon = model.tendons[int(broken[0])]
        raise FieldError(
            f"routing.{tendon}" if field == "routing" else field,
            f"tendon {tendon!r} has no moment arm at q_nominal (a segment of zero length there: "
            "via points or sites that coincide)",
            src,
        )
    rank = np.linalg.matrix_rank(P)
    if rank < model.n:
        raise FieldError(
            field,
            f"rank of P at q_nominal is {rank} < {model.n} joints: some joint torque cannot be "
            "produced",
            src,
        )


def _mjcf(data: dict[str, Any], src: str, base: Path) -> MjcfHand:
    """The coupling, names and reference position from the MJCF file ``mjcf`` names (relative
    to the TOML file); ``joints`` and ``tendons``, when given, choose and order the MJCF's."""
    for key in ("coupling", "routing"):
        if key in data:
            raise FieldError(key, f"give either '{key}' or 'mjcf', not both", src)
    value = data["mjcf"]
    if not isinstance(value, str) or not value.lower().endswith(".xml") or "\0" in value:
        raise FieldError("mjcf", "must be the name of an .xml file (relative to this file)", src)
    path = inside(base, value, "mjcf", src)
    if not path.exists():
        raise FieldError("mjcf", f"cannot read {path} (no such file)", src)
    chosen = {k: _names(data, k, src) for k in ("joints", "tendons") if k in data}
    return load_mjcf(path, chosen.get("joints"), chosen.get("tendons"), src, folder=base)


def _routing(table: Any, joints: tuple[str, ...], tendons: tuple[str, ...], src: str) -> Coupling:
    """[routing.<tendon>] tables: joint = radius (m), or joint = {via = [[a, alpha], [b, beta]]}
    (see :mod:`forcedist.models.routing`)."""
    if not isinstance(table, dict):
        raise FieldError("routing", "must be a table of one table per tendon", src)
    unknown = sorted(set(table) - set(tendons))
    if unknown:
        raise FieldError(f"routing.{unknown[0]}", "is not a tendon name", src)
    crossings = []
    for tendon in tendons:
        field = f"routing.{tendon}"
        entry = table.get(tendon)
        if not isinstance(entry, dict) or not entry:
            raise FieldError(field, "missing: give the joints this tendon crosses", src)
        crossing: dict[int, Crossing] = {}
        for joint, spec in entry.items():
            where = f"{field}.{joint}"
            if joint not in joints:
                raise FieldError(where, f"is not a joint name ({', '.join(joints)})", src)
            if isinstance(spec, dict):
                if set(spec) != {"via"}:
                    raise FieldError(
                        where, "a table here must be {via = [[a, alpha], [b, beta]]}", src
                    )
                via = _numbers(spec["via"], f"{where}.via", src)
                if via.shape != (2, 2):
                    raise FieldError(
                        f"{where}.via", "must be [[a, alpha], [b, beta]] (m, rad)", src
                    )
                try:
                    crossing[joints.index(joint)] = ViaPoints(
                        via[0, 0], via[0, 1], via[1, 0], via[1, 1]
                    )
                except ValueError as e:
                    raise FieldError(f"{where}.via", str(e), src) from e
            elif isinstance(spec, int | float) and not isinstance(spec, bool):
                crossing[joints.index(joint)] = Pulley(float(_numbers(spec, where, src)))
            else:
                raise FieldError(where, "must be a moment arm (m) or {via = ...}", src)
        crossings.append(crossing)
    return Routing(len(joints), tuple(crossings)).coupling()


def _require(data: dict[str, Any], key: str, src: str) -> Any:
    if key not in data:
        raise FieldError(key, "missing", src)
    return data[key]


def _names(data: dict[str, Any], key: str, src: str) -> tuple[str, ...]:
    value = _require(data, key, src)
    if not isinstance(value, list) or not value or len(value) > NAME_LIST_LIMIT:
        raise FieldError(key, f"must be a non-empty list of names (at most {NAME_LIST_LIMIT})", src)
    for i, v in enumerate(value):
        check_name(v, f"{key}[{i}]", src)
    if len(set(value)) != len(value):
        raise FieldError(key, "names must be unique", src)
    return tuple(value)


def _numbers(value: Any, field: str, src: str) -> np.ndarray:
    """A number, a list of numbers, or a list of equal-length lists of numbers (see the module
    rules)."""
    if not isinstance(value, list):
        return np.asarray(real(value, field, src))
    if not value:
        raise FieldError(field, "must be a non-empty list of numbers", src)
    if isinstance(value[0], list):
        if not value[0]:
            raise FieldError(field, "must be a list of non-empty rows of numbers", src)
        return real_array(value, (len(value), len(value[0])), field, src)
    return real_array(value, (len(value),), field, src)


def _matrix(value: Any, shape: tuple[int, int], field: str, src: str) -> np.ndarray:
    if not isinstance(value, list) or not all(isinstance(r, list) for r in value):
        raise FieldError(field, f"must be a {shape[0]} x {shape[1]} list of rows", src)
    if len(value) != shape[0] or any(len(r) != shape[1] for r in value):
        raise FieldError(field, f"must be {shape[0]} x {shape[1]} (tendons x joints)", src)
    return real_array(value, shape, field, src)


def _per_tendon(value: Any, m: int, field: str, src: str, scalar: bool = True) -> np.ndarray:
    if scalar and not isinstance(value, list):
        return np.full(m, real(value, field, src))
    if not isinstance(value, list) or len(value) != m:
        raise FieldError(field, f"must be {'a number or ' if scalar else ''}a list of {m}", src)
    return real_array(value, (m,), field, src)


def _springs(table: Any, tendons: tuple[str, ...], src: str, base: Path) -> tuple[SpringLaw, ...]:
    if not isinstance(table, dict) or not table:
        raise FieldError("springs", "missing: give [springs.default] or one entry per tendon", src)
    unknown = sorted(set(table) - {"default", *tendons})
    if unknown:
        raise FieldError(f"springs.{unknown[0]}", "is neither 'default' nor a tendon name", src)
    laws = {key: _law(spec, f"springs.{key}", src, base) for key, spec in table.items()}
    missing = [t for t in tendons if t not in laws and "default" not in laws]
    if missing:
        raise FieldError(f"springs.{missing[0]}", "no law for this tendon and no default", src)
    return tuple(laws[t] if t in laws else laws["default"] for t in tendons)


def _law(spec: Any, field: str, src: str, base: Path) -> SpringLaw:
    if not isinstance(spec, dict):
        raise FieldError(field, "must be a table", src)
    law = spec.get("law")
    extra = sorted(set(spec) - _LAW_KEYS.get(str(law), set(spec)))
    if extra:
        raise FieldError(f"{field}.{extra[0]}", f"unknown for law {law!r}", src)
    try:
        if law == "quadratic":
            return QuadraticSpring(
                k0=real(_require(spec, "k0", src), f"{field}.k0", src, positive=True),
                c=real(_require(spec, "c", src), f"{field}.c", src, minimum=0.0),
            )
        if law == "polynomial":
            coefficients = _numbers(
                _require(spec, "coefficients", src), f"{field}.coefficients", src
            )
            if coefficients.ndim != 1 or len(coefficients) > 32:
                raise FieldError(f"{field}.coefficients", "must be a list of 1-32 numbers", src)
            h_max = real(_require(spec, "h_max", src), f"{field}.h_max", src, positive=True)
            return PiecewiseSpring.from_polynomial(list(coefficients), h_max)
        if law == "table":
            points = _table_points(spec, field, src, base)
            return PiecewiseSpring.from_table(points[:, 0], points[:, 1], source=field)
    except FieldError:
        raise
    except (ValueError, TypeError) as e:
        raise FieldError(field, str(e), src) from e
    raise FieldError(
        f"{field}.law", f"{law!r} is not one of 'quadratic', 'polynomial', 'table'", src
    )


def _table_points(spec: dict[str, Any], field: str, src: str, base: Path) -> np.ndarray:
    if "points" in spec and "file" in spec:
        raise FieldError(field, "give either 'points' or 'file', not both", src)
    if "points" in spec:
        pts = _numbers(spec["points"], f"{field}.points", src)
    elif "file" in spec:
        pts = _csv_points(spec["file"], f"{field}.file", src, base)
    else:
        raise FieldError(field, "a table law needs 'points' or 'file'", src)
    if pts.ndim != 2 or pts.shape[1] != 2:
        raise FieldError(field, "points must be (h, f) pairs", src)
    return pts


def _csv_points(name: Any, field: str, src: str, base: Path) -> np.ndarray:
    """The (h, f) rows of the CSV file ``name`` (inside ``base``), a header line allowed."""
    path = inside(base, name, field, src)
    text = read_text(path, field, src)
    rows = [[c.strip() for c in r.split(",")] for r in text.splitlines() if r.strip()]
    if rows and not _is_number(rows[0][0]):
        rows = rows[1:]  # header line
    if not rows or not all(len(r) == 2 and all(map(_is_number, r)) for r in rows):
        raise FieldError(field, "every row must be two decimal numbers h,f (as 0.001,2.5e1)", src)
    return _numbers([[float(c) for c in r] for r in rows], field, src)


#: a CSV cell: a plain decimal number (no Python syntax such as 1_0), or a non-finite word
#: (refused later as not finite)
_CELL = re.compile(
    r"[+-]?(?:[0-9]+\.?[0-9]*|\.[0-9]+)(?:[eE][+-]?[0-9]+)?"  # [0-9]: \d takes any script's digits
    r"|[+-]?(?:nan|inf|infinity)",
    re.IGNORECASE,
)


def _is_number(text: str) -> bool:
    return _CELL.fullmatch(text) is not None


__all__ = [
    "model_from_dict",
]
