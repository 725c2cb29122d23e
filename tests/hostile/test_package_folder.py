"""Writing a C package into an existing folder (issue 19, D7, D8, D9, D14): nothing planted in
the folder is run or written through, a write cut short is one line, and the prefix and the
folder name are checked."""

import os
import resource
import stat
import subprocess
import sys

import pytest

from forcedist.cli import main
from forcedist.codegen import package, timing
from forcedist.errors import FieldError, UsageError
from forcedist.exported import build_export
from forcedist.exported.options import RealtimeOptions
from forcedist.formulations.base import StiffnessOptions

LIST = "forcedist-files.txt"  # the package's list of its files, by its documented name
TOUCH = "all run clean:\n\ttouch {mark}\n"


@pytest.fixture(scope="module")
def functions(index):
    return build_export(index, "realtime", StiffnessOptions(), RealtimeOptions())


def write(functions, out, prefix="fd"):
    fns = (
        functions
        if prefix == "fd"
        else build_export(
            functions.model, "realtime", StiffnessOptions(), RealtimeOptions(), prefix
        )
    )
    return package.write(fns, "realtime", out, prefix, "awiwi-index", vectors=2)


def codegen(*args, cwd, preexec_fn=None, env=None):
    return subprocess.run(
        [sys.executable, "-m", "forcedist", "codegen", *args],
        capture_output=True,
        text=True,
        cwd=cwd,
        timeout=600,
        preexec_fn=preexec_fn,
        env=env,
    )


@pytest.mark.parametrize("name", ["GNUmakefile", "makefile"])
def test_a_planted_makefile_is_refused_and_never_run(tmp_path, name):
    """make prefers GNUmakefile and makefile to the Makefile written beside them: `codegen
    --check` ran the planted one and reported success. Now the folder is refused, one line,
    and the planted file is left as it was."""
    out = tmp_path / "pkg"
    out.mkdir()
    planted = out / name
    planted.write_text(TOUCH.format(mark=tmp_path / "PWNED"))
    done = codegen("--out", str(out), "--check", cwd=tmp_path)
    assert done.returncode == 2, done.stdout + done.stderr
    assert done.stderr.count("\n") == 1 and repr(name) in done.stderr, done.stderr
    assert not (tmp_path / "PWNED").exists()
    assert sorted(os.listdir(out)) == [name]
    assert planted.read_text() == TOUCH.format(mark=tmp_path / "PWNED")


def test_the_cache_build_runs_only_the_package_makefile(functions, tmp_path):
    """The timing build in a (cached) package folder: make -f Makefile, never a GNUmakefile
    that appeared beside it."""
    pkg = write(functions, tmp_path / "pkg")
    (pkg.directory / "GNUmakefile").write_text(TOUCH.format(mark=tmp_path / "PWNED"))
    timing._make(pkg, "clean")
    assert not (tmp_path / "PWNED").exists()


def _fifo(path):
    os.mkfifo(path)


@pytest.mark.parametrize(
    ("name", "make"),
    [
        ("notes.txt", lambda p: p.write_text("mine")),
        ("example", os.mkdir),  # a build output's name, but a folder
        ("fd.o", _fifo),  # a build output's name, but a FIFO
        ("x\nforcedist codegen: ok", lambda p: p.write_text("")),
        ("GNUmakefile", lambda p: p.write_text("all:\n")),
    ],
    ids=["file", "folder", "fifo", "newline", "forged-list"],
)
def test_entries_forcedist_did_not_write_are_refused(functions, tmp_path, name, make):
    """Anything but a package's files and build outputs is refused before a file is written,
    named (quoted: one line) in the message; a file list cannot vouch for a foreign name."""
    out = tmp_path / "pkg"
    out.mkdir()
    make(out / name)
    if name == "GNUmakefile":
        (out / LIST).write_text("forcedist package, prefix fd\nGNUmakefile\n")
    before = sorted(os.listdir(out))
    with pytest.raises(UsageError) as err:
        write(functions, out)
    assert "\n" not in str(err.value) and repr(name) in str(err.value)
    assert sorted(os.listdir(out)) == before


