"""Hostile MJCF files (issue 19: D1, D2, D3, D4, D6 and the smaller MJCF items; issue 21 item
3): no file outside the model's folder is opened, the compile is bounded, non-finite or huge
numbers are refused by element and attribute, and what the distribution does not use (muscles,
keyframes, sensors, ...) does not block loading. Each refusal is one line naming the problem,
exit status 2, through ``forcedist models``."""

from __future__ import annotations

import os
import re
import threading
import time
from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path

import mujoco
import numpy as np
import pytest

from forcedist.cli import main
from forcedist.errors import FieldError
from forcedist.models import load_toml
from forcedist.models.mjcf import load_mjcf
from forcedist.models.mjcf_source import DEPTH_LIMIT, ELEMENT_LIMIT, REPLICATE_LIMIT
from forcedist.validate import NAME_LIST_LIMIT, TEXT_FILE_LIMIT

#: a one-joint hand: a spatial tendon from the world over the link, and a fixed one
HAND = """<mujoco model="hand">
  {top}
  <worldbody>
    <site name="w" pos="0 0 -0.01"/>
    <body name="link" pos="{pos}" quat="1 0 0 0">
      <joint name="{joint}" axis="0 1 0" range="-1 1" ref="0"/>
      <geom name="bone" size="0.01"/>
      <site name="s" pos="0.01 0 0"/>
      {body}
    </body>
  </worldbody>
  <tendon>
    <spatial name="t"><site site="w"/><site site="s"/></spatial>
    <fixed name="f"><joint joint="{joint}" coef="-0.01"/></fixed>
    {tendon}
  </tendon>
  {extra}
</mujoco>
"""

TOML = """mjcf = "hand.xml"
f_min = 5.0
f_max = 100.0
{lines}
[springs.default]
law = "quadratic"
k0 = 1000.0
c = 4.0e6
"""


def _hand(**parts: str) -> str:
    fill = {"top": "", "body": "", "tendon": "", "extra": "", "pos": "0 0 0.01", "joint": "j"}
    return HAND.format(**(fill | parts))


def _files(folder: Path, xml: str, toml_lines: str = "") -> Path:
    folder.mkdir(exist_ok=True)
    (folder / "hand.xml").write_text(xml)
    path = folder / "hand.toml"
    path.write_text(TOML.format(lines=toml_lines))
    return path


def _refused(folder: Path, xml: str, message: str, capsys, field: str = "mjcf") -> str:
    """The model is refused with a FieldError on ``field`` whose one-line message contains
    ``message``, and ``forcedist models`` says so in one line, exit 2."""
    path = _files(folder, xml)
    with pytest.raises(FieldError) as err:
        load_toml(path)
    text = str(err.value)
    assert err.value.field == field and message in text and "\n" not in text, text
    assert main(["models", "--model", str(path)]) == 2
    lines = capsys.readouterr().err.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("forcedist models: error: "), lines
    assert message in lines[0]
    return text


@contextmanager
def _watched_fifo(path: Path) -> Iterator[list[bool]]:
    """A FIFO at ``path``; the list yielded becomes ``[True]`` once anything opens it for
    reading (a writer's non-blocking open succeeds only then; it closes at once, so the reader
    reads an empty file instead of blocking forever)."""
    os.mkfifo(path)
    opened: list[bool] = []
    stop = threading.Event()

    def watch() -> None:
        while not stop.is_set():
            try:
                fd = os.open(path, os.O_WRONLY | os.O_NONBLOCK)
            except OSError:  # ENXIO: no reader
                time.sleep(0.001)
                continue
            opened[:] = [True]
            os.close(fd)

    thread = threading.Thread(target=watch, daemon=True)
    thread.start()
    try:
        yield opened
    finally:
        stop.set()
        thread.join()


# -- D1: nothing outside the model's folder is opened ------------------------------------------

CUBE = ("fileright", "fileleft", "fileup", "filedown", "filefront", "fileback")


def _texture(attr: str, target: str) -> str:
    return f'<asset><texture name="sky" type="skybox" {attr}="{target}"/></asset>'


def _mesh(target: str, compiler: str = "") -> dict[str, str]:
    return {
        "top": f"{compiler}<asset><mesh name='palm' file='{target}'/></asset>",
        "body": '<geom type="mesh" mesh="palm" contype="0" conaffinity="0"/>',
    }


