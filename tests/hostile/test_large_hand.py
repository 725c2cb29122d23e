"""D6 (issue 19, the TOML and atlas part): a 40-joint, 80-tendon hand (inside the file limits)
would make vertex enumeration visit C(80, 40) 2^40 bound patterns; `models --check` reports
without the stiffness ranges and says why, `atlas` refuses in one line (exit 2)."""

import pytest

from forcedist.atlas.ranges import too_many_vertices
from forcedist.cli import main

N, M = 40, 80


@pytest.fixture
def large_hand(tmp_path):
    """Antagonistic pairs per joint, each flexor also on the next joint: a hand that can
    work (a torque-free pretension exists)."""
    rows = []
    for j in range(N):
        flexor, extensor = [0.0] * N, [0.0] * N
        flexor[j], extensor[j] = 0.01, -0.01
        if j + 1 < N:
            flexor[j + 1] = 0.002
        rows += [flexor, extensor]
    joints = ", ".join(f'"j{j}"' for j in range(N))
    tendons = ", ".join(f'"t{i}"' for i in range(M))
    path = tmp_path / "hand.toml"
    path.write_text(
        f'name = "large"\njoints = [{joints}]\ntendons = [{tendons}]\ncoupling = {rows}\n'
        'f_min = 5.0\nf_max = 100.0\n[springs.default]\nlaw = "quadratic"\nk0 = 1000.0\n'
        "c = 4.0e6\n"
    )
    return path


def test_check_reports_without_enumerating(large_hand, tmp_path, capfd):
    assert main(["models", "--check", str(large_hand), "--out", str(tmp_path / "k.png")]) == 0
    out = capfd.readouterr().out
    assert f"warning: no stiffness ranges at zero torque: {too_many_vertices(M, N)}" in out


def test_atlas_refuses_in_one_line(large_hand, tmp_path, capfd):
    out = tmp_path / "atlas"
    assert main(["atlas", "--model", str(large_hand), "--out", str(out)]) == 2
    lines = capfd.readouterr().err.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("forcedist atlas: error: large: "), lines
    assert "bound patterns" in lines[0]
    assert not out.exists()


def test_the_limit_admits_the_built_in_hands():
    assert too_many_vertices(8, 4) is None  # 1120 patterns (awiwi-index)
    assert too_many_vertices(16, 4) is not None
