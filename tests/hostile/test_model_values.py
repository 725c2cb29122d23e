"""Smaller items of issue 19: CSV cells are plain decimal numbers, a polynomial spring is
checked between its knots, and a masked array's hidden NaN is invalid input."""

import numpy as np
import pytest

from forcedist import make_solver
from forcedist.errors import FieldError
from forcedist.models import get_model, load_toml
from forcedist.problem import Request, Status
from forcedist.springs import PiecewiseSpring

HAND = """name = "table-hand"
joints = ["mcp", "pip"]
tendons = ["flexor", "extensor", "pip_flexor"]
coupling = [[0.008, 0.006], [-0.008, -0.006], [0.0, 0.005]]
f_min = 5.0
f_max = 80.0
[springs.default]
law = "quadratic"
k0 = 1000.0
c = 4.0e6
[springs.pip_flexor]
law = "table"
file = "cal.csv"
"""


def _table_model(folder, cells: str):
    (folder / "cal.csv").write_text(cells)
    (folder / "hand.toml").write_text(HAND)
    return folder / "hand.toml"


@pytest.mark.parametrize("cell", ["1_0", " 1e1_0", "١٢"])
def test_csv_cells_are_plain_decimal_numbers(cell, tmp_path):
    with pytest.raises(FieldError, match="two decimal numbers") as err:
        load_toml(_table_model(tmp_path, f"h,f\n0,0\n0.001,{cell}\n0.002,30\n"))
    assert err.value.field == "springs.pip_flexor.file"


def test_csv_with_exponents_and_signs_loads(tmp_path):
    model = load_toml(_table_model(tmp_path, "h,f\n0,0\n1.0e-3,+4.5\n.002,1E1\n"))
    assert model.springs[2].breaks.tolist() == [0.0, 4.5, 10.0]


def test_a_polynomial_that_dips_between_its_knots_is_refused():
    # f'(h) = 1e6 ((h - 5e-4)^2 - 2e-4^2): positive at every knot (spacing 1e-3 m), negative
    # on (3e-4, 7e-4)
    coefficients = [0.0, 0.21, -500.0, 1e6 / 3]
    with pytest.raises(ValueError, match="strictly increasing"):
        PiecewiseSpring.from_polynomial(coefficients, 0.128)
    # the same law shifted up by 0.05 N/m everywhere is increasing, and accepted
    PiecewiseSpring.from_polynomial([0.0, 0.26, -500.0, 1e6 / 3], 0.128)


def test_a_masked_nan_is_invalid_input():
    model = get_model("awiwi-index")
    tau = np.ma.masked_invalid([0.1, np.nan, 0.0, 0.0])
    result = make_solver("realtime", model).run(Request(tau_des=tau, K_des=np.eye(4)))
    assert result.status == Status.INVALID_INPUT
    assert result.error.startswith("tau: must be finite")