#: (the parts of the hand, given the FIFO's absolute path and its folder), what is ignored
OPENERS = {
    **{
        f"texture-{attr}": (lambda fifo, _d, a=attr: {"extra": _texture(a, fifo)}, "1 texture")
        for attr in ("file", *CUBE)
    },
    "texture-all-six": (
        lambda fifo, _d: {
            "extra": "<asset><texture name='c' type='cube' "
            + " ".join(f"{a}='{fifo}'" for a in CUBE)
            + "/></asset>"
        },
        "1 texture",
    ),
    "compiler-texturedir": (
        lambda _f, d: {
            "top": f"<compiler texturedir='{d}'/>",
            "extra": _texture("file", "pipe.png"),
        },
        "1 texture",
    ),
    "compiler-meshdir": (lambda _f, d: _mesh("pipe.stl", f"<compiler meshdir='{d}'/>"), "1 mesh"),
    "compiler-assetdir": (lambda _f, d: _mesh("pipe.stl", f"<compiler assetdir='{d}'/>"), "1 mesh"),
    "mesh-absolute": (lambda fifo, _d: _mesh(fifo), "1 mesh"),
    "mesh-dotdot": (lambda _f, _d: _mesh("../outside/pipe.stl"), "1 mesh"),
    "mesh-symlink": (lambda _f, _d: _mesh("link.stl"), "1 mesh"),
}


@pytest.mark.parametrize("case", list(OPENERS))
def test_no_file_that_the_model_names_is_opened(case, tmp_path, capsys):
    """Textures (every file attribute of them, and texturedir) are left out, meshes become
    placeholders (meshdir, assetdir, absolute, .., symbolic links): the hand loads, says what
    it ignored, and the FIFO outside its folder is never opened."""
    outside = tmp_path / "outside"
    outside.mkdir()
    model = tmp_path / "model"
    model.mkdir()
    parts, ignored = OPENERS[case]
    fifo = outside / ("pipe.stl" if "mesh" in ignored else "pipe.png")  # MuJoCo reads by type
    (model / "link.stl").symlink_to(fifo)
    with _watched_fifo(fifo) as opened:
        path = _files(model, _hand(**parts(str(fifo), str(outside))))
        try:
            loaded: object = load_toml(path)
        except FieldError as e:  # MuJoCo read an empty file; whether it opened it comes first
            loaded = e
    assert not opened, "MuJoCo opened the FIFO"
    assert not isinstance(loaded, FieldError), str(loaded)
    assert main(["models", "--model", str(path)]) == 0
    assert f"ignored: {ignored}" in capsys.readouterr().out


@pytest.mark.parametrize(
    ("part", "message"),
    [
        (
            "<asset><hfield name='h' file='{fifo}' size='1 1 1 1'/></asset>",
            "<hfield name='h'> file=",
        ),
        ("<asset><model name='m' file='{fifo}'/></asset>", "<model name='m'> file="),
        ("<asset><hfield name='h' filenew='{fifo}' size='1 1 1 1'/></asset>", "filenew="),
        ("<include file='{fifo}'/>", "<include> file="),
    ],
)
def test_other_file_attributes_are_refused_by_element(part, message, tmp_path):
    """What is not left out and names a file (any attribute named file...) is refused before
    MuJoCo sees it, naming the element and its line, and the file is not opened."""
    xml = tmp_path / "hand.xml"
    with _watched_fifo(tmp_path / "pipe") as opened:
        xml.write_text(_hand(extra=part.format(fifo=tmp_path / "pipe")))
        with pytest.raises(FieldError, match=re.escape(message)) as err:
            load_mjcf(xml)
    assert not opened
    assert "hand.xml line 17" in str(err.value)


TENDONS = '<mujoco><tendon><fixed name="g"><joint joint="j" coef="0.02"/></fixed></tendon></mujoco>'


def test_an_included_file_inside_the_folder_is_read(tmp_path):
    """A hand split over files (MuJoCo's published models are) loads; includes are spliced
    before MuJoCo sees the model, relative to the main file's folder."""
    (tmp_path / "parts").mkdir()
    (tmp_path / "parts" / "tendons.xml").write_text(TENDONS)
    (tmp_path / "parts" / "more.xml").write_text(
        '<mujoco><include file="parts/tendons.xml"/></mujoco>'
    )
    model = load_toml(_files(tmp_path, _hand(extra='<include file="parts/more.xml"/>')))
    assert model.tendons == ("t", "f", "g")


