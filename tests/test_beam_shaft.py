"""The beam shaft (gearbox_mbs/beam_shaft.py): node layout, section properties, and the
eigenfrequencies of Exudyn's linearized beam against closed-form Timoshenko values
(docs/checks.md, "Beam shaft eigenfrequencies")."""

import math

import numpy as np
import pytest
import scipy.linalg

from gearbox_mbs.beam_shaft import (
    ShaftGeometry,
    add_beam_shaft,
    circular_section,
    cowper_shear_coefficient,
    element_diameters,
    node_layout,
    shaft_layout,
    torsional_stiffness_nm_rad,
)
from gearbox_mbs.exudyn_import import exu

E, NU, RHO = 206e9, 0.3, 7850.0
G = E / (2 * (1 + NU))
D, L = 0.030, 0.25  # the preset's intermediate shaft: 30 mm, 250 mm between the bearings


def timoshenko_pinned_hz(mode, length_m, diameter_m):
    """Bending eigenfrequency (Hz) of a uniform pinned-pinned Timoshenko beam: the lower root
    of the frequency equation for w = W sin(k x), psi = Psi cos(k x), k = n pi / L
    (Han, Benaroya & Wei 1999, Eq. for the simply supported Timoshenko beam):
    (kGA k^2 - rho A w^2)(EI k^2 + kGA - rho I w^2) - (kGA k)^2 = 0."""
    s = circular_section(diameter_m, E, NU, RHO)
    kga, ei = s.stiffness[1], s.stiffness[4]
    rho_a, rho_i = s.mass_per_length_kg_m, s.inertia[1]
    k = mode * math.pi / length_m
    a = rho_a * rho_i
    b = -(rho_a * (ei * k**2 + kga) + rho_i * kga * k**2)
    c = kga * ei * k**4
    w2 = (-b - math.sqrt(b * b - 4 * a * c)) / (2 * a)
    return math.sqrt(w2) / (2 * math.pi)


def euler_bernoulli_pinned_hz(mode, length_m, diameter_m):
    """Bending eigenfrequency (Hz) of a pinned-pinned Euler-Bernoulli beam, (n pi / L)^2
    sqrt(EI / rho A) / (2 pi): no shear, no rotary inertia."""
    s = circular_section(diameter_m, E, NU, RHO)
    return (mode * math.pi / length_m) ** 2 * math.sqrt(s.stiffness[4] / s.mass_per_length_kg_m) / (2 * math.pi)


def torsion_free_free_hz(mode, length_m):
    """Torsional eigenfrequency (Hz) of a free-free uniform shaft, n / (2 L) sqrt(G / rho)."""
    return mode / (2 * length_m) * math.sqrt(G / RHO)


def pinned_modes(elements, length_m=L, diameter_m=D):
    """(frequencies Hz, kind per mode: "bending", "torsion" or "axial") of the beam shaft on
    ideal pins at both ends (lateral displacements held, one end held axially; spin and
    tilts free), from Exudyn's linearized mass and stiffness."""
    geometry = ShaftGeometry(length_m, (diameter_m,), (), (0.0, length_m), elements)
    SC = exu.SystemContainer()
    mbs = SC.AddSystem()
    shaft = add_beam_shaft(mbs, geometry, E, NU, RHO)
    mbs.Assemble()
    mass, stiffness, _ = mbs.ComputeLinearizedSystem()
    a, b = (mbs.GetNodeODE2Index(n) for n in shaft.seat_nodes)
    held = [a, a + 1, a + 2, b + 1, b + 2]
    keep = np.setdiff1d(np.arange(len(mass)), held)
    m, k = mass[np.ix_(keep, keep)], stiffness[np.ix_(keep, keep)]
    w2, vectors = scipy.linalg.eigh(k, m)
    component = keep % 6  # node coordinates ux, uy, uz, spin, tilt y, tilt z
    kinds = []
    for v in vectors.T:
        energy = v * (m @ v)  # each coordinate's share of the modal mass
        share = {
            "axial": energy[component == 0].sum(),
            "bending": energy[np.isin(component, (1, 2, 4, 5))].sum(),
            "torsion": energy[component == 3].sum(),
        }
        kinds.append(max(share, key=share.get))
    return np.sqrt(np.abs(w2)) / (2 * math.pi), kinds


