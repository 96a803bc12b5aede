"""The shock-bubble interaction's initial state (tisph.ics.shock_bubble) and analysis
(tisph.analysis.shock_bubble), in numpy."""
import math

import numpy as np
import pytest

from tisph.analysis import shock_bubble as sb
from tisph.ics import shock_bubble as ics
from tisph.numerics.state import ParticleState


def pressure(state: ParticleState, materials, rho) -> np.ndarray:
    """Each particle's P from its own material's equation of state at the density ``rho``."""
    out = np.empty(state.n)
    for k, gas in enumerate(materials):
        mine = state.material == k
        out[mine] = gas.pressure(rho[mine], state.u[mine])
    return out


# -- the normal shock ----------------------------------------------------------------------------

def test_normal_shock_satisfies_rankine_hugoniot_at_mach_1_22():
    s = sb.normal_shock()
    assert s["c0"] == pytest.approx(1.0, rel=1e-15) and s["shock_speed"] == pytest.approx(1.22, rel=1e-15)
    residuals = sb.rankine_hugoniot_residuals(s["rho0"], s["P0"], s["rho"], s["P"], s["v"], s["shock_speed"],
                                              s["gamma"])
    assert max(residuals.values()) < 1e-12
    # the Mach number from the jump (Toro 2009 sec. 3.1.3, pressure ratio inverted)
    ratio = s["P"] / s["P0"]
    assert math.sqrt((ratio * 2.4 + 0.4) / 2.8) == pytest.approx(1.22, rel=1e-12)
    assert s["rho"] == pytest.approx(1.376364, rel=1e-6) and ratio == pytest.approx(1.5698, rel=1e-12)


def test_normal_shock_refuses_a_mach_number_at_or_below_one():
    with pytest.raises(ValueError, match=r"^a shock needs a Mach number > 1, got mach=1.0$"):
        sb.normal_shock(1.0)


# -- the shock-bubble initial state ---------------------------------------------------------------

@pytest.fixture(scope="module")
def bubble():
    return ics.shock_bubble_parameters(), ics.shock_bubble_initial_state(24)


def regions(state, p):
    shocked = state.x[:, 0] < p["x_shock"]
    helium = state.material == ics.HELIUM
    return shocked, ~shocked & ~helium, helium


def test_shock_bubble_geometry_and_material_ids(bubble):
    p, state = bubble
    np.testing.assert_allclose(p["box"], [9.5, 1.78])
    np.testing.assert_allclose(p["centre"], [4.0, 0.89])
    assert state.material.dtype == np.int32
    np.testing.assert_array_equal(state.material == ics.HELIUM, ics.in_bubble(state.x, p))
    assert np.all(state.material[state.x[:, 0] < p["x_shock"]] == ics.AIR)
    assert np.all((state.x >= 0) & (state.x < p["box"])), "every particle inside the periodic box"
    # symmetric about the cylinder's axis, so that periodic y images are the tube's walls
    mirrored = state.x * [1, -1] + [0, 2 * p["centre"][1]]
    key = lambda x: np.round(x, 9).tolist()  # noqa: E731
    assert sorted(map(tuple, key(mirrored))) == sorted(map(tuple, key(state.x)))


def test_shock_bubble_pressure_and_temperature_equilibrium_before_the_shock(bubble):
    p, state = bubble
    shocked, air, helium = regions(state, p)
    rho = np.select([shocked, air, helium], [p["shocked"]["rho"], 1.0, 0.182])
    P = pressure(state, p["materials"], rho)
    np.testing.assert_allclose(P[air | helium], 1.0 / 1.4, rtol=1e-14)
    np.testing.assert_allclose(P[shocked], p["shocked"]["P"], rtol=1e-14)
    assert [gas.gamma for gas in p["materials"]] == [1.4, 1.648]
    # equal temperatures: P / rho in the ratio of the gas constants, the inverse density ratio
    assert (P / rho)[helium][0] / (P / rho)[air][0] == pytest.approx(1.0 / 0.182, rel=1e-14)
    assert np.all(state.v[shocked, 0] == p["shocked"]["v"]) and np.all(state.v[shocked, 1] == 0.0)
    assert np.all(state.v[~shocked] == 0.0)