@pytest.mark.parametrize("beside_main", [True, False])
def test_includes_resolve_as_mujoco_resolves_them(beside_main, tmp_path):
    """An included file may have MuJoCo's ``<mujocoinclude>`` root; a name inside an included
    file is looked up in the main file's folder first, then in the including file's (MuJoCo's
    rule, checked against MuJoCo compiling the same files itself)."""
    import mujoco

    (tmp_path / "parts").mkdir()
    (tmp_path / "parts" / "more.xml").write_text(
        '<mujocoinclude><include file="tendons.xml"/></mujocoinclude>'
    )
    beside = TENDONS.replace('name="g"', 'name="beside"')
    (tmp_path / "parts" / "tendons.xml").write_text(beside)
    if beside_main:
        (tmp_path / "tendons.xml").write_text(TENDONS)
    model = load_toml(_files(tmp_path, _hand(extra='<include file="parts/more.xml"/>')))
    mj = mujoco.MjModel.from_xml_path(str(tmp_path / "hand.xml"))
    names = tuple(mujoco.mj_id2name(mj, mujoco.mjtObj.mjOBJ_TENDON, i) for i in range(mj.ntendon))
    assert model.tendons == names == ("t", "f", "g" if beside_main else "beside")


def test_the_main_file_must_have_a_mujoco_root(tmp_path, capsys):
    xml = _hand().replace("<mujoco", "<mujocoinclude", 1).replace("</mujoco>", "</mujocoinclude>")
    _refused(tmp_path, xml, "the root element is <mujocoinclude>, not <mujoco>", capsys)


def test_a_fallback_include_outside_the_folder_is_refused(tmp_path, capsys):
    """Neither lookup may leave the model's folder: the including file's folder is not a way
    out."""
    (tmp_path / "outside").mkdir()
    (tmp_path / "outside" / "tendons.xml").write_text(TENDONS)
    model = tmp_path / "model"
    (model / "parts").mkdir(parents=True)
    (model / "parts" / "more.xml").write_text(
        '<mujocoinclude><include file="../../outside/tendons.xml"/></mujocoinclude>'
    )
    _refused(model, _hand(extra='<include file="parts/more.xml"/>'), "is outside", capsys)


@pytest.mark.parametrize(
    ("name", "loads"), [("../shared/tendons.xml", True), ("../../tendons.xml", False)]
)
def test_includes_may_reach_the_toml_models_folder_not_beyond(name, loads, tmp_path):
    """A package's MJCF in a subfolder includes shared files beside it (MyoSuite's layout):
    the TOML model's folder bounds what may be read, not the MJCF file's."""
    package = tmp_path / "package"
    for folder in ("hands", "shared"):
        (package / folder).mkdir(parents=True)
    (package / "shared" / "tendons.xml").write_text(TENDONS)
    (tmp_path / "tendons.xml").write_text(TENDONS)
    (package / "hands" / "hand.xml").write_text(_hand(extra=f'<include file="{name}"/>'))
    path = package / "hand.toml"
    path.write_text(TOML.format(lines="").replace('"hand.xml"', '"hands/hand.xml"'))
    if loads:
        assert load_toml(path).tendons == ("t", "f", "g")
    else:
        with pytest.raises(FieldError, match="is outside the model file's folder"):
            load_toml(path)


@pytest.mark.parametrize(
    ("name", "message"),
    [
        ("../outside/tendons.xml", "is outside the model file's folder"),
        ("{outside}/tendons.xml", "must be a relative path inside the model file's folder"),
        ("link.xml", "is outside the model file's folder"),  # a symbolic link out
        ("pipe.xml", "is not a regular file"),  # a FIFO: refused without blocking
        ("hand.xml", "included twice"),
        ("empty.xml", "not valid XML"),
        ("other.xml", "the root element is <robot>"),
    ],
)
def test_an_include_that_leaves_the_folder_is_refused(name, message, tmp_path, capsys):
    outside = tmp_path / "outside"
    outside.mkdir()
    (outside / "tendons.xml").write_text(TENDONS)
    model = tmp_path / "model"
    model.mkdir()
    (model / "link.xml").symlink_to(outside / "tendons.xml")
    os.mkfifo(model / "pipe.xml")
    (model / "empty.xml").write_text("")
    (model / "other.xml").write_text("<robot/>")
    xml = _hand(extra=f'<include file="{name.format(outside=outside)}"/>')
    _refused(model, xml, message, capsys)


