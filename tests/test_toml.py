"""User models from TOML: the loader and its errors."""

import textwrap

import numpy as np
import pytest
from scipy.interpolate import PchipInterpolator

from forcedist import get_model, make_solver
from forcedist.errors import FieldError, UsageError
from forcedist.sampling import random_requests

GOOD = """
name = "two-joint"
joints = ["mcp", "pip"]
tendons = ["flexor", "extensor", "pip_flexor"]
coupling = [[0.008, 0.006], [-0.008, -0.006], [0.0, 0.005]]
f_min = 5.0
f_max = [100.0, 100.0, 80.0]

[springs.default]
law = "quadratic"
k0 = 1000.0
c = 4.0e6

[springs.extensor]
law = "polynomial"
coefficients = [0.0, 1500.0, 3.0e6]
h_max = 0.01

[springs.pip_flexor]
law = "table"
file = "pip.csv"
"""


def _write(tmp_path, text, csv="h,f\n0,0\n0.002,18\n0.004,52\n0.006,100\n0.008,160\n"):
    (tmp_path / "pip.csv").write_text(csv)
    path = tmp_path / "hand.toml"
    path.write_text(textwrap.dedent(text))
    return path


def test_loads_all_three_laws_and_solves(tmp_path):
    model = get_model(_write(tmp_path, GOOD))
    assert (model.n, model.m, model.kernel_dim) == (2, 3, 1)
    np.testing.assert_array_equal(model.f_max, [100.0, 100.0, 80.0])
    f = np.array([30.0, 40.0, 20.0])
    K = model.evaluate(f)[2]
    P = np.array([[0.008, 0.006], [-0.008, -0.006], [0.0, 0.005]])
    k_quadratic = np.sqrt(1000.0**2 + 16e6 * 30.0)
    k_poly = np.sqrt(1500.0**2 + 12e6 * 40.0)  # f = 1500 h + 3e6 h^2
    h, f_data = np.array([0, 0.002, 0.004, 0.006, 0.008]), np.array([0, 18, 52, 100, 160])
    k_at_points = PchipInterpolator(h, f_data).derivative()(h)
    k_table = PchipInterpolator(f_data, k_at_points)(20.0)
    assert k_at_points[1] < k_table < k_at_points[2]
    np.testing.assert_allclose(K, P.T @ np.diag([k_quadratic, k_poly, k_table]) @ P, rtol=1e-6)
    result = make_solver("ipopt", model).run(random_requests(model, 1, seed=2)[0])
    assert result.status == "solved" and result.metrics.tau_error < 1e-9


@pytest.mark.parametrize(
    ("change", "field"),
    [
        (
            ("coupling = [[0.008, 0.006], [-0.008, -0.006], [0.0, 0.005]]", "coupling = [[1, 2]]"),
            "coupling",
        ),
        (
            (
                "coupling = [[0.008, 0.006], [-0.008, -0.006], [0.0, 0.005]]",
                'coupling = [[0.008, "x"], [-0.008, -0.006], [0.0, 0.005]]',
            ),
            "coupling",
        ),
        (("f_min = 5.0", "f_min = 500.0"), "f_max"),
        (("f_min = 5.0", "f_min = [1, 2]"), "f_min"),
        (('joints = ["mcp", "pip"]', 'joints = ["mcp", "mcp"]'), "joints"),
        (('law = "polynomial"', 'law = "cubic"'), "springs.extensor.law"),
        (
            ("coefficients = [0.0, 1500.0, 3.0e6]", "coefficients = [0.0, -1500.0, 3.0e6]"),
            "springs.extensor",
        ),
        (('file = "pip.csv"', 'file = "missing.csv"'), "springs.pip_flexor.file"),
        (("[springs.extensor]", "[springs.nonexistent]"), "springs.nonexistent"),
        (('name = "two-joint"', 'name = "two-joint"\ncolour = "red"'), "colour"),
    ],
)
def test_bad_files_name_the_field(tmp_path, change, field):
    text = GOOD.replace(*change)
    assert text != GOOD
    with pytest.raises(FieldError) as err:
        get_model(_write(tmp_path, text))
    assert err.value.field == field
    assert str(tmp_path / "hand.toml") in str(err.value)


def test_bad_table_rows_and_bad_toml(tmp_path):
    with pytest.raises(FieldError, match=r"springs\.pip_flexor\.file: every row"):
        get_model(_write(tmp_path, GOOD, csv="h,f\n0,0\n0.002\n"))
    with pytest.raises(FieldError, match="h and f must both be strictly increasing"):
        get_model(_write(tmp_path, GOOD, csv="0,0\n0.002,18\n0.004,10\n"))
    with pytest.raises(FieldError, match="not valid TOML"):
        get_model(_write(tmp_path, "joints = ["))


def test_unknown_model_name():
    with pytest.raises(UsageError, match=r"unknown model 'nope'.*awiwi-index"):
        get_model("nope")
