"""Every error path raises ValueError or TypeError with a clear message."""

import pickle

import numpy as np
import pytest

import dmpkit
from conftest import discrete_demo, rhythmic_demo

CLASSES = [dmpkit.DiscreteDMP, dmpkit.RhythmicDMP]


# -- constructor ------------------------------------------------------------------------


@pytest.mark.parametrize("cls", CLASSES)
@pytest.mark.parametrize("n", [0, -1, 10**30])
def test_bad_n_dims_value(cls, n):
    with pytest.raises(ValueError, match="n_dims must be between 1 and"):
        cls(n)


@pytest.mark.parametrize("cls", CLASSES)
@pytest.mark.parametrize("n", [2.5, "3", None, [3], True])
def test_bad_n_dims_type(cls, n):
    with pytest.raises(TypeError, match="n_dims must be an int"):
        cls(n)


def test_numpy_int_is_accepted():
    assert dmpkit.DiscreteDMP(np.int64(3), n_basis=np.int32(7)).n_basis == 7


@pytest.mark.parametrize(
    "kwargs, match",
    [
        (dict(n_basis=0), "n_basis must be between 1 and"),
        (dict(n_basis=10**6), "n_basis must be between 1 and"),
        (dict(dt=0.0), "dt must be finite and > 0"),
        (dict(dt=float("nan")), "dt must be finite and > 0"),
        (dict(dt=-1e-3), "dt must be finite and > 0"),
        (dict(alpha_z=-25.0), "alpha_z must be finite and > 0"),
        (dict(alpha_z=float("inf")), "alpha_z must be finite and > 0"),
        (dict(beta_z=0.0), "beta_z must be finite and > 0"),
        (dict(integrator="midpoint"), "integrator must be 'exponential', 'euler' or 'rk4'"),
        (dict(regression="gp"), "regression must be 'least_squares' or 'lwr'"),
        (dict(ridge=-1.0), "ridge must be finite and >= 0"),
    ],
)
@pytest.mark.parametrize("cls", CLASSES)
def test_bad_constructor_values(cls, kwargs, match):
    with pytest.raises(ValueError, match=match):
        cls(1, **kwargs)


def test_bad_alpha_x():
    with pytest.raises(ValueError, match="alpha_x must be finite and > 0"):
        dmpkit.DiscreteDMP(1, alpha_x=0.0)
    with pytest.raises(TypeError):
        dmpkit.RhythmicDMP(1, alpha_x=1.0)  # no canonical decay in a rhythmic DMP


@pytest.mark.parametrize("kwargs", [dict(dt="fast"), dict(n_basis=2.0), dict(integrator=4), dict(alpha_z=None)])
def test_bad_constructor_types(kwargs):
    with pytest.raises(TypeError):
        dmpkit.DiscreteDMP(1, **kwargs)


# -- used before imitate ----------------------------------------------------------------


@pytest.mark.parametrize("cls", CLASSES)
@pytest.mark.parametrize(
    "use",
    [
        lambda d: d.step(),
        lambda d: d.open_loop(),
        lambda d: d.reset(),
        lambda d: d.configure(goal_y=[1.0]),
        lambda d: d.weights,
        lambda d: setattr(d, "weights", np.zeros((1, 20))),
        lambda d: d.tau,
        lambda d: setattr(d, "tau", 1.0),
        lambda d: d.goal_y,
        lambda d: d.start_y,
        lambda d: d.current_y,
        lambda d: d.t,
        lambda d: d.to_json(),
    ],
)
def test_not_imitated(cls, use):
    d = cls(1)
    with pytest.raises(ValueError, match=r"has not learned anything yet: call imitate\(T, Y\) first"):
        use(d)


def test_not_imitated_rhythmic_specific():
    r = dmpkit.RhythmicDMP(1)
    for use in (lambda: r.period, lambda: r.amplitude, lambda: r.configure(amplitude=[2.0])):
        with pytest.raises(ValueError, match="has not learned anything yet"):
            use()