@pytest.mark.parametrize(
    "doctype",
    [
        '<!DOCTYPE mujoco [<!ENTITY secret SYSTEM "file:///etc/passwd">]>',
        '<!DOCTYPE mujoco [<!ENTITY a "aaaaaaaaaa"><!ENTITY b "&a;&a;&a;&a;&a;&a;&a;&a;">]>',
        '<!DOCTYPE mujoco SYSTEM "/etc/passwd">',
    ],
)
def test_doctype_and_entities_are_refused(doctype, tmp_path, capsys):
    _refused(tmp_path, doctype + "\n" + _hand(), "DOCTYPE and entity declarations", capsys)


#: comments as published files have them: ``--`` inside (XML 1.0 refuses it, MuJoCo does not),
#: ``--->``, markup inside, and over several lines
COMMENTS = (
    "<!-- ---------- tendons -- routing ---------- -->",
    '<!-- <include file="../outside.xml"/> <body name="x"> --->',
    "<!--\n  two lines\n-->",
)


def test_comments_are_read_as_mujoco_reads_them(tmp_path):
    """A file whose comments MuJoCo accepts loads, to the same model as without them; what a
    comment holds is not read (no include followed); line numbers stay the file's."""
    plain = load_toml(_files(tmp_path / "plain", _hand()))
    xml = _hand(top="\n".join(COMMENTS), body=COMMENTS[0], tendon=COMMENTS[1])
    mujoco.MjModel.from_xml_string(xml)  # MuJoCo's own parser takes the file
    commented = load_toml(_files(tmp_path / "commented", xml))
    assert commented.tendons == plain.tendons and commented.joints == plain.joints
    q = np.full(plain.n, 0.3)
    np.testing.assert_array_equal(commented.P(q), plain.P(q))
    refused = _hand(top="\n".join(COMMENTS), extra="<asset><hfield name='h' file='x.png'/></asset>")
    with pytest.raises(FieldError, match=r"hand\.xml line 21\b"):  # 17 + the 4 line breaks
        load_mjcf(_files(tmp_path / "refused", refused).parent / "hand.xml")


# -- D2, D6: the compile is bounded ------------------------------------------------------------


def _nested_replicates(depth: int, count: int) -> str:
    inner = '<site pos="0 0 0"/>'
    for _ in range(depth):
        inner = f'<replicate count="{count}" offset="0.001 0 0">{inner}</replicate>'
    return inner


def _siblings(n: int, joint: bool) -> str:
    return "".join(
        f'<body name="b{i}"><joint name="q{i}"/><geom size="0.01"/></body>'
        if joint
        else f'<site name="x{i}"/>'
        for i in range(n)
    )


BOUNDS = {
    # the issue's 1.3 kB file: > 90 s and > 2 GB before
    "replicate-nested": (
        {"body": _nested_replicates(3, 1000)},
        f"<replicate> would create 1000000000 elements (at most {REPLICATE_LIMIT})",
    ),
    "replicate-wide": (
        {"body": _nested_replicates(1, 2 * REPLICATE_LIMIT)},
        f"<replicate> would create {2 * REPLICATE_LIMIT} elements",
    ),
    "elements": ({"body": _siblings(ELEMENT_LIMIT, False)}, f"elements (at most {ELEMENT_LIMIT})"),
    "joints": (
        {"extra": "", "body": _siblings(NAME_LIST_LIMIT, True)},
        f"{NAME_LIST_LIMIT + 1} joints (at most {NAME_LIST_LIMIT})",
    ),
    "tendons": (
        {
            "tendon": "".join(
                f'<fixed name="g{i}"><joint joint="j" coef="0.01"/></fixed>'
                for i in range(NAME_LIST_LIMIT)
            )
        },
        f"{NAME_LIST_LIMIT + 2} tendons (at most {NAME_LIST_LIMIT})",
    ),
    "depth": (
        {"body": "<frame>" * DEPTH_LIMIT + "</frame>" * DEPTH_LIMIT},
        f"nested deeper than {DEPTH_LIMIT}",
    ),
}


@pytest.mark.parametrize("case", list(BOUNDS))
def test_the_compile_is_bounded(case, tmp_path, capsys):
    parts, message = BOUNDS[case]
    _refused(tmp_path, _hand(**parts), message, capsys)


