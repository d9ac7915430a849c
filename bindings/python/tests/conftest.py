"""Shared demonstrations of the dmpkit Python tests."""

import numpy as np
import pytest


def reach(s):
    """Minimum-jerk 0 -> 1 with a Gaussian dip, in normalized time s in [0, 1]."""
    return s**3 * (10 - 15 * s + 6 * s * s) - 0.3 * np.exp(-((s - 0.5) ** 2) / (2 * 0.08**2))


def discrete_demo(d=1, duration=1.0, dt=0.001):
    """T (P,), Y (P, d): the reach, DOF i scaled by linspace(0.5, 2.0, d)[i]."""
    t = np.linspace(0.0, duration, int(round(duration / dt)) + 1)
    scale = np.linspace(0.5, 2.0, d) if d > 1 else np.array([0.5])
    return t, reach(t / duration)[:, None] * scale[None, :]


def rhythmic_signal(t):
    return np.sin(2 * np.pi * t) + 0.25 * np.cos(4 * np.pi * t + 0.77) + 0.1 * np.sin(6 * np.pi * t + 3)


def rhythmic_demo(duration=2.0, dt=0.001):
    t = np.linspace(0.0, duration, int(round(duration / dt)) + 1)
    return t, rhythmic_signal(t)[:, None]


def rmse(a, b):
    return float(np.sqrt(np.mean((np.asarray(a) - np.asarray(b)) ** 2)))


@pytest.fixture
def demo7():
    return discrete_demo(7)


@pytest.fixture
def dmp7(demo7):
    import dmpkit

    d = dmpkit.DiscreteDMP(7, n_basis=50)
    d.imitate(*demo7)
    return d


@pytest.fixture
def rdmp():
    import dmpkit

    r = dmpkit.RhythmicDMP(1, n_basis=20)
    r.imitate(*rhythmic_demo())
    return r
