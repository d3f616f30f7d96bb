"""Compaction relations in closed form (Appendix 2)."""

import numpy as np
import pytest
from scipy.integrate import quad

from femhotspot import HMX
from femhotspot import compaction as cmp

C = HMX.compaction
RHO0 = HMX.solid.rhos0


@pytest.mark.parametrize("pe", [1e-6, 1e-3, 0.01, 0.02, 0.029, 0.0299])
def test_B_closed_form_matches_quadrature(pe):
    ref, err = quad(lambda s: cmp.h(s, C.kap), 0.0, pe, epsabs=1e-15, epsrel=1e-13)
    assert np.isclose(cmp.h_integral(pe, C.kap), ref, rtol=1e-10, atol=1e-16)
    assert np.isclose(cmp.B(pe, C, RHO0), C.sigma0 / RHO0 * ref, rtol=1e-10, atol=1e-14)


@pytest.mark.parametrize("pe", [1e-4, 0.005, 0.015, 0.025, 0.0295])
def test_dB_dphie_is_sigma0_over_rhos0_h(pe):
    d = 1e-7
    fd = (cmp.B(pe + d, C, RHO0) - cmp.B(pe - d, C, RHO0)) / (2 * d)
    assert np.isclose(fd, C.sigma0 / RHO0 * cmp.h(pe, C.kap), rtol=1e-6)
    assert np.isclose(cmp.dB_dphie(pe, C, RHO0), fd, rtol=1e-6)


@pytest.mark.parametrize("pe", [1e-4, 0.01, 0.025])
def test_dh_matches_finite_difference(pe):
    d = 1e-8
    fd = (cmp.h(pe + d, C.kap) - cmp.h(pe - d, C.kap)) / (2 * d)
    assert np.isclose(cmp.dh(pe, C.kap), fd, rtol=1e-6)


def test_h_vanishes_at_zero_and_is_positive():
    assert cmp.h(0.0, C.kap) == 0.0
    pe = np.linspace(1e-6, C.kap * 0.999, 100)
    assert np.all(cmp.h(pe, C.kap) > 0)
    assert np.all(np.diff(cmp.h(pe, C.kap)) > 0)


def test_f_yield_and_max_fraction():
    assert np.isclose(cmp.f(C.fp, C), C.fp)
    phiy = cmp.yield_fraction(0.81, C)
    assert np.isclose(cmp.f(phiy, C), 0.81)
    assert np.isclose(phiy, 0.8248, atol=1e-4)  # MODEL.md section 5
    assert np.isclose(cmp.max_fraction(C), 0.99983, atol=1e-5)  # MODEL.md section 2


def test_beta_formula():
    b = cmp.beta(2000.0, 0.9, 0.01, C, RHO0)
    assert np.isclose(b, C.sigma0 * (2000 / RHO0) * 0.9 * cmp.h(0.01, C.kap))