def test_a_file_larger_than_the_text_limit_is_not_read(tmp_path):
    """As for a TOML file, also when the MJCF file is loaded on its own."""
    xml = tmp_path / "hand.xml"
    xml.write_text(_hand(body="<!--" + "x" * TEXT_FILE_LIMIT + "-->"))
    with pytest.raises(FieldError, match=f"is larger than {TEXT_FILE_LIMIT} bytes"):
        load_mjcf(xml)


# -- D3, D4: numbers ---------------------------------------------------------------------------

VALUES = {
    "body-pos-nan": ({"pos": "nan 0 0.01"}, "<body name='link'> pos: must be finite (got nan)"),
    "body-pos-huge": ({"pos": "1e308 0 0"}, "<body name='link'> pos: must have magnitude <= 1e+12"),
    "body-pos-hex": ({"pos": "0x1p1023 0 0"}, "<body name='link'> pos: must have magnitude"),
    "body-pos-hex-inf": ({"pos": "0x1p99999 0 0"}, "<body name='link'> pos: must be finite"),
    "site-pos-inf": (
        {"body": '<site name="v" pos="0 -inf 0"/>'},
        "<site name='v'> pos: must be finite (got -inf)",
    ),
    "quat-nan": ({"body": '<body name="b" quat="nan 0 0 1"/>'}, "<body name='b'> quat: must be"),
    "quat-huge": ({"body": '<body name="b" quat="1e308 1 0 0"/>'}, "<body name='b'> quat: must"),
    "euler-inf": ({"body": '<body name="b" euler="0 inf 0"/>'}, "<body name='b'> euler: must"),
    "axis-nan": ({"body": '<body name="b"><joint name="k" axis="nan 0 1"/></body>'}, "axis:"),
    "axis-huge": ({"body": '<body name="b"><joint name="k" axis="1e308 0 0"/></body>'}, "axis:"),
    "ref-nan": ({"body": '<body name="b"><joint name="k" ref="nan"/></body>'}, "ref: must be"),
    "ref-huge": ({"body": '<body name="b"><joint name="k" ref="1e308"/></body>'}, "ref: must"),
    "range-nan": (
        {"body": '<body name="b"><joint name="k" range="nan 1"/></body>'},
        "<joint name='k'> range: must be finite",
    ),
    "coef-nan": (
        {"tendon": '<fixed name="g"><joint joint="j" coef="nan"/></fixed>'},
        "<joint> coef: must be finite",
    ),
    "coef-huge": (
        {"tendon": '<fixed name="g"><joint joint="j" coef="1e13"/></fixed>'},
        "<joint> coef: must have magnitude <= 1e+12",
    ),
    "coef-inf": (
        {"tendon": '<fixed name="g"><joint joint="j" coef="inf"/></fixed>'},
        "<joint> coef: must be finite",
    ),
    # each number within the limit, their sum (a frame's and its body's pos) not
    "frame-sum": (
        {"body": '<frame pos="1e12 0 0"><body name="far" pos="1e12 0 0"/></frame>'},
        "body 'far': pos must be finite, of magnitude <= 1e+12 (got [2000000000000.0, 0.0, 0.0])",
    ),
}


@pytest.mark.parametrize("case", list(VALUES))
def test_non_finite_and_huge_numbers_are_refused_by_element(case, tmp_path, capsys):
    """Not a LinAlgError traceback (exit 1), and a reference angle of 1e308 or NaN never
    becomes q_nominal."""
    parts, message = VALUES[case]
    _refused(tmp_path, _hand(**parts), message, capsys)


def test_a_name_that_is_a_number_word_is_a_name(tmp_path):
    """``nan`` and ``inf`` as names are names, not numbers."""
    xml = _hand(
        body='<site name="inf" pos="0 0 0.02"/>',
        tendon='<spatial name="nan"><site site="w"/><site site="inf"/></spatial>',
    )
    model = load_toml(_files(tmp_path, xml))
    assert model.tendons == ("t", "f", "nan")


def test_coinciding_sites_are_refused_at_q_nominal(tmp_path, capsys):
    """A spatial tendon whose two sites coincide at the reference position has no moment arm
    there (sqrt at 0): one line, not a NaN in P."""
    xml = _hand(
        body='<site name="z" pos="0 0 -0.02"/>',
        tendon='<spatial name="zero"><site site="w"/><site site="z"/></spatial>',
    )
    _refused(tmp_path, xml, "tendon 'zero' has no moment arm at q_nominal", capsys)


