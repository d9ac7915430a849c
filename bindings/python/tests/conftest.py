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


def stub_classes():
    """The classes of dmpkit.pyi by name (ast nodes)."""
    import ast
    from pathlib import Path

    tree = ast.parse((Path(__file__).parents[1] / "dmpkit.pyi").read_text())
    return {n.name: n for n in tree.body if isinstance(n, ast.ClassDef)}


def stub_method(cls_node, name):
    """The stub's method `name` of a class node (the first, for overloads)."""
    import ast

    return next(n for n in cls_node.body if isinstance(n, ast.FunctionDef) and n.name == name)


def stub_new_params(cls_node):
    """The parameter names of a stub class's __new__ after cls."""
    a = stub_method(cls_node, "__new__").args
    return [x.arg for x in a.args[1:] + a.kwonlyargs]
