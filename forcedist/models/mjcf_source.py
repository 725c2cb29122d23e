"""An MJCF file made safe to hand to MuJoCo: parsed here, cleaned to what the tendon geometry
needs, bounded, and compiled from a string, so that MuJoCo opens no file and writes none.

Before MuJoCo sees the file (:func:`clean_mjcf`):

- it is parsed with the standard library's expat, DOCTYPE and entity declarations refused (no
  entity expansion, no external entity), nesting at most :data:`DEPTH_LIMIT` levels; comments
  are removed first as MuJoCo's parser reads them (:func:`_without_comments`), so that a ``--``
  inside one, which MuJoCo accepts and XML 1.0 does not, does not refuse a published file;
- each ``<include file=...>`` is replaced by that file's elements, as MuJoCo does, when the file
  is a regular file inside the model's folder (the TOML model's, or the MJCF file's own when it
  is loaded alone: no absolute path, no ``..`` or symbolic link out of it, no FIFO or device),
  read and parsed the same way, at most :data:`INCLUDE_LIMIT` files;
- what the distribution does not use is removed and counted (:attr:`MjcfSource.ignored`):
  actuators and muscles (so no muscle length range is computed), sensors, keyframes, contact
  pairs and excludes, equality constraints (they restrict which postures occur, not h(q) at a
  posture), cameras, lights, textures, skins, plugins, composites and flexes; every mesh becomes
  a placeholder tetrahedron of the same name (a mesh shapes no joint or site frame), so no mesh
  file is read; the ``*dir`` attributes of ``<compiler>`` go with them;
- anything left that would make MuJoCo open a file is refused with the element named: an
  attribute named ``file`` or ``file...`` (every one of MJCF's, matched by name);
- every number is finite and of magnitude at most :data:`~forcedist.validate.MAGNITUDE_LIMIT`,
  as in a TOML model;
- the elements MuJoCo would create, ``<replicate>`` expanded, are at most
  :data:`ELEMENT_LIMIT`, and those ``<replicate>`` makes at most :data:`REPLICATE_LIMIT`
  (MuJoCo's replicate is quadratic: 2000 copies of one site take 4 s, 10000 over 2 minutes).

:func:`compile_mjcf` compiles the cleaned XML with MuJoCo's warnings collected rather than
written to ``MUJOCO_LOG.TXT`` in the working folder, and a compile error becomes one line.
:func:`check_compiled` then bounds the compiled model: at most
:data:`~forcedist.validate.NAME_LIST_LIMIT` joints and tendons, and finite frames, axes,
reference angles and ranges (the reference angles become ``q_nominal``).
"""

from __future__ import annotations

import math
import os
import re
from collections import Counter
from dataclasses import dataclass
from pathlib import Path
from typing import Any, NoReturn
from xml.etree import ElementTree as ET
from xml.parsers import expat
from xml.sax.saxutils import quoteattr

import numpy as np

from forcedist.errors import FieldError
from forcedist.validate import MAGNITUDE_LIMIT, NAME_LIST_LIMIT, inside, read_text

#: the deepest element nesting (included files included)
DEPTH_LIMIT = 512
#: the most files one model may include
INCLUDE_LIMIT = 32
#: the most elements MuJoCo may create from one file (``<replicate>`` expanded)
ELEMENT_LIMIT = 50_000
#: the most elements ``<replicate>`` may create
REPLICATE_LIMIT = 1_000