def test_failed_imitate_keeps_the_old_model(dmp7, demo7):
    t, y = demo7
    w = dmp7.weights
    with pytest.raises(ValueError):
        dmp7.imitate(t, y[:, :3])
    np.testing.assert_array_equal(dmp7.weights, w)


# -- imitate ----------------------------------------------------------------------------


def test_imitate_shapes():
    t, y = discrete_demo(2)
    d = dmpkit.DiscreteDMP(2)
    with pytest.raises(ValueError, match=r"Y must have shape \(1001, 2\) to match T of shape \(1001,\), got shape \(1001, 3\) \(this DMP has n_dims=2\)"):
        d.imitate(t, np.zeros((1001, 3)))
    with pytest.raises(ValueError, match=r"Y must have shape \(1001, 2\).*got shape \(1000, 2\)"):
        d.imitate(t, y[:-1])
    with pytest.raises(ValueError, match=r"got shape \(1001,\)"):
        d.imitate(t, y[:, 0])  # flat Y only for n_dims == 1
    with pytest.raises(ValueError, match=r"got shape \(2, 1001\)"):
        d.imitate(t, y.T)
    with pytest.raises(ValueError, match=r"got shape \(1001, 2, 1\)"):
        d.imitate(t, y[:, :, None])
    with pytest.raises(ValueError, match=r"T must have shape \(P,\).*got shape \(1001, 1\)"):
        d.imitate(t[:, None], y)
    with pytest.raises(ValueError, match=r"T must have shape \(P,\).*got shape \(\)"):
        d.imitate(1.0, y)


def test_imitate_non_finite():
    t, y = discrete_demo(2)
    d = dmpkit.DiscreteDMP(2)
    bad = y.copy()
    bad[12, 1] = np.nan
    with pytest.raises(ValueError, match=r"Y\[12, 1\] is NaN: values must be finite"):
        d.imitate(t, bad)
    bad[12, 1] = np.inf
    with pytest.raises(ValueError, match=r"Y\[12, 1\] is inf"):
        d.imitate(t, bad)
    tb = t.copy()
    tb[3] = np.nan
    with pytest.raises(ValueError, match=r"T\[3\] is NaN"):
        d.imitate(tb, y)


def test_imitate_bad_time():
    t, y = discrete_demo(1)
    d = dmpkit.DiscreteDMP(1)
    t2 = t.copy()
    t2[5] = t2[4]
    with pytest.raises(ValueError, match="time is not strictly increasing at sample 6"):
        d.imitate(t2, y)
    with pytest.raises(ValueError, match="at least 3 are needed"):
        d.imitate(t[:2], y[:2])


def test_imitate_library_errors_are_value_errors():
    t = np.linspace(0, 1, 101)
    d = dmpkit.DiscreteDMP(1, scaling="goal_offset")
    with pytest.raises(ValueError, match="ends where it starts"):
        d.imitate(t, np.sin(2 * np.pi * t)[:, None])
    with pytest.raises(ValueError, match="does not move"):
        d.imitate(t, np.zeros(101), trim=True)
    r = dmpkit.RhythmicDMP(1)
    t = np.linspace(0, 1, 1001)
    with pytest.raises(ValueError, match="constant"):
        r.imitate(t, np.ones(1001))


def _repeated_time(t):
    t = t.copy()
    t[5] = t[4]
    return t


@pytest.mark.parametrize(
    "learn",
    [
        lambda t: dmpkit.DiscreteDMP(1).imitate(t, np.sin(t)),
        lambda t: dmpkit.RhythmicDMP(1).imitate(t, np.sin(2 * np.pi * t)),
        lambda t: dmpkit.CartesianDMP().imitate(
            t, np.column_stack([np.sin(t), t, t, np.ones_like(t), 0 * t, 0 * t, 0 * t])
        ),
        lambda t: dmpkit.features([(t, np.sin(t))]),
    ],
    ids=["DiscreteDMP", "RhythmicDMP", "CartesianDMP", "features"],
)
def test_core_errors_of_every_class_are_value_errors_with_the_core_message(learn):
    # the core's Error::Data, mapped by its variant in one place
    with pytest.raises(ValueError, match="time is not strictly increasing at sample 6"):
        learn(_repeated_time(np.linspace(0, 2, 201)))


