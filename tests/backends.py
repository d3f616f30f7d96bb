"""Helpers of the backend agreement tests (tests/test_kernel.py, tests/test_gas_kernel.py).

The two backends run the same operations in the same order on the same jitable
formulas, so they differ by round-off, amplified by the case; the numpy step is rerun
with the piston speed changed in its last bit (2e-16 relative), and the backends must
differ by no more than 10 times that, plus 1e-12 of the field's range.
"""

from __future__ import annotations

import numpy as np

from femhotspot.transient import piston_history, solve_piston


def both(up, **kw):
    """(numpy, numba, numpy with the piston speed changed in its last bit)."""
    a = solve_piston(up, **kw, backend="numpy")
    b = solve_piston(up, **kw, backend="numba")
    h = piston_history(up)
    c = solve_piston(lambda t: h(t) * (1.0 + 2.0 ** -52), **kw, backend="numpy")
    assert a.info["backend"] == "numpy" and b.info["backend"] == "numba"
    return a, b, c


def agree(a, b, c, name):
    """Field ``name`` of the backends a, b within 10 times the last-bit rerun c's
    difference from a, plus 1e-12 of its range (NaN entries left out)."""
    A, B, C = (np.asarray(getattr(r, name)) for r in (a, b, c))
    scale = float(np.nanmax(np.abs(A)))
    diff, ulp = float(np.nanmax(np.abs(A - B))), float(np.nanmax(np.abs(A - C)))
    assert diff <= 10.0 * ulp + 1e-12 * scale, (name, diff / scale, ulp / scale)