def test_routing_via_points_of_zero_length_are_refused(tmp_path, capsys):
    path = tmp_path / "routed.toml"
    path.write_text(
        'joints = ["mcp"]\ntendons = ["flexor", "extensor"]\nf_min = 5.0\nf_max = 100.0\n'
        "[routing.flexor]\nmcp = { via = [[0.01, 0.3], [0.01, 0.3]] }\n"
        "[routing.extensor]\nmcp = -0.01\n"
        '[springs.default]\nlaw = "quadratic"\nk0 = 1000.0\nc = 4.0e6\n'
    )
    with pytest.raises(FieldError, match="tendon 'flexor' has no moment arm") as err:
        load_toml(path)
    assert err.value.field == "routing.flexor"
    assert main(["models", "--model", str(path)]) == 2
    assert len(capsys.readouterr().err.strip().splitlines()) == 1


# -- the smaller items -------------------------------------------------------------------------


@pytest.mark.parametrize(("joint", "message"), [("a..b", "'a..b'"), ("_j", "'_j'")])
def test_mjcf_names_follow_the_toml_name_rule(joint, message, tmp_path, capsys):
    _refused(tmp_path, _hand(joint=joint), f"joint name {message}", capsys)


def test_a_compile_error_is_one_line_naming_the_line_of_the_users_file(tmp_path, capsys):
    """MuJoCo's two-line error, joined; the line is the user's, though sensors and cameras
    before it are left out of what MuJoCo compiles."""
    body = (
        "<camera name='c'/>\n<light name='l'/>\n"
        "<body name='massless'><joint name='k'/></body>"  # line 11 of the file
    )
    text = _refused(tmp_path, _hand(body=body), "larger than mjMINVAL", capsys)
    assert "Element name 'massless'" in text and "line 11" in text, text


# -- issue 21 item 3: what the distribution does not use does not block loading --------------

UNUSED = """
  <actuator>
    <muscle name="slack_muscle" tendon="slack"/>
    <motor name="m" joint="j"/>
  </actuator>
  <sensor><jointpos joint="j"/></sensor>
  <keyframe><key qpos="1 2 3"/></keyframe>
  <contact><exclude body1="world" body2="link"/></contact>
  <equality><joint joint1="j"/></equality>
"""


def test_muscles_keyframes_sensors_and_the_like_are_ignored_and_said(tmp_path, capsys):
    """A muscle on a tendon of constant length (MuJoCo cannot compute its length range), a
    keyframe of the wrong size, a sensor, a contact exclude, an equality, a camera and a light:
    the hand loads, and ``forcedist models`` says what it ignored."""
    xml = _hand(
        body="<camera name='c'/><light name='l'/>",
        tendon='<fixed name="slack"><joint joint="j" coef="0"/></fixed>',
        extra=UNUSED,
    )
    path = _files(tmp_path, xml, 'tendons = ["t", "f"]')
    assert load_toml(path).tendons == ("t", "f")
    assert main(["models", "--model", str(path)]) == 0
    assert (
        "ignored: 2 actuators, 1 sensor, 1 keyframe, 1 contact pair or exclude, 1 equality "
        "constraint, 1 camera, 1 light" in capsys.readouterr().out
    )


@pytest.mark.parametrize(
    "parts",
    [
        {"extra": '<keyframe><key qpos="nan"/></keyframe>'},  # left out, so never compiled
        {  # compiled: MuJoCo warns of a singular inertia matrix (two hinges on one axis)
            "body": '<joint name="k" axis="0 1 0"/>',
            "tendon": '<fixed name="g"><joint joint="k" coef="0.01"/></fixed>',
        },
    ],
    ids=["keyframe-nan", "singular-inertia"],
)
def test_mujoco_writes_no_log_into_the_working_folder(parts, tmp_path, monkeypatch):
    """MuJoCo's warnings went to MUJOCO_LOG.TXT in the working folder."""
    path = _files(tmp_path / "model", _hand(**parts))
    work = tmp_path / "work"
    work.mkdir()
    monkeypatch.chdir(work)
    load_toml(path)
    assert not list(work.iterdir())
