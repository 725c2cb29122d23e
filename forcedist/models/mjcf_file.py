"""An MJCF file given directly as the model (``--model hand.xml``).

The MJCF file gives the names and the geometry (:mod:`.mjcf`); what MJCF cannot say, the spring
laws and the force limits, comes from the sidecar ``hand.toml`` beside it when there is one: a
model table (:mod:`.table`) whose ``mjcf``, when given, must name this file, and which has no
``coupling`` or ``routing`` (the geometry is the MJCF's). Without a sidecar every tendon gets
:data:`DEFAULTS`, the Awiwi hand's values (forces in [5, 120] N, quadratic springs k0 = 1000 N/m,
c = 4e6 N/m^2), and the model's description says so: enough to check the geometry
(``forcedist models --check hand.xml``); write the sidecar before trusting the forces.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

from forcedist.errors import FieldError
from forcedist.model import HandModel
from forcedist.models.table import model_from_dict
from forcedist.models.toml import read_toml
from forcedist.validate import record_absent

#: the force limits and spring law of every tendon of an MJCF file without a sidecar
DEFAULTS: dict[str, Any] = {
    "f_min": 5.0,
    "f_max": 120.0,
    "springs": {"default": {"law": "quadratic", "k0": 1000.0, "c": 4.0e6}},
}


def load_mjcf_file(path: Path) -> HandModel:
    """The model of the MJCF file ``path``: its geometry, with the limits and springs of the
    sidecar TOML beside it (same name, ``.toml``) or :data:`DEFAULTS`."""
    sidecar = path.with_suffix(".toml")
    if not sidecar.exists():
        record_absent(sidecar)  # a sidecar written later is read
        law = DEFAULTS["springs"]["default"]
        note = (
            f"MJCF model from {path}, default force limits [{DEFAULTS['f_min']:g}, "
            f"{DEFAULTS['f_max']:g}] N and {law['law']} springs k0 = {law['k0']:g} N/m, "
            f"c = {law['c']:g} N/m^2 (no {sidecar.name} beside it)"
        )
        return model_from_dict(DEFAULTS | {"mjcf": path.name}, str(path), path.parent, note)
    src = str(sidecar)
    data = read_toml(sidecar, src)
    named = data.setdefault("mjcf", path.name)
    if named != path.name:
        raise FieldError(
            "mjcf", f"names {named!r}, not {path.name!r}: not the sidecar of {path}", src
        )
    note = f"MJCF model from {path}, force limits and springs from {sidecar.name}"
    return model_from_dict(data, src, sidecar.parent, note)


__all__ = [
    "DEFAULTS",
    "load_mjcf_file",
]
