"""The compiled-library cache: atomic publication under a race, stale temporary folders
removed, keyed on the compiler, checked before loading (issue 10, item 4)."""

import os
import subprocess
import sys
import textwrap

import pytest

from forcedist.codegen import build
from forcedist.errors import UsageError
from forcedist.exported.options import RealtimeOptions
from forcedist.formulations.base import StiffnessOptions

RACER = textwrap.dedent(
    """
    import sys
    from forcedist import get_model
    from forcedist.codegen.build import CompiledLibrary, compiled_package
    from forcedist.exported.options import RealtimeOptions
    from forcedist.formulations.base import StiffnessOptions
    model = get_model("awiwi-index")
    pkg = compiled_package(model, "realtime", StiffnessOptions(), RealtimeOptions())
    CompiledLibrary(pkg)
    print(pkg.directory)
    """
)


def test_racers_share_one_package_and_leave_no_temporaries(tmp_path):
    env = {**os.environ, "FORCEDIST_CACHE": str(tmp_path)}
    procs = [
        subprocess.Popen([sys.executable, "-c", RACER], env=env, stdout=subprocess.PIPE, text=True)
        for _ in range(3)
    ]
    outs = [p.communicate(timeout=600)[0].strip() for p in procs]
    assert [p.returncode for p in procs] == [0, 0, 0]
    assert len(set(outs)) == 1
    assert sorted(x.name for x in (tmp_path / "c").iterdir()) == [os.path.basename(outs[0])]


def test_stale_temporaries_removed_and_corruption_rebuilt(tmp_path, monkeypatch, index):
    monkeypatch.setenv("FORCEDIST_CACHE", str(tmp_path))
    root = tmp_path / "c"
    root.mkdir()
    dead = root / "gen-999999999-abc"  # no such process
    dead.mkdir()
    (dead / "fd.c").write_text("half")
    mine = root / f"gen-{os.getpid()}-live"  # a live process: kept
    mine.mkdir()
    pkg = build.compiled_package(index, "realtime", StiffnessOptions(), RealtimeOptions())
    assert not dead.exists() and mine.exists()
    lib = pkg.directory / "libfd.so"
    lib.write_bytes(lib.read_bytes()[:1000])  # truncated
    with pytest.raises(UsageError, match="does not match its recorded hash"):
        build.CompiledLibrary(pkg)
    again = build.compiled_package(index, "realtime", StiffnessOptions(), RealtimeOptions())
    assert again.directory == pkg.directory
    build.CompiledLibrary(again)  # rebuilt, verified, loaded


def test_packages_unused_for_a_month_are_removed(tmp_path, monkeypatch, index):
    """A build removes the packages not used for UNUSED_S; a package used now is kept (its
    folder's time is set at each use), so is one used within the month."""
    monkeypatch.setenv("FORCEDIST_CACHE", str(tmp_path))
    used = build.compiled_package(index, "realtime", StiffnessOptions(), RealtimeOptions())
    root = tmp_path / "c"
    old, recent = root / "awiwi-index-realtime-0123456789abcdef", root / "awiwi-index-gradient-1"
    for folder, days in ((old, 31), (recent, 29), (used.directory, 40)):
        folder.mkdir(exist_ok=True)
        t = folder.stat().st_mtime - days * 86400
        os.utime(folder, (t, t))
    again = build.compiled_package(index, "realtime", StiffnessOptions(), RealtimeOptions())
    assert again.directory == used.directory  # a hit: used now
    assert old.exists()  # a hit builds nothing, so nothing is removed
    build.compiled_package(index, "realtime", StiffnessOptions(), RealtimeOptions(max_iter=41))
    assert not old.exists() and recent.exists() and used.directory.exists()


def test_key_changes_with_the_compiler(tmp_path, monkeypatch, index):
    monkeypatch.setenv("FORCEDIST_CACHE", str(tmp_path))
    a = build.compiled_package(index, "realtime", StiffnessOptions(), RealtimeOptions())
    monkeypatch.setattr(build, "compiler_identity", lambda cc: "another compiler 1.0")
    b = build.compiled_package(index, "realtime", StiffnessOptions(), RealtimeOptions())
    assert a.directory != b.directory