def test_start_equals_goal_names_the_scaling_that_learns_it():
    t = np.linspace(0, 1, 101)
    d = dmpkit.DiscreteDMP(1, scaling="goal_offset")
    with pytest.raises(ValueError, match=r"ends where it starts.*scaling=\"amplitude\""):
        d.imitate(t, np.sin(2 * np.pi * t)[:, None])


@pytest.mark.parametrize(
    "Y",
    [
        "abc",
        b"abc",
        None,
        {"y": 1},
        np.array(["a", "b", "c"]),
        np.ones(5, dtype=complex),
        np.ones(5, dtype=bool),
        [1.0, None, 2.0],
        [object(), object(), object()],
    ],
)
def test_imitate_wrong_types(Y):
    t = np.linspace(0, 1, 5)
    d = dmpkit.DiscreteDMP(1)
    with pytest.raises(TypeError):
        d.imitate(t, Y)


def test_imitate_ragged_list_is_value_error():
    d = dmpkit.DiscreteDMP(2)
    with pytest.raises(ValueError, match="^Y: "):
        d.imitate([0.0, 0.5, 1.0], [[0.0, 1.0], [0.5], [1.0, 2.0]])


def test_imitate_without_y():
    d = dmpkit.DiscreteDMP(1)
    t, y = discrete_demo(1)
    with pytest.raises(TypeError, match=r"imitate\(\) needs Y"):
        d.imitate(t)
    with pytest.raises(ValueError, match="no demonstration given"):
        d.imitate([])
    with pytest.raises(TypeError, match=r"demonstration 2 must be a \(T, Y\) pair"):
        d.imitate([(t, y), (t,)])
    with pytest.raises(TypeError, match=r"demonstration 1 must be a \(T, Y\) pair"):
        d.imitate([t, y])
    with pytest.raises(ValueError, match=r"demonstration 2: Y\[0, 0\] is NaN"):
        d.imitate([(t, y), (t, np.full_like(y, np.nan))])


def test_rhythmic_imitate_has_no_trim():
    t, y = rhythmic_demo()
    with pytest.raises(TypeError):
        dmpkit.RhythmicDMP(1).imitate(t, y, trim=True)


# -- configure, properties ---------------------------------------------------------------


def test_configure_errors(dmp7):
    with pytest.raises(ValueError, match=r"goal_y must have shape \(7,\) \(one value per DOF\), got shape \(6,\)"):
        dmp7.configure(goal_y=np.zeros(6))
    with pytest.raises(ValueError, match=r"goal_y must have shape \(7,\).*got shape \(\)"):
        dmp7.configure(goal_y=1.0)
    with pytest.raises(ValueError, match=r"start_y\[3\] is NaN"):
        dmp7.configure(start_y=[0, 0, 0, np.nan, 0, 0, 0])
    with pytest.raises(ValueError, match="tau must be finite and > 0, got 0"):
        dmp7.configure(tau=0.0)
    with pytest.raises(ValueError, match="tau must be finite and > 0"):
        dmp7.configure(tau=float("nan"))
    with pytest.raises(TypeError):
        dmp7.configure(tau="slow")
    with pytest.raises(TypeError, match="goal_y must be an array"):
        dmp7.configure(goal_y="far")
    with pytest.raises(TypeError):
        dmp7.configure([0.0] * 7)  # keyword-only
    with pytest.raises(ValueError, match="amplitude applies to DOFs scaled by their amplitude"):
        dmp7.configure(amplitude=np.ones(7))  # goal_offset scaling: g - y0 scales the forcing term


def test_failed_configure_changes_nothing(dmp7):
    goal = dmp7.goal_y
    with pytest.raises(ValueError):
        dmp7.configure(goal_y=np.zeros(7), tau=-1.0)
    np.testing.assert_array_equal(dmp7.goal_y, goal)


