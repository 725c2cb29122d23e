"""Writes the eight calibration tables t1.csv .. t8.csv of ``hand.toml`` (129 points each).

Stand-ins for a spring test bench's output, not measured data: each tendon's progressive spring
is f(h) = k0 h + c h^2 + d h^3 with per-tendon spreads of about 10%, sampled at 129 elongations
in [0, 6.5] mm and rounded to 0.1 mN, as a calibration rig would log them.
Run from this folder: ``python make_tables.py``.
"""

import numpy as np

H_MAX = 0.0065  # m: f(H_MAX) is above every f_max of hand.toml
for i in range(8):
    k0 = 1000.0 * (0.9 + 0.025 * i)
    c = 4.0e6 * (1.1 - 0.03 * i)
    d = 2.0e8 * (i % 3)
    h = np.linspace(0.0, H_MAX, 129)
    f = np.round(k0 * h + c * h**2 + d * h**3, 4)
    rows = "\n".join(f"{a:.7f},{b:.4f}" for a, b in zip(h, f, strict=True))
    with open(f"t{i + 1}.csv", "w") as out:
        out.write(f"h_m,f_N\n{rows}\n")