def test_an_earlier_package_and_its_build_outputs_are_replaced(functions, tmp_path):
    """Over an earlier package (another prefix): its files and its build outputs are removed
    (a build output that is a link: the link, not its target), the new package is exactly its
    files."""
    out = tmp_path / "pkg"
    write(functions, out)
    outside = tmp_path / "outside"
    outside.write_text("keep")
    for built in ("fd.o", "libfd.a", "example", "libfd.so", "library.sha256"):
        (out / built).write_text("stale")
    (out / "timing").symlink_to(outside)
    (out / ".fd_casadi.c.0123abcd.tmp").write_text("a killed writer's")
    write(functions, out, prefix="ab")
    assert sorted(os.listdir(out)) == package.package_files("ab")
    assert (out / LIST).read_text().startswith("forcedist package, prefix ab\n")
    assert outside.read_text() == "keep"
    write(functions, out, prefix="ab")  # and again over itself
    assert sorted(os.listdir(out)) == package.package_files("ab")


def test_links_in_the_folder_are_replaced_never_written_through(functions, tmp_path):
    """Symbolic links named as the package's files pointed the writes elsewhere (their targets
    overwritten, a dangling link's target created). Now each link is replaced by the file."""
    out = tmp_path / "pkg"
    out.mkdir()
    names = ["README.md", "test_vectors.txt", "fd_casadi.c", "Makefile", LIST]
    targets = {}
    for name in names:
        targets[name] = tmp_path / f"target-{name}"
        targets[name].write_text("keep")
        (out / name).symlink_to(targets[name])
    dangling = tmp_path / "created-through-a-link"
    (out / "fd.c").symlink_to(dangling)
    write(functions, out)
    assert all(t.read_text() == "keep" for t in targets.values())
    assert not dangling.exists()
    for name in [*names, "fd.c"]:
        assert stat.S_ISREG(os.lstat(out / name).st_mode), name
    assert "fd_solve" in (out / "fd_casadi.c").read_text() + (out / "fd.c").read_text()


def _small_files():
    resource.setrlimit(resource.RLIMIT_FSIZE, (2000, 2000))


@pytest.mark.parametrize("command", ["codegen", "cache"])
def test_casadi_output_cut_short_is_one_line(tmp_path, command):
    """CasADi writes its C file without reporting a failed write: a full disk (here a file size
    limit of 2 kB, before the file's first function) gave a truncated file and a "no CasADi
    function definition found" traceback. Now one line, exit 2, for codegen and for the
    compiled cache (whose created folder is private)."""
    env = {**os.environ, "FORCEDIST_CACHE": str(tmp_path / "cache")}
    if command == "codegen":
        done = codegen("--out", str(tmp_path / "pkg"), cwd=tmp_path, preexec_fn=_small_files)
    else:
        requests = tmp_path / "requests.jsonl"
        requests.write_text(
            '{"tau": [0.1, 0.0, 0.0, 0.0], "K_des": [[1, 0, 0, 0], [0, 1, 0, 0], '
            "[0, 0, 1, 0], [0, 0, 0, 1]]}\n"
        )
        done = subprocess.run(
            [sys.executable, "-m", "forcedist", "solve", "-s", "c:realtime", "-i", str(requests)],
            capture_output=True,
            text=True,
            timeout=600,
            preexec_fn=_small_files,
            env=env,
        )
    assert done.returncode == 2, done.stderr
    assert done.stderr.count("\n") == 1 and "fd_casadi.c was cut short" in done.stderr
    assert done.stdout == ""
    if command == "cache":
        assert stat.S_IMODE(os.stat(tmp_path / "cache" / "c").st_mode) == 0o700


@pytest.mark.parametrize("prefix", ["main", "timing", "math"])
def test_reserved_prefixes_are_refused(tmp_path, capsys, prefix):
    """--prefix main or timing wrote main.c twice (a link error); math.h would shadow the
    standard header on the CMake build's include path."""
    out = tmp_path / "pkg"
    assert main(["codegen", "--prefix", prefix, "--out", str(out)]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and f"prefix: {prefix!r} is reserved" in err, err
    assert not out.exists()
    with pytest.raises(FieldError, match="reserved"):
        package.check_prefix(prefix)


def test_an_empty_out_is_refused(tmp_path, monkeypatch, capsys):
    """--out "" wrote the package into the working folder."""
    monkeypatch.chdir(tmp_path)
    assert main(["codegen", "--out", ""]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "--out must name a folder" in err
    assert os.listdir(tmp_path) == []