def test_property_setter_errors(dmp7):
    with pytest.raises(ValueError, match=r"goal_y must have shape \(7,\)"):
        dmp7.goal_y = [1.0, 2.0]
    with pytest.raises(ValueError, match="tau must be finite and > 0"):
        dmp7.tau = -1.0
    with pytest.raises(ValueError, match="integrator must be"):
        dmp7.integrator = "leapfrog"
    with pytest.raises(AttributeError):
        dmp7.n_dims = 3
    with pytest.raises(AttributeError):
        del dmp7.weights


def test_weights_errors(dmp7):
    with pytest.raises(ValueError, match=r"weights must have shape \(7, 50\) \(n_dims × n_basis\), got shape \(50, 7\)"):
        dmp7.weights = np.zeros((50, 7))
    w = dmp7.weights
    w[2, 3] = np.nan
    with pytest.raises(ValueError, match=r"weights\[2, 3\] is NaN"):
        dmp7.weights = w
    with pytest.raises(TypeError):
        dmp7.weights = "heavy"


def test_rhythmic_configure_errors(rdmp):
    with pytest.raises(ValueError, match="give tau or period, not both"):
        rdmp.configure(tau=0.2, period=1.0)
    with pytest.raises(ValueError, match="period must be finite and > 0"):
        rdmp.configure(period=-1.0)
    with pytest.raises(ValueError, match=r"amplitude must have shape \(1,\)"):
        rdmp.configure(amplitude=[1.0, 2.0])
    with pytest.raises(ValueError, match=r"amplitude\[0\] is inf"):
        rdmp.amplitude = [np.inf]
    with pytest.raises(ValueError, match="period must be finite and > 0"):
        rdmp.period = 0.0


# -- step, open_loop ---------------------------------------------------------------------


def test_step_errors(dmp7):
    dmp7.reset()
    with pytest.raises(ValueError, match=r"coupling_t must have shape \(7,\) \(one value per DOF\), got shape \(3,\)"):
        dmp7.step(np.zeros(3))
    with pytest.raises(ValueError, match=r"coupling_t must have shape \(7,\)"):
        dmp7.step([0.0] * 8)
    with pytest.raises(ValueError, match=r"coupling_t\[2\] is NaN"):
        dmp7.step(np.array([0, 0, np.nan, 0, 0, 0, 0.0]))
    with pytest.raises(ValueError, match=r"coupling_t\[2\] is NaN"):
        dmp7.step([0, 0, np.nan, 0, 0, 0, 0.0])
    with pytest.raises(ValueError, match="coupling_c must be finite"):
        dmp7.step(coupling_c=float("nan"))
    with pytest.raises(TypeError):
        dmp7.step(coupling_c="x")
    with pytest.raises(TypeError, match="coupling_t must be an array"):
        dmp7.step("push")
    with pytest.raises(ValueError, match="invalid dt = -0.001: must be finite and > 0"):
        dmp7.step(dt=-0.001)
    with pytest.raises(ValueError, match="too large for stable integration"):
        dmp7.step(dt=1.0)
    # nothing above moved the state
    assert dmp7.t == 0.0


def test_open_loop_errors(dmp7):
    with pytest.raises(ValueError, match="dt must be finite and > 0"):
        dmp7.open_loop(dt=0.0)
    with pytest.raises(ValueError, match="duration must be finite and > 0"):
        dmp7.open_loop(duration=-1.0)
    with pytest.raises(ValueError, match="too large for stable integration"):
        dmp7.open_loop(dt=0.5)
    with pytest.raises(ValueError, match="more samples than a rollout may hold"):
        dmp7.open_loop(duration=1e9)
    with pytest.raises(TypeError):
        dmp7.open_loop(dt="small")


# -- model files and pickles -------------------------------------------------------------


