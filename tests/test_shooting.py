"""Periodic orbits by shooting and pseudo-arclength continuation (gearbox_mbs.shooting) on the
independent single-mesh impact oscillator (gearbox_mbs.references.impact_oscillator, Kahraman &
Singh 1990's form): the linear branch against its closed form, Liouville's determinant on every
branch, the folds of the softening jump and the unstable branch between them against brute-force
sweeps (docs/checks.md, "Periodic orbits")."""

import math

import numpy as np
import pytest

from gearbox_mbs import shooting
from gearbox_mbs.references.impact_oscillator import ImpactOscillator

OSC = ImpactOscillator()


def _linear_start(omega):
    """(x, dx/dtau) at tau = 0 on the in-contact branch: x = 1 + F_m + A cos(tau - phi)."""
    a = OSC.linear_amplitude(omega)
    phi = math.atan2(2 * OSC.zeta * omega, 1 - omega**2)
    return np.array([1 + OSC.mean_force + a * math.cos(phi), a * math.sin(phi)])


def _rms(point):
    return float(np.std(OSC.flow(point.x, point.lam, samples=128)[3]))


def test_the_in_contact_branch_is_the_closed_form_and_stable():
    # Above the resonance (1.5 .. 1.3) the teeth stay in contact: the orbit is the linear
    # response, RMS A / sqrt(2), and its two multipliers have modulus exp(-2 pi zeta / Omega)
    # (a complex pair of the damped linear oscillator over one forcing period).
    points, bifurcations, error = shooting.continue_orbits(
        OSC.periodicity, _linear_start(1.5) * 1.01, 1.5, 1.3, 0.05, scale=np.ones(2), lam_scale=1.0
    )
    assert error is None and not bifurcations and len(points) >= 3
    for p in points:
        assert _rms(p) == pytest.approx(OSC.linear_amplitude(p.lam) / math.sqrt(2), rel=1e-6)
        assert np.abs(p.multipliers) == pytest.approx([math.exp(-2 * math.pi * OSC.zeta / p.lam)] * 2, rel=1e-6)
        assert p.stable


@pytest.mark.slow
def test_the_softening_jump_folds_and_its_unstable_branch():
    # From Omega = 0.55 upwards on the low (in-contact) branch: the branch turns back at a fold
    # (the up-sweep's jump), runs unstable to a second fold at a lower Omega (the down-sweep's
    # jump), then stable again on the separating branch. Measured: folds at 0.7480 and 0.4509.
    # Continued to 0.76, just past the upper fold (the branch's last point is at 0.81): the
    # points are those of a run to 0.9 up to there (the stop only ends the loop); the two
    # points beyond, which no assertion reads, took 7 of its 45 s (measured, loaded machine).
    points, bifurcations, error = shooting.continue_orbits(
        OSC.periodicity, _linear_start(0.55), 0.55, 0.76, 0.05, scale=np.ones(2), lam_scale=1.0, max_points=120
    )
    assert error is None
    folds = sorted(b.lam for b in bifurcations if b.kind == "fold")
    assert len(folds) == 2
    low, high_fold = folds
    assert 0.44 < low < 0.46 and 0.74 < high_fold < 0.76
    # Liouville: det(monodromy) = exp(-4 pi zeta / Omega) on every branch, unstable included.
    for p in points:
        assert abs(np.prod(p.multipliers)) == pytest.approx(math.exp(-4 * math.pi * OSC.zeta / p.lam), rel=1e-6)
    # Between the folds the middle branch has one real multiplier above 1 (a saddle).
    first, second = (next(b.index for b in bifurcations if b.kind == "fold" and b.lam == f) for f in (high_fold, low))
    middle = points[first + 1 : second + 1]
    assert middle and all(not p.stable for p in middle)
    assert all(shooting.multiplier_counts(p.multipliers)[0] == 1 for p in middle)

    # Brute force (60 forcing periods per step, from the previous step's state, the last 40
    # recorded): the up sweep jumps between the steps that bracket the upper fold, the down
    # sweep at the lower one; the settled states, corrected by Newton, are stable orbits whose
    # RMS is the brute force's within 1 % (the continuation's stable branches). 20 periods
    # settle: transients fall by exp(-2 pi zeta / Omega) <= 0.67 a period, e^-8 over 20;
    # measured against 150 periods, every step's RMS within 2e-5 and the same jumps.
    def sweep(values, y):
        out, states = {}, {}
        for w in values:
            out[w], y = OSC.steady_rms(y, w, periods=60)
            states[w] = y
        return out, states

    # Up from 0.62 on the low branch, down from 0.62 on the high one (the continued orbit
    # nearest 0.62 on its last, stable, segment): each sweep crosses its own fold only.
    up_grid = np.round(np.arange(0.62, 0.79, 0.02), 2)
    down_grid = np.round(np.arange(0.62, 0.41, -0.02), 2)
    high = min((p for p in points[second + 1 :] if p.stable), key=lambda p: abs(p.lam - 0.62))
    up, up_states = sweep(up_grid, _linear_start(up_grid[0]))
    down, down_states = sweep(down_grid, shooting.newton(OSC.periodicity, high.x, 0.62)[0])
    up_jump = max(up_grid[1:], key=lambda w: up[w] / up[round(w - 0.02, 2)])
    down_jump = max(down_grid[1:], key=lambda w: down[round(w + 0.02, 2)] / down[w])
    assert up_jump - 0.02 < high_fold < up_jump
    # The down sweep leaves the high branch at or above the lower fold (measured at 0.44, the
    # first step below it; near the fold the high orbit's basin is narrow, and a 0.02 step from
    # the last state may miss it), never below it, where the high branch does not exist.
    assert low < down_jump + 0.02 + 1e-9
    for w, rms, states in (
        (0.7, up, up_states),
        (0.66, up, up_states),
        (0.6, down, down_states),
        (0.5, down, down_states),
    ):
        x, _, _, mu, _ = shooting.newton(OSC.periodicity, states[w], w)
        assert max(abs(mu)) < 1.0
        assert float(np.std(OSC.flow(x, w, samples=128)[3])) == pytest.approx(rms[w], rel=0.01)