#: removed wherever they appear: (singular, plural) as the model summary counts them; the
#: children of a section are what is counted (three ``<general>`` in ``<actuator>``: 3 actuators)
_SECTIONS = {
    "actuator": ("actuator", "actuators"),
    "sensor": ("sensor", "sensors"),
    "keyframe": ("keyframe", "keyframes"),
    "contact": ("contact pair or exclude", "contact pairs and excludes"),
    "equality": ("equality constraint", "equality constraints"),
}
_ELEMENTS = {
    "camera": ("camera", "cameras"),
    "light": ("light", "lights"),
    "texture": ("texture", "textures"),
    "skin": ("skin", "skins"),
    "composite": ("composite", "composites"),
    "flexcomp": ("flexcomp", "flexcomps"),
    "deformable": ("deformable section", "deformable sections"),
    "extension": ("plugin extension", "plugin extensions"),
    "plugin": ("plugin", "plugins"),
}
#: removed without a word: display, simulation and user data, none of it geometry
_QUIET = {"visual", "statistic", "custom", "size", "option", "layer"}
#: a placeholder mesh: one tetrahedron (MuJoCo needs a volume for a geom's mass)
_TETRAHEDRON = "0 0 0 1 0 0 0 1 0 0 0 1"
#: attributes that hold names, not numbers (a site named "inf" is not a number)
_NAMES = re.compile(
    r"name|class|childclass|prefix|suffix|target|sidesite|key|value|content_type"
    r"|(joint|site|geom|body|tendon|mesh|material|hfield|texture|actuator|objname|refname"
    r"|instance|plugin|model)\d?"
)
#: what MuJoCo's parser (TinyXML-2) reads at a ``<``, in the order it decides: a CDATA section, a
#: comment (from ``<!--`` to the first ``-->``, ``--`` inside allowed), a tag (quoted attribute
#: values skipped, so a ``<!--`` inside one is not taken for a comment)
_MARKUP = re.compile(
    r"<!\[CDATA\[.*?\]\]>|(<!--.*?-->)|<(?:[^>\"']|\"[^\"]*\"|'[^']*')*>", re.DOTALL
)
_HEX = re.compile(r"[+-]?0[xX][0-9a-fA-F.]+([pP][+-]?\d+)?")


@dataclass(frozen=True)
class MjcfSource:
    """A cleaned MJCF file: ``xml`` names no file; ``ignored`` counts what was removed
    ("3 actuators", "1 keyframe"), for the model's summary."""

    xml: str
    ignored: tuple[str, ...]


def clean_mjcf(
    path: Path, field: str = "mjcf", src: str = "", folder: Path | None = None
) -> MjcfSource:
    """Read, parse, clean and bound the MJCF file ``path`` (see the module docstring); included
    files must be inside ``folder`` (default: the file's own; a TOML model gives its folder, so
    that a package's files may include ``../shared/assets.xml``). Every problem is a
    :class:`FieldError` on ``field``."""
    origins: dict[int, tuple[str, int]] = {}
    root = _read(path, path.name, origins, field, src)
    folder = (folder or path.parent).resolve()
    # MuJoCo resolves includes against the main file's folder: that folder, relative to ``folder``
    here = Path(os.path.relpath(path.parent.resolve(), folder))
    _include(root, 1, folder, here, here, {path.resolve()}, origins, field, src)
    counts: Counter[str] = Counter()
    _strip(root, counts)
    for el in root.iter():
        where = _where(el, origins)
        for attr, value in el.attrib.items():
            if attr.startswith("file"):
                raise FieldError(
                    field,
                    f"{where} {attr}={value!r}: refused (forcedist opens no file a model "
                    "names; meshes and textures are not needed)",
                    src,
                )
            if not _NAMES.fullmatch(attr):
                _check_numbers(value, f"{where} {attr}", field, src)
    created, replicated = _expanded(root, origins, field, src)
    if replicated > REPLICATE_LIMIT:
        raise FieldError(
            field,
            f"{path.name}: <replicate> would create {replicated} elements (at most "
            f"{REPLICATE_LIMIT})",
            src,
        )
    if created > ELEMENT_LIMIT:
        raise FieldError(field, f"{path.name}: {created} elements (at most {ELEMENT_LIMIT})", src)
    ignored = tuple(
        f"{n} {label[n != 1]}"
        for tag, label in (_SECTIONS | _ELEMENTS).items()
        if (n := counts[tag])
    )
    if counts["mesh"]:
        ignored += (f"{counts['mesh']} mesh file{'s' * (counts['mesh'] != 1)} (placeholders)",)
    return MjcfSource(xml=_serialize(root, origins, path.name), ignored=ignored)