def first_of(kind, frequencies, kinds, skip_rigid=True):
    """The lowest elastic frequency (Hz) of the given kind (the spin is a 0 Hz torsion mode)."""
    return next(f for f, k in zip(frequencies, kinds) if k == kind and (not skip_rigid or f > 1.0))


def nth_bending(n, frequencies, kinds):
    """The n-th bending frequency (Hz), counting each degenerate pair (y and z) once."""
    bending = [f for f, k in zip(frequencies, kinds) if k == "bending"]
    return bending[2 * (n - 1)]


def test_node_layout_puts_nodes_at_every_fixed_position_and_counts_the_elements():
    fixed = [0.085, 0.164, 0.0, 0.25]
    for elements in (3, 4, 8, 13, 40):
        x, index = node_layout(0.25, fixed, elements)
        assert len(x) == elements + 1
        assert np.all(np.diff(x) > 0)
        np.testing.assert_allclose(x[index], fixed, rtol=0, atol=1e-15)
    # The segments 85, 79 and 86 mm share 8 elements as 3, 2, 3 (shares 2.72, 2.53, 2.75):
    # each gets its floor and the two largest remainders one more.
    x, _ = node_layout(0.25, fixed, 8)
    counts = [np.count_nonzero((x > a) & (x <= b)) for a, b in ((0, 0.085), (0.085, 0.164), (0.164, 0.25))]
    assert counts == [3, 2, 3]


def test_node_layout_refuses_too_few_elements_and_positions_off_the_shaft():
    with pytest.raises(ValueError, match="elements = 2: allowed at least 3"):
        node_layout(0.25, [0.1, 0.2], 2)
    with pytest.raises(ValueError, match="fixed_positions_m"):
        node_layout(0.25, [0.3], 4)


def test_stepped_diameters_follow_the_element_midpoints():
    geometry = ShaftGeometry(0.25, (0.025, 0.03, 0.04), (0.06,), (0.0, 0.25), 10, step_positions_m=(0.1, 0.2))
    x, gears, seats, couplings, d = shaft_layout(geometry)
    assert len(couplings) == 0
    middle = 0.5 * (x[1:] + x[:-1])
    np.testing.assert_array_equal(d, np.where(middle < 0.1, 0.025, np.where(middle < 0.2, 0.03, 0.04)))
    assert x[gears[0]] == pytest.approx(0.06) and list(x[seats]) == [0.0, 0.25]
    np.testing.assert_array_equal(element_diameters([0.0, 0.1, 0.2], (), (0.03,)), [0.03, 0.03])


def test_section_properties_of_a_solid_circle():
    # By hand for d = 30 mm: A = 7.0686e-4 m^2, I = 3.9761e-8 m^4; Cowper's kappa(0.3) = 0.8864.
    s = circular_section(D, E, NU, RHO)
    assert s.area_m2 == pytest.approx(7.0686e-4, rel=1e-4)
    assert s.second_moment_m4 == pytest.approx(3.9761e-8, rel=1e-4)
    assert cowper_shear_coefficient(0.3) == pytest.approx(7.8 / 8.8, rel=1e-12)
    kga = s.shear_coefficient * G * s.area_m2
    i = s.second_moment_m4
    np.testing.assert_allclose(s.stiffness, [E * s.area_m2, kga, kga, G * 2 * i, E * i, E * i], rtol=1e-14)
    np.testing.assert_allclose(s.inertia, [RHO * 2 * i, RHO * i, RHO * i], rtol=1e-14)
    # Torsion in series over a step: 1/k = l1/(G J1) + l2/(G J2).
    x, d = np.array([0.0, 0.05, 0.1]), np.array([0.03, 0.04])
    j = math.pi * d**4 / 32
    expected = 1 / (0.05 / (G * j[0]) + 0.03 / (G * j[1]))
    assert torsional_stiffness_nm_rad(x, d, G, 0.0, 0.08) == pytest.approx(expected, rel=1e-12)