def test_from_json_errors(dmp7, rdmp):
    with pytest.raises(ValueError, match="not a model file"):
        dmpkit.DiscreteDMP.from_json("{")
    with pytest.raises(ValueError, match="not a dmpkit model file"):
        dmpkit.DiscreteDMP.from_json('{"a": 1}')
    with pytest.raises(ValueError, match="holds a rhythmic DMP: load it with RhythmicDMP.from_json"):
        dmpkit.DiscreteDMP.from_json(rdmp.to_json())
    with pytest.raises(ValueError, match="holds a discrete DMP"):
        dmpkit.RhythmicDMP.from_json(dmp7.to_json())
    s = dmp7.to_json().replace('"version": 2', '"version": 99')
    with pytest.raises(ValueError, match="version 99 is not supported"):
        dmpkit.from_json(s)
    with pytest.raises(TypeError):
        dmpkit.DiscreteDMP.from_json(42)
    with pytest.raises(TypeError):
        dmpkit.from_json(None)


def test_bad_pickle_state(dmp7):
    d = dmpkit.DiscreteDMP(1)
    with pytest.raises(TypeError):
        d.__setstate__("garbage")
    with pytest.raises(ValueError, match="lacks options"):
        d.__setstate__({})
    cls, args, state = dmp7.__reduce__()
    state = dict(state)
    state["state"] = dict(state["state"], y=[0.0])
    with pytest.raises(ValueError, match=r"y must have shape \(7,\)"):
        d.__setstate__(state)
    # the object is still usable after a failed __setstate__
    assert not d.imitated
    state = dmp7.__reduce__()[2]
    bad = pickle.dumps(dmp7).replace(b"dmpkit-model", b"dmpkit-xxxxx")
    with pytest.raises(ValueError):
        pickle.loads(bad)
    d.__setstate__(state)
    assert d.imitated


# -- garbage in: only ValueError or TypeError, never another exception or a crash ---------

GARBAGE = [
    None,
    "x",
    b"x",
    0,
    -1,
    7,
    True,
    1e308,
    float("nan"),
    float("inf"),
    [],
    [[]],
    [1, 2, 3],
    [[1, 2], [3]],
    {},
    object(),
    np.array([]),
    np.zeros((0, 7)),
    np.zeros((2, 2, 2)),
    np.zeros(7, dtype=np.float16),
    np.arange(7, dtype=np.uint8),
    np.array([1 + 2j]),
    np.array(["a"]),
    np.array([np.datetime64("2020-01-01")]),
    np.ma.masked_array([1.0, 2.0], mask=[0, 1]),
]

USES = {
    "step(v)": lambda d, v: d.step(v),
    "step(coupling_c=v)": lambda d, v: d.step(coupling_c=v),
    "step(dt=v)": lambda d, v: d.step(dt=v),
    "configure(goal_y=v)": lambda d, v: d.configure(goal_y=v),
    "configure(start_y=v)": lambda d, v: d.configure(start_y=v),
    "configure(tau=v)": lambda d, v: d.configure(tau=v),
    "open_loop(dt=v)": lambda d, v: d.open_loop(dt=v),
    "open_loop(duration=v)": lambda d, v: d.open_loop(duration=v),
    "open_loop(derivatives=v)": lambda d, v: d.open_loop(derivatives=v),
    "weights = v": lambda d, v: setattr(d, "weights", v),
    "goal_y = v": lambda d, v: setattr(d, "goal_y", v),
    "integrator = v": lambda d, v: setattr(d, "integrator", v),
    "imitate(v, v)": lambda d, v: d.imitate(v, v),
    "imitate(v)": lambda d, v: d.imitate(v),
    "imitate(T, v)": lambda d, v: d.imitate(np.linspace(0, 1, 7), v),
    "from_json(v)": lambda d, v: type(d).from_json(v),
    "__setstate__(v)": lambda d, v: d.__setstate__(v),
    "constructor(v)": lambda d, v: type(d)(v),
    "constructor(1, v)": lambda d, v: type(d)(1, v),
}


@pytest.mark.parametrize("use", list(USES), ids=list(USES))
def test_garbage_never_escapes_as_another_exception(dmp7, rdmp, use):
    for d in (dmp7, rdmp):
        for v in GARBAGE:
            try:
                USES[use](d, v)
            except (ValueError, TypeError):
                pass
            # the object stays usable whatever happened
            d.reset()
            d.step()