#: the root element of the main file, and those an included file may have (MuJoCo's
#: ``<mujocoinclude>`` for files written to be included)
MAIN_ROOT, INCLUDED_ROOTS = "mujoco", ("mujoco", "mujocoinclude")


def _read(
    path: Path,
    label: str,
    origins: dict[int, tuple[str, int]],
    field: str,
    src: str,
    roots: tuple[str, ...] = (MAIN_ROOT,),
) -> ET.Element:
    """The root element (one of ``roots``) of one file (a regular UTF-8 file of at most
    1 MiB), each element's file and line recorded in ``origins`` (by ``id``); DOCTYPE and
    entity declarations are refused before anything is expanded."""
    text = _without_comments(read_text(path, field, src))
    parser = expat.ParserCreate()
    builder = ET.TreeBuilder()

    def refuse(*_: Any) -> NoReturn:
        raise FieldError(
            field,
            f"{label} line {parser.CurrentLineNumber}: DOCTYPE and entity declarations are refused",
            src,
        )

    def start(tag: str, attrib: dict[str, str]) -> None:
        origins[id(builder.start(tag, attrib))] = (label, parser.CurrentLineNumber)

    parser.StartDoctypeDeclHandler = refuse
    parser.EntityDeclHandler = refuse
    parser.ExternalEntityRefHandler = refuse
    parser.StartElementHandler = start
    parser.EndElementHandler = builder.end
    try:
        parser.Parse(text, True)
    except expat.ExpatError as e:
        raise FieldError(field, f"{label} is not valid XML ({e})", src) from e
    root = builder.close()
    if root.tag not in roots:
        expected = " or ".join(f"<{r}>" for r in roots)
        raise FieldError(field, f"{label}: the root element is <{root.tag}>, not {expected}", src)
    return root


def _without_comments(text: str) -> str:
    """``text`` with each comment replaced by its line breaks (a space where it has none, so no
    two tokens join), so that expat's line numbers stay the file's. The scan stops at the first
    ``<`` that opens nothing complete, leaving the rest as it is for expat to report (and so
    each character is read a bounded number of times, however the file is made)."""
    parts, done = [], 0
    while (at := text.find("<", done)) >= 0 and (m := _MARKUP.match(text, at)):
        parts += [text[done:at], m[0] if m[1] is None else "\n" * m[1].count("\n") or " "]
        done = m.end()
    return "".join(parts) + text[done:]


def _include(
    el: ET.Element,
    depth: int,
    folder: Path,
    here: Path,
    parent: Path,
    seen: set[Path],
    origins: dict[int, tuple[str, int]],
    field: str,
    src: str,
) -> None:
    """Replace each ``<include file=...>`` below ``el`` by the children of that file's root
    element, resolving the name as MuJoCo does: against the main file's folder ``here``, and
    where no file is there, against the including file's folder ``parent`` (both relative to
    ``folder``, which the file must be inside); at most INCLUDE_LIMIT files, each once, nesting
    at most DEPTH_LIMIT."""
    if depth > DEPTH_LIMIT:
        raise FieldError(field, f"{_where(el, origins)}: nested deeper than {DEPTH_LIMIT}", src)
    children: list[ET.Element] = []
    for child in el:
        if child.tag != "include":
            _include(child, depth + 1, folder, here, parent, seen, origins, field, src)
            children.append(child)
            continue
        where, name = _where(child, origins), child.attrib.get("file", "")
        path = _include_path(folder, name, [here] if parent == here else [here, parent])
        if isinstance(path, FieldError):
            raise FieldError(field, f"{where} file={name!r}: {path.problem}", src) from path
        if path in seen:
            raise FieldError(field, f"{where} file={name!r}: included twice", src)
        if len(seen) > INCLUDE_LIMIT:
            raise FieldError(field, f"{where}: more than {INCLUDE_LIMIT} included files", src)
        seen.add(path)
        included = _read(path, name, origins, field, src, INCLUDED_ROOTS)
        sub = Path(os.path.relpath(path.parent, folder))
        _include(included, depth, folder, here, sub, seen, origins, field, src)
        children.extend(included)
    el[:] = children


