"""Refitting one object (imitate again, as the benchmarks and interactive tools do) gives
exactly the model and the state of a fresh object: the kept learner, its buffers and the
running state's memory change nothing observable."""

import numpy as np
import pytest

import dmpkit
from conftest import discrete_demo


def fresh(d, T, Y, **kw):
    dmp = dmpkit.DiscreteDMP(d, **kw)
    dmp.imitate(T, Y)
    return dmp


def same_model(a, b):
    np.testing.assert_array_equal(a.weights, b.weights)
    np.testing.assert_array_equal(a.start_y, b.start_y)
    np.testing.assert_array_equal(a.goal_y, b.goal_y)
    assert a.tau == b.tau
    assert a.to_json() == b.to_json()


def test_refits_with_other_data_equal_fresh_fits():
    dmp = dmpkit.DiscreteDMP(7, n_basis=50)
    for duration, scale in [(1.0, 1.0), (2.5, -3.0), (0.7, 0.2), (1.0, 1.0)]:
        T, Y = discrete_demo(7, duration=duration)
        Y = scale * Y + np.arange(7)
        dmp.imitate(T, Y)
        same_model(dmp, fresh(7, T, Y, n_basis=50))


def test_refit_resets_the_running_state_and_keeps_the_goal_filter():
    T, Y = discrete_demo(3)
    dmp = dmpkit.DiscreteDMP(3, n_basis=30)
    dmp.imitate(T, Y)
    dmp.configure(goal_filter=True, goal_y=[2.0, 2.0, 2.0])
    for _ in range(300):
        dmp.step()
    assert dmp.t > 0.29
    T2, Y2 = discrete_demo(3, duration=1.4)
    dmp.imitate(T2, 2.0 * Y2)
    ref = fresh(3, T2, 2.0 * Y2, n_basis=30)
    same_model(dmp, ref)
    assert dmp.t == 0.0 and dmp.phase == ref.phase
    np.testing.assert_array_equal(dmp.current_y, ref.current_y)
    np.testing.assert_array_equal(dmp.current_yd, ref.current_yd)
    np.testing.assert_array_equal(dmp.current_goal_y, ref.current_goal_y)
    assert dmp.goal_filter == pytest.approx(12.5)  # kept, as before refitting
    ref.goal_filter = True
    for _ in range(500):
        dmp.step()
        ref.step()
    np.testing.assert_array_equal(dmp.current_y, ref.current_y)
    np.testing.assert_array_equal(dmp.current_goal_y, ref.current_goal_y)


def test_changed_options_are_used():
    T, Y = discrete_demo(2)
    dmp = dmpkit.DiscreteDMP(2, n_basis=20)
    dmp.imitate(T, Y)
    dmp.integrator = "rk4"
    dmp.imitate(T, Y)
    same_model(dmp, fresh(2, T, Y, n_basis=20, integrator="rk4"))


@pytest.mark.parametrize(
    "convert",
    [
        lambda a: np.asfortranarray(a),
        lambda a: a[::-1][::-1].copy(order="F"),
        lambda a: a.astype(np.float32),
        lambda a: a.tolist(),
    ],
)
def test_inputs_of_any_layout_equal_contiguous_ones(convert):
    T, Y = discrete_demo(4)
    dmp = dmpkit.DiscreteDMP(4, n_basis=25)
    dmp.imitate(T, 3.0 * Y)  # a first fit: the next one refits
    Yc = convert(Y)
    dmp.imitate(T, Yc)
    same_model(dmp, fresh(4, T, np.ascontiguousarray(Yc, dtype=np.float64), n_basis=25))


def test_a_failed_refit_keeps_the_model_and_names_the_entry():
    T, Y = discrete_demo(2)
    dmp = dmpkit.DiscreteDMP(2, n_basis=20)
    dmp.imitate(T, Y)
    w = dmp.weights.copy()
    bad = Y.copy()
    bad[12, 1] = np.nan
    with pytest.raises(ValueError, match=r"Y\[12, 1\] is NaN"):
        dmp.imitate(T, bad)
    np.testing.assert_array_equal(dmp.weights, w)
    with pytest.raises(ValueError, match="T must have shape"):
        dmp.imitate(T[:, None], Y)
    dmp.imitate(T, 2.0 * Y)
    same_model(dmp, fresh(2, T, 2.0 * Y, n_basis=20))


def test_long_demonstrations_are_copied_and_learned_alike():
    # 15 s × 7 DOFs = 105 007 values: copied and learned without the GIL (not in place)
    T, Y = discrete_demo(7, duration=15.0)
    assert Y.size >= 100_000
    dmp = dmpkit.DiscreteDMP(7, n_basis=40)
    dmp.imitate(T, 0.5 * Y)
    dmp.imitate(T, Y)
    same_model(dmp, fresh(7, T, Y, n_basis=40))
    # the short prefix goes the in-place way and gives what a copy of it gives
    Ts, Ys = T[:3001], Y[:3001]
    dmp.imitate(Ts, Ys)
    same_model(dmp, fresh(7, Ts.copy(), Ys.tolist(), n_basis=40))
