"""Velocity and acceleration limits of CartesianDMP.open_loop (docs/MODEL.md §11, §14):
the linear and angular limits hold, the poses stay on the unlimited path, errors are clear."""
import numpy as np
import pytest

import dmpkit


def demo(n=1001, duration=1.0):
    T = np.linspace(0.0, duration, n)
    s = T / duration
    mj = s**3 * (10 - 15 * s + 6 * s**2)
    P = np.stack([0.3 + 0.4 * mj, -0.2 + 0.15 * np.sin(np.pi * s), 0.5 - 0.3 * mj], axis=1)
    rv = np.stack([0.9 * mj, -0.5 * mj + 0.3 * np.sin(np.pi * s), 1.3 * mj], axis=1)
    Q = dmpkit.quaternions_from_rotation_vectors(rv)
    return T, np.hstack([P, Q])


def test_limits_hold_and_the_path_is_kept():
    T, Y = demo()
    dmp = dmpkit.CartesianDMP(n_basis=30, dt=0.002)
    dmp.imitate(T, Y)
    t0, y0, v0, a0, w0, wd0 = dmp.open_loop(derivatives=True)
    vmax = 0.5 * np.concatenate([np.abs(v0).max(axis=0), np.abs(w0).max(axis=0)])
    amax = 0.4 * np.concatenate([np.abs(a0).max(axis=0), np.abs(wd0).max(axis=0)])
    t, y, v, a, w, wd = dmp.open_loop(
        derivatives=True, max_velocity=vmax, max_acceleration=amax
    )
    # 1 % on velocities, 5 % on one-step accelerations (the tolerances of the Rust tests)
    assert np.all(np.abs(v).max(axis=0) <= 1.01 * vmax[:3])
    assert np.all(np.abs(w).max(axis=0) <= 1.01 * vmax[3:])
    acc = np.abs(np.diff(np.hstack([v, w]), axis=0)).max(axis=0) / 0.002
    assert np.all(acc <= 1.05 * amax)
    assert t[-1] > 1.2 * t0[-1]
    np.testing.assert_allclose(np.linalg.norm(y[:, 3:], axis=1), 1.0, atol=1e-12)
    # every limited position lies on the unlimited path: its distance to the polyline of
    # the unlimited positions is below 1e-4 m (the path is 0.5 m long)
    a0, b0 = y0[:-1, :3], y0[1:, :3]
    ab = b0 - a0
    L = np.maximum((ab * ab).sum(axis=1), 1e-300)
    q = y[:, None, :3]
    u = np.clip(((q - a0) * ab).sum(axis=2) / L, 0.0, 1.0)
    d = np.linalg.norm(q - (a0 + u[..., None] * ab), axis=2).min(axis=1)
    assert d.max() < 1e-4


def test_bad_limits_are_errors():
    T, Y = demo()
    dmp = dmpkit.CartesianDMP(n_basis=20)
    dmp.imitate(T, Y)
    with pytest.raises(ValueError, match="max_velocity"):
        dmp.open_loop(max_velocity=[1.0, 1.0, 1.0])
    with pytest.raises(ValueError, match="finite and > 0"):
        dmp.open_loop(max_acceleration=[1.0] * 5 + [-1.0])