def _include_path(folder: Path, name: str, bases: list[Path]) -> Path | FieldError:
    """The first of ``base / name`` that is a file inside ``folder`` (the last candidate inside
    it when none exists, for the read to report), or the first candidate's error; a candidate
    outside ``folder`` is never opened."""
    found: Path | FieldError | None = None
    for base in bases:
        try:
            path = inside(folder, str(base / name) if name else name, "include")
        except FieldError as e:
            found = found or e
            continue
        if path.exists():
            return path
        found = path
    assert found is not None
    return found


def _strip(el: ET.Element, counts: Counter[str]) -> None:
    """Remove, count or replace (meshes) the elements the geometry does not use."""
    if el.tag == "compiler":
        for attr in [a for a in el.attrib if a.endswith("dir")]:
            del el.attrib[attr]
    el.attrib.pop("texture", None)  # materials' textures are removed
    for child in list(el):
        if child.tag in _SECTIONS:
            counts[child.tag] += len(child)
            el.remove(child)
        elif child.tag in _ELEMENTS:
            counts[child.tag] += 1
            el.remove(child)
        elif child.tag in _QUIET:
            el.remove(child)
        elif child.tag == "mesh" and el.tag == "asset":
            placeholder = {"name": _mesh_name(child), "vertex": _TETRAHEDRON}
            if "class" in child.attrib:
                placeholder["class"] = child.attrib["class"]
            counts["mesh"] += "file" in child.attrib
            child.attrib = placeholder
            child[:] = []
        else:
            _strip(child, counts)


def _mesh_name(mesh: ET.Element) -> str:
    """A mesh's name as MuJoCo gives it: ``name``, else the file name without its folder and
    extension."""
    if "name" in mesh.attrib:
        return mesh.attrib["name"]
    return Path(mesh.attrib.get("file", "").replace("\\", "/")).stem


def _check_numbers(value: str, what: str, field: str, src: str) -> None:
    """Every number in an attribute value finite and of magnitude <= MAGNITUDE_LIMIT."""
    for token in value.split():
        try:
            x = float.fromhex(token) if _HEX.fullmatch(token) else float(token)
        except (ValueError, OverflowError):
            if _HEX.fullmatch(token):  # a hexadecimal float too large for a double
                raise FieldError(field, f"{what}: must be finite (got {token})", src) from None
            continue  # a word (hinge, true, ...), not a number
        if not math.isfinite(x):
            raise FieldError(field, f"{what}: must be finite (got {token})", src)
        if abs(x) > MAGNITUDE_LIMIT:
            raise FieldError(
                field, f"{what}: must have magnitude <= {MAGNITUDE_LIMIT:g} (got {token})", src
            )


def _expanded(
    el: ET.Element, origins: dict[int, tuple[str, int]], field: str, src: str
) -> tuple[int, int]:
    """(elements MuJoCo creates from ``el``, those of them that ``<replicate>`` creates)."""
    created, replicated = 1, 0
    for child in el:
        c, r = _expanded(child, origins, field, src)
        created, replicated = created + c, replicated + r
    if el.tag == "replicate":
        count = el.attrib.get("count", "")
        if not count.isdigit():
            where = _where(el, origins)
            raise FieldError(field, f"{where} count={count!r}: must be a whole number", src)
        created = int(count) * (created - 1)
        replicated = created
    return created, replicated


def _where(el: ET.Element, origins: dict[int, tuple[str, int]]) -> str:
    label, line = origins.get(id(el), ("?", 0))
    name = f" name={el.attrib['name']!r}" if "name" in el.attrib else ""
    return f"{label} line {line}: <{el.tag}{name}>"