def test_shock_bubble_counts_and_lattice_densities(bubble):
    p, state = bubble
    n, (length, width) = 24, p["box"]
    shocked, air, helium = regions(state, p)
    m = state.m[0]
    assert np.all(state.m == m)
    area_air = (length - p["x_shock"]) * width - math.pi * p["radius"] ** 2
    expected = {"shocked": p["shocked"]["rho"] * p["x_shock"] * width * n * n,
                "air": area_air * n * n, "helium": 0.182 * math.pi / 4 * n * n}
    for name, mask in (("shocked", shocked), ("air", air), ("helium", helium)):
        assert np.count_nonzero(mask) == pytest.approx(expected[name], rel=0.04), name
    # each region's lattice density m / V, V from h = 2 eta V^(1/2), within a few per cent
    for mask, rho in ((shocked, p["shocked"]["rho"]), (air, 1.0), (helium, 0.182)):
        volume = (state.h[mask] / 2.4) ** 2
        np.testing.assert_allclose(m / volume, rho, rtol=0.02)
    assert p["t_hit"] == pytest.approx(0.1 / 1.22) and p["t_pass"] == pytest.approx(1.1 / 1.22)
    assert p["t_clean"] > 2.4


def test_pure_helium_variant():
    p = ics.shock_bubble_parameters(variant="pure")
    assert p["materials"][1].gamma == 5.0 / 3.0 and p["rho_helium"] == pytest.approx(0.138, abs=5e-4)
    assert set(ics.VARIANTS) == {"quirk-karni", "pure", "water"} and set(ics.LIQUIDS) == {"water"}


@pytest.mark.parametrize("n", [0, -4, float("nan"), True])
def test_bad_resolution_refused_in_one_line(n):
    with pytest.raises(ValueError, match=r"^n \(particles per unit length of the pre-shock air\) must be "
                                         r"positive, got n=.*$"):
        ics.shock_bubble_initial_state(n)


def test_unknown_variant_and_bad_box_refused_in_one_line():
    with pytest.raises(ValueError, match=r"^unknown shock-bubble variant 'argon' \(choose from quirk-karni, "
                                         r"pure, water\)$"):
        ics.shock_bubble_initial_state(8, variant="argon")
    with pytest.raises(ValueError, match=r"^the box must be wider than the cylinder"):
        ics.shock_bubble_parameters(width=0.9)
    with pytest.raises(ValueError, match=r"^the shock must start inside the box"):
        ics.shock_bubble_parameters(gap=4.0)


# -- published velocities and interfaces ---------------------------------------------------------

def test_published_velocities_in_sound_speeds():
    table = sb.published_in_sound_speeds()
    assert table["V_ui"]["measured"] == pytest.approx(170.0 / 344.0)
    assert table["V_di"]["computed"] == pytest.approx(146.0 / 344.0)
    assert table["V_uf"]["computed"] is None
    # the incident shock's measured speed is the Mach number's to the experiment's 10 %
    assert table["V_s"]["measured"] == pytest.approx(sb.SHOCK_MACH, rel=0.1)
    assert sb.time_unit() == pytest.approx(0.05 / 344.0)


def test_interface_positions_on_a_constructed_state():
    # helium on the axis between x = 2 and 3, a helium particle off the axis further out, air around
    x = np.array([[2.0, 1.0], [2.5, 1.01], [3.0, 0.99], [1.0, 1.0], [3.6, 1.0], [4.0, 1.5], [1.5, 1.4]])
    material = np.array([1, 1, 1, 0, 0, 1, 1])
    assert sb.interface_positions(x, material, axis_y=1.0, half_width=0.05) == (2.0, 3.0)
    assert sb.interface_positions(x, material, axis_y=1.0, half_width=0.6) == (1.5, 4.0)
    up, down = sb.interface_positions(x, material, axis_y=0.2, half_width=0.05)
    assert math.isnan(up) and math.isnan(down)
    with pytest.raises(ValueError, match="half_width must be positive"):
        sb.interface_positions(x, material, axis_y=1.0, half_width=0.0)


def test_interfaces_of_the_initial_state_and_fitted_velocity(bubble):
    p, state = bubble
    up, down = sb.interface_positions(state.x, state.material, axis_y=p["centre"][1], half_width=0.1)
    spacing = 1.0 / (24 * math.sqrt(0.182))
    assert up == pytest.approx(p["centre"][0] - 0.5, abs=spacing)
    assert down == pytest.approx(p["centre"][0] + 0.5, abs=spacing)
    t = np.linspace(0.0, 1.0, 11)
    assert sb.fit_velocity(t, 0.3 + 0.52 * t) == pytest.approx(0.52, rel=1e-12)
    assert sb.fit_velocity(t, np.where(t < 0.5, 0.0, t), window=(0.5, 1.0)) == pytest.approx(1.0)
    assert math.isnan(sb.fit_velocity(t, t, window=(0.0, 0.01)))