def test_bending_and_torsion_eigenfrequencies_match_timoshenko_within_1_percent():
    # docs/checks.md "Beam shaft eigenfrequencies": 16 elements of the 30 x 250 mm shaft on
    # ideal pins. 1 %: the tolerance; the measured errors are 0.47 % (bending, the
    # elements' O(h^2) discretization error) and 0.16 % (torsion).
    f, kinds = pinned_modes(16)
    assert first_of("bending", f, kinds) == pytest.approx(timoshenko_pinned_hz(1, L, D), rel=0.01)
    assert first_of("torsion", f, kinds) == pytest.approx(torsion_free_free_hz(1, L), rel=0.01)
    # The bending pair is degenerate (y and z): the round section has no preferred plane.
    bending = [x for x, k in zip(f, kinds) if k == "bending"]
    assert bending[1] == pytest.approx(bending[0], rel=1e-9)


def test_the_beam_carries_shear_and_rotary_inertia():
    # At 32 elements the second bending mode is 0.45 % above Timoshenko's and 5.8 % below
    # Euler-Bernoulli's (d / L = 0.12): the beam is the Timoshenko one, not the classical one.
    f, kinds = pinned_modes(32)
    second = nth_bending(2, f, kinds)
    timoshenko, classical = timoshenko_pinned_hz(2, L, D), euler_bernoulli_pinned_hz(2, L, D)
    assert abs(second / timoshenko - 1) < 0.01
    assert abs(second / classical - 1) > 3 * abs(second / timoshenko - 1)


def test_eigenfrequency_error_falls_as_elements_grow():
    # docs/checks.md "Beam shaft eigenfrequencies", convergence table: second order, the error
    # falls about fourfold per doubling; asserted: it falls at least threefold.
    errors = []
    for elements in (4, 8, 16, 32):
        f, kinds = pinned_modes(elements)
        errors.append(
            (
                first_of("bending", f, kinds) / timoshenko_pinned_hz(1, L, D) - 1,
                first_of("torsion", f, kinds) / torsion_free_free_hz(1, L) - 1,
            )
        )
    errors = np.abs(np.array(errors))
    assert np.all(errors[:-1] > 3.0 * errors[1:])


def pinned_static_deflection(elements, a_m, force_n=1000.0):
    """Deflection (m) at s = a_m of the beam shaft on ideal pins (the ends held laterally, one
    end axially and in spin) under a lateral point load there, from Exudyn's linearized
    stiffness: K u = F."""
    geometry = ShaftGeometry(L, (D,), (a_m,), (0.0, L), elements)
    SC = exu.SystemContainer()
    mbs = SC.AddSystem()
    shaft = add_beam_shaft(mbs, geometry, E, NU, RHO)
    mbs.Assemble()
    _, stiffness, _ = mbs.ComputeLinearizedSystem()
    a, b = (mbs.GetNodeODE2Index(n) for n in shaft.seat_nodes)
    keep = np.setdiff1d(np.arange(len(stiffness)), [a, a + 1, a + 2, a + 3, b + 1, b + 2])
    load = np.zeros(len(stiffness))
    at = mbs.GetNodeODE2Index(shaft.gear_nodes[0]) + 2
    load[at] = force_n
    u = np.zeros(len(stiffness))
    u[keep] = np.linalg.solve(stiffness[np.ix_(keep, keep)], load[keep])
    return u[at]


def test_static_deflection_under_a_point_load_matches_timoshenko():
    # docs/checks.md "Beam shaft eigenfrequencies" (static deflection): a simply supported beam
    # under F at a (b = L - a): F a^2 b^2 / (3 E I L) (Roark, simply supported, intermediate
    # load) plus the shear deflection F a b / (kappa G A L). 1 kN at the preset pinion's
    # 85 mm: 33.15 um. The flexible start rests on this (gearbox_flexible.static_deflections).
    # 1 %: as the eigenfrequencies; measured -1.55 %, -0.46 %, -0.10 % at 8, 16, 32 elements,
    # second order: asserted, at least threefold smaller per doubling.
    s = circular_section(D, E, NU, RHO)
    a, b = 0.085, L - 0.085
    closed = 1000.0 * a**2 * b**2 / (3 * s.stiffness[4] * L) + 1000.0 * a * b / (s.stiffness[1] * L)
    errors = [abs(pinned_static_deflection(n, a) / closed - 1) for n in (8, 16, 32)]
    assert errors[1] < 0.01
    assert errors[0] > 3 * errors[1] > 9 * errors[2]