def _serialize(root: ET.Element, origins: dict[int, tuple[str, int]], main: str) -> str:
    """The tree as XML, each element of the main file on its line there, so that MuJoCo's
    errors ("line 12") point into the user's file."""
    out: list[str] = []
    line = 1

    def write(el: ET.Element) -> None:
        nonlocal line
        label, target = origins.get(id(el), ("", 0))
        if label == main and target > line:
            out.append("\n" * (target - line))
            line = target
        attrs = "".join(f" {k}={quoteattr(v)}" for k, v in el.attrib.items())
        if len(el):
            out.append(f"<{el.tag}{attrs}>")
            for child in el:
                write(child)
            out.append(f"</{el.tag}>")
        else:
            out.append(f"<{el.tag}{attrs}/>")

    write(root)
    return "".join(out)


def compile_mjcf(source: MjcfSource, mujoco: Any, name: str, field: str, src: str) -> Any:
    """The MjModel of a cleaned file: MuJoCo's warnings collected (not written to
    ``MUJOCO_LOG.TXT`` in the working folder), a compile error one line."""
    previous = mujoco.get_mju_user_warning()
    warnings: list[str] = []
    mujoco.set_mju_user_warning(warnings.append)
    try:
        return mujoco.MjModel.from_xml_string(source.xml)
    except ValueError as e:  # MuJoCo's compiler errors name the element and its line
        message = " ".join(str(e).split())
        raise FieldError(field, f"MuJoCo cannot compile {name}: {message}", src) from e
    finally:
        mujoco.set_mju_user_warning(previous)


def check_compiled(mj: Any, mujoco: Any, field: str, src: str) -> None:
    """At most NAME_LIST_LIMIT joints and tendons; every frame, axis, reference angle and range
    the geometry reads finite and of magnitude <= MAGNITUDE_LIMIT (the file's numbers are, but
    MuJoCo adds some up: a body's ``pos`` inside a ``<frame>`` is the sum of the two)."""
    for what, count in (("joints", mj.njnt), ("tendons", mj.ntendon)):
        if count > NAME_LIST_LIMIT:
            raise FieldError(field, f"{count} {what} (at most {NAME_LIST_LIMIT})", src)
    obj = mujoco.mjtObj
    arrays = (
        (obj.mjOBJ_BODY, "body", "pos", mj.body_pos),
        (obj.mjOBJ_BODY, "body", "orientation", mj.body_quat),
        (obj.mjOBJ_JOINT, "joint", "pos", mj.jnt_pos),
        (obj.mjOBJ_JOINT, "joint", "axis", mj.jnt_axis),
        (obj.mjOBJ_JOINT, "joint", "ref", mj.qpos0[mj.jnt_qposadr][:, None]),
        (obj.mjOBJ_JOINT, "joint", "range", mj.jnt_range),
        (obj.mjOBJ_SITE, "site", "pos", mj.site_pos),
        (obj.mjOBJ_GEOM, "geom", "pos", mj.geom_pos),
        (obj.mjOBJ_GEOM, "geom", "size", mj.geom_size),
    )
    for kind, what, attr, values in arrays:
        values = np.asarray(values, float)
        bad = ~np.isfinite(values).all(axis=1) | (np.abs(values) > MAGNITUDE_LIMIT).any(axis=1)
        if bad.any():
            i = int(np.flatnonzero(bad)[0])
            label = mujoco.mj_id2name(mj, kind, i) or f"number {i}"
            raise FieldError(
                field,
                f"{what} {label!r}: {attr} must be finite, of magnitude <= {MAGNITUDE_LIMIT:g} "
                f"(got {values[i].tolist()})",
                src,
            )


__all__ = [
    "DEPTH_LIMIT",
    "ELEMENT_LIMIT",
    "INCLUDE_LIMIT",
    "REPLICATE_LIMIT",
    "MjcfSource",
    "check_compiled",
    "clean_mjcf",
    "compile_mjcf",
]
