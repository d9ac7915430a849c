"""JSON model files and pickling."""

import copy
import json
import pickle

import numpy as np
import pytest

import dmpkit
from conftest import discrete_demo


def test_json_round_trip_discrete(dmp7):
    s = dmp7.to_json()
    doc = json.loads(s)
    assert doc["format"] == "dmpkit-model" and doc["kind"] == "discrete"
    assert len(doc["weights"]) == 7 and len(doc["weights"][0]) == 50
    back = dmpkit.DiscreteDMP.from_json(s)
    assert isinstance(back, dmpkit.DiscreteDMP)
    np.testing.assert_array_equal(back.weights, dmp7.weights)
    assert back.n_dims == 7 and back.n_basis == 50 and back.dt == dmp7.dt
    for a, b in zip(back.open_loop(derivatives=True), dmp7.open_loop(derivatives=True)):
        np.testing.assert_array_equal(a, b)
    assert back.to_json() == s


def test_json_round_trip_rhythmic(rdmp):
    s = rdmp.to_json()
    back = dmpkit.RhythmicDMP.from_json(s)
    assert back.period == rdmp.period
    np.testing.assert_array_equal(back.open_loop()[1], rdmp.open_loop()[1])
    assert isinstance(dmpkit.from_json(s), dmpkit.RhythmicDMP)


def test_module_level_from_json(dmp7):
    m = dmpkit.from_json(dmp7.to_json())
    assert isinstance(m, dmpkit.DiscreteDMP)


def test_json_keeps_the_learned_not_the_configured_goal(dmp7):
    learned = dmp7.goal_y
    dmp7.configure(goal_y=np.zeros(7))
    back = dmpkit.DiscreteDMP.from_json(dmp7.to_json())
    np.testing.assert_array_equal(back.goal_y, learned)


def test_json_keeps_the_integrator():
    t, y = discrete_demo(1)
    d = dmpkit.DiscreteDMP(1, n_basis=10, integrator="rk4")
    d.imitate(t, y)
    assert dmpkit.DiscreteDMP.from_json(d.to_json()).integrator == "rk4"


@pytest.mark.parametrize("protocol", range(2, pickle.HIGHEST_PROTOCOL + 1))
def test_pickle_round_trip(dmp7, protocol):
    dmp7.configure(goal_y=np.linspace(0, 1, 7), tau=1.3)
    back = pickle.loads(pickle.dumps(dmp7, protocol=protocol))
    assert type(back) is dmpkit.DiscreteDMP
    np.testing.assert_array_equal(back.weights, dmp7.weights)
    np.testing.assert_array_equal(back.goal_y, dmp7.goal_y)
    assert back.tau == 1.3
    np.testing.assert_array_equal(back.open_loop()[1], dmp7.open_loop()[1])


def test_pickle_keeps_the_running_state(dmp7):
    dmp7.reset()
    for _ in range(250):
        dmp7.step()
    back = pickle.loads(pickle.dumps(dmp7))
    assert back.t == dmp7.t and back.phase == dmp7.phase
    for _ in range(100):
        a = dmp7.step()
        b = back.step()
        for u, v in zip(a, b):
            np.testing.assert_array_equal(u, v)


def test_pickle_rhythmic(rdmp):
    rdmp.configure(amplitude=[0.5], period=0.8)
    rdmp.reset()
    for _ in range(123):
        rdmp.step()
    back = pickle.loads(pickle.dumps(rdmp))
    assert back.period == pytest.approx(0.8)
    np.testing.assert_array_equal(back.amplitude, [0.5])
    np.testing.assert_array_equal(back.step()[0], rdmp.step()[0])


def test_pickle_options_and_unlearned_objects():
    d = dmpkit.DiscreteDMP(3, n_basis=17, dt=0.002, alpha_z=30.0, integrator="rk4", regression="least_squares")
    back = pickle.loads(pickle.dumps(d))
    assert not back.imitated
    assert back.n_dims == 3 and back.n_basis == 17 and back.dt == 0.002 and back.integrator == "rk4"
    t, y = discrete_demo(3)
    d.imitate(t, y)
    back.imitate(t, y)
    np.testing.assert_array_equal(back.weights, d.weights)


def test_copy_and_deepcopy(dmp7):
    for c in (copy.copy(dmp7), copy.deepcopy(dmp7)):
        np.testing.assert_array_equal(c.weights, dmp7.weights)
        c.weights = np.zeros((7, 50))
        assert np.abs(dmp7.weights).max() > 0  # independent
