"""Shared fixtures: the report's gliders and flights."""

import matplotlib
import pytest
from hypothesis import settings

import glider_helpers as gh

matplotlib.use("Agg")

#: Table 4.1 of the report: (C_D [kg/m], C_L [kg/m]) -> printed
#: (theta_eq [rad], V_eq [m/s], period [s]).
TABLE_4_1 = {
    (0.155, 5.746): (-0.02697, 25.80, 11.689),
    (0.04, 1.48): (-0.02702, 50.83, 23.032),
    (0.009, 0.1): (-0.08976, 195.20, 88.809),
    (1.15, 1.74): (-0.58401, 42.83, 23.913),
}


@pytest.fixture(scope="session")
def glider():
    """The report's chosen glider (case 2: C_D = 0.04, C_L = 1.48 kg/m)."""
    return gh.Glider()


@pytest.fixture(scope="session")
def flight_4_4_reference(glider):
    """The converged Section 4.4 flight (V0 = 5 m/s, theta0 = -0.2 rad, 2000 s)."""
    return gh.reference(glider, 5.0, -0.2, 2000.0)


# Property tests are reproducible: the same examples on every machine and run, no database.
settings.register_profile("glider", derandomize=True, database=None, deadline=None,
                          print_blob=True)
settings.load_profile("glider")
