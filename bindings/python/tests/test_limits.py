"""open_loop(max_velocity=..., max_acceleration=...): temporal coupling (docs/MODEL.md §11)
keeps the limits and the path of the unlimited rollout, only later."""

import numpy as np
import pytest

import dmpkit


def reach():
    T = np.linspace(0.0, 1.0, 1001)
    s = T**3 * (10 - 15 * T + 6 * T**2)
    Y = np.stack([s, 0.5 - 0.8 * s + 0.2 * np.sin(np.pi * s)], axis=1)
    d = dmpkit.DiscreteDMP(2, n_basis=30)
    d.imitate(T, Y)
    return d


def path_distance(a, b):
    """Largest distance of a point of `a` to the polyline through the points of `b`."""
    p0, p1 = b[:-1], b[1:]
    seg = p1 - p0
    len2 = np.maximum((seg**2).sum(axis=1), 1e-300)
    worst = 0.0
    for p in a[::5]:
        u = np.clip(((p - p0) * seg).sum(axis=1) / len2, 0.0, 1.0)
        worst = max(worst, np.min(np.linalg.norm(p0 + u[:, None] * seg - p, axis=1)))
    return worst


def test_limits_are_kept_on_the_same_path():
    d = reach()
    T0, Y0, V0, A0 = d.open_loop(duration=1.5, derivatives=True)
    vmax = 0.5 * np.abs(V0).max(axis=0)
    amax = 0.5 * np.abs(A0).max(axis=0)
    T, Y, V, A = d.open_loop(duration=1.5, derivatives=True, max_velocity=vmax, max_acceleration=amax)
    # the Rust tests' tolerances: 1 % on velocity, 5 % on acceleration (its central
    # difference and the one-step look-ahead)
    assert np.all(np.abs(V) <= 1.01 * vmax)
    assert np.all(np.abs(A) <= 1.05 * amax)
    assert T[-1] > 1.2 * T0[-1]  # later
    scale = np.ptp(Y0, axis=0).max()
    # the same path: the Rust test's bound at equal nominal time is 3.1e-5 here
    assert path_distance(Y, Y0) < 1e-4 * scale
    np.testing.assert_allclose(Y[-1], Y0[-1], atol=1e-3 * scale)  # and the same end


def test_velocity_limit_alone_and_rhythmic():
    d = reach()
    T0, Y0, V0, _ = d.open_loop(derivatives=True)
    vmax = 0.3 * np.abs(V0).max(axis=0)
    _, _, V, _ = d.open_loop(derivatives=True, max_velocity=vmax)
    assert np.all(np.abs(V) <= 1.01 * vmax)
    r = dmpkit.RhythmicDMP(1)
    t = np.linspace(0.0, 2.0, 2001)
    r.imitate(t, np.sin(2 * np.pi * t))
    _, _, Vr, _ = r.open_loop(derivatives=True, max_velocity=[3.0])
    assert np.abs(Vr).max() <= 1.01 * 3.0


def test_bad_limits_are_value_errors():
    d = reach()
    for bad in ([-1.0, 1.0], [np.nan, 1.0], [0.0, 1.0], [np.inf, 1.0]):
        with pytest.raises(ValueError):
            d.open_loop(max_velocity=bad)
    with pytest.raises(ValueError, match=r"max_acceleration must have shape \(2,\)"):
        d.open_loop(max_acceleration=[1.0])
    with pytest.raises(ValueError):
        d.open_loop(max_velocity=[1e-12, 1e-12])  # too slow to finish


def test_limits_with_an_obstacle():
    d = reach()
    obstacle = dmpkit.Obstacles([0.5, 0.25], radii=0.05)
    T0, Y0, V0, _ = d.open_loop(derivatives=True, obstacles=obstacle)
    vmax = 0.5 * np.abs(V0).max(axis=0)
    T, Y, V, _ = d.open_loop(derivatives=True, obstacles=obstacle, max_velocity=vmax)
    assert np.all(np.isfinite(Y)) and np.all(np.abs(V) <= 1.01 * vmax)
    assert T[-1] > T0[-1]


def test_step_under_configured_limits_equals_open_loop():
    d = reach()
    _, _, V0, A0 = d.open_loop(duration=1.5, derivatives=True)
    vmax = 0.5 * np.abs(V0).max(axis=0)
    amax = 0.5 * np.abs(A0).max(axis=0)
    T, Y, V, _ = d.open_loop(duration=1.5, derivatives=True, max_velocity=vmax, max_acceleration=amax)
    d.configure(max_velocity=vmax, max_acceleration=amax)
    # open_loop takes the configured limits when given none
    np.testing.assert_array_equal(d.open_loop(duration=1.5)[1], Y)
    d.reset()
    rows = [d.step() for _ in range(len(T) - 1)]
    y = np.array([r[0] for r in rows])
    yd = np.array([r[1] for r in rows])
    # the plan of reset() covers the model's default duration (tau), open_loop's above
    # 1.5 s: equal where both run, bit for bit from the same plan
    T2, Y2, V2, _ = d.open_loop(derivatives=True)
    n = min(len(T2), len(T)) - 1
    np.testing.assert_array_equal(y[: n], Y2[1 : n + 1])
    np.testing.assert_array_equal(yd[: n], V2[1 : n + 1])
    assert np.all(np.abs(yd) <= 1.01 * vmax)
    acc = np.abs(np.diff(np.vstack([V2[:1], yd]), axis=0)) / d.dt
    assert np.all(acc <= 1.05 * amax)
    # limits configured while the movement runs: reset() first
    d.configure(max_velocity=0.5 * vmax)
    with pytest.raises(ValueError, match="reset"):
        d.step()
    with pytest.raises(ValueError, match="do not combine"):
        d.reset()
        d.step(coupling_t=[0.1, 0.0])
    d.configure(max_velocity=None, max_acceleration=None)
    d.reset()
    d.step()  # the ordinary step again
    r = dmpkit.RhythmicDMP(1)
    t = np.linspace(0.0, 2.0, 2001)
    r.imitate(t, np.sin(2 * np.pi * t))
    Tr, Yr, Vr, _ = r.open_loop(derivatives=True, max_velocity=[3.0])
    r.configure(max_velocity=[3.0])
    r.reset()
    rows = [r.step() for _ in range(len(Tr) - 1)]
    np.testing.assert_array_equal(np.array([x[0] for x in rows]), Yr[1:])
