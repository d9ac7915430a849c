"""CartesianDMP: position + unit quaternion on one phase (docs/MODEL.md §14)."""

import json

import numpy as np
import pytest

import dmpkit


# --- quaternion arithmetic (w, x, y, z) --------------------------------------------------


def qmul(a, b):
    aw, ax, ay, az = np.moveaxis(np.asarray(a), -1, 0)
    bw, bx, by, bz = np.moveaxis(np.asarray(b), -1, 0)
    return np.stack(
        [
            aw * bw - ax * bx - ay * by - az * bz,
            aw * bx + ax * bw + ay * bz - az * by,
            aw * by - ax * bz + ay * bw + az * bx,
            aw * bz + ax * by - ay * bx + az * bw,
        ],
        axis=-1,
    )


def qexp(r):
    """Quaternion of rotation vector r (..., 3)."""
    r = np.asarray(r, dtype=float)
    th = np.linalg.norm(r, axis=-1, keepdims=True)
    s = np.where(th > 0, np.sin(th / 2) / np.where(th > 0, th, 1), 0.5)
    return np.concatenate([np.cos(th / 2), s * r], axis=-1)


def angle(a, b):
    """Rotation angle between orientations a and b (rad), sign-independent; from the
    chord |a - b| = 2 sin(angle / 4) of unit quaternions, exact to rounding near 0 (an
    arccos of the dot product resolves only 4e-8 rad)."""
    a = np.asarray(a, dtype=float)
    b = np.asarray(b, dtype=float)
    a = a / np.linalg.norm(a, axis=-1, keepdims=True)
    b = b / np.linalg.norm(b, axis=-1, keepdims=True)
    s = np.where(np.sum(a * b, axis=-1, keepdims=True) < 0, -1.0, 1.0)
    chord = np.linalg.norm(a - s * b, axis=-1)
    return 4 * np.arcsin(np.clip(chord / 2, 0.0, 1.0))


def mj(s):
    return 10 * s**3 - 15 * s**4 + 6 * s**5


def demo(dt=0.001, d=1.0):
    """A reach with a bump and a 1.7 rad turn about a moving axis (the core's
    tests/pose.rs demonstration)."""
    T = np.arange(0.0, d + dt / 2, dt)
    s, b = mj(T / d), np.sin(np.pi * T / d)
    P = np.stack([0.3 + 0.4 * s, -0.2 + 0.1 * s + 0.15 * b, 0.5 - 0.3 * s], axis=1)
    r = np.stack([0.9 * s + 0.25 * b, -0.5 * s + 0.3 * b, 1.3 * s - 0.1 * b], axis=1)
    axis = np.array([0.2, 1.0, -0.3])
    q0 = qexp(0.7 * axis / np.linalg.norm(axis))
    Q = qmul(q0, qexp(r))
    return T, P, Q


def demo_y(**kw):
    """T (P,) and Y (P, 7) = x, y, z, qw, qx, qy, qz of demo()."""
    T, P, Q = demo(**kw)
    return T, np.concatenate([P, Q], axis=1)


@pytest.fixture
def cdmp():
    d = dmpkit.CartesianDMP(n_basis=50, dt=0.001)
    d.imitate(*demo_y())
    return d


def test_reproduces_the_demonstrated_pose_path(cdmp):
    T, P, Q = demo()
    T2, Y2 = cdmp.open_loop()
    assert T2.shape == T.shape and Y2.shape == (len(T), 7)
    P2, Q2 = Y2[:, :3], Y2[:, 3:]
    np.testing.assert_allclose(T2, T, atol=1e-12)
    pos = np.sqrt(np.mean(np.sum((P2 - P) ** 2, axis=1)))
    ang = angle(Q2, Q)
    # The core's tests/pose.rs measures 1.7e-6 m RMSE (range 0.4 m) and 4.4e-6 rad RMSE
    # (worst 2.3e-5 rad) for this demonstration at 50 kernels; the bounds leave a factor
    # of about 5 for other platforms' libm and summation order.
    assert pos < 1e-5
    assert np.sqrt(np.mean(ang**2)) < 2e-5 and ang.max() < 1e-4
    # unit quaternions at every sample (the orientation is exp of the state: unit by
    # construction, to rounding)
    assert np.abs(np.linalg.norm(Q2, axis=1) - 1).max() < 1e-12


def test_a_reach_without_a_turn_is_learned():
    """A translation with a fixed tool orientation: zero orientation weights, the
    orientation held to rounding, a new goal orientation reached."""
    T, P, Q = demo()
    q = Q[0] / np.linalg.norm(Q[0])
    d = dmpkit.CartesianDMP(n_basis=50, dt=0.001)
    d.imitate(T, np.concatenate([P, np.tile(q, (len(T), 1))], axis=1))
    _, Y = d.open_loop()
    assert angle(Y[:, 3:], q).max() < 1e-12
    assert np.abs(Y[:, :3] - P).max() < 1e-3
    g = qmul(qexp(np.array([0.0, 0.0, np.pi / 4])), q)
    d.configure(goal_y=np.concatenate([P[-1], g]))
    _, Y = d.open_loop(duration=1.5)
    assert angle(Y[-1, 3:], g) < 1e-3


def test_sign_flipped_quaternions_learn_the_same_model(cdmp):
    T, P, Q = demo()
    flipped = Q.copy()
    flipped[::7] *= -1  # every 7th sample in the other hemisphere, and not unit
    other = dmpkit.CartesianDMP(n_basis=50, dt=0.001)
    other.imitate(T, np.concatenate([P, 3.0 * flipped], axis=1))
    _, Y1 = cdmp.open_loop()
    _, Y2 = other.open_loop()
    P1, Q1, P2, Q2 = Y1[:, :3], Y1[:, 3:], Y2[:, :3], Y2[:, 3:]
    # the core makes the samples unit and continuous before learning: same data, same
    # model, to rounding of the normalisation (1e-16 relative per sample)
    assert np.abs(P1 - P2).max() < 1e-12
    assert angle(Q1, Q2).max() < 1e-7


def test_new_goal_orientation_is_reached(cdmp):
    goal_q = qexp([0.4, -1.1, 0.6])
    cdmp.configure(goal_y=np.r_[[0.1, 0.2, 0.3], -goal_q], tau=1.5)
    assert cdmp.tau == 1.5
    np.testing.assert_allclose(cdmp.goal_y, np.r_[[0.1, 0.2, 0.3], -goal_q], atol=1e-15)
    T, Y = cdmp.open_loop(duration=4.0)
    P, Q = Y[:, :3], Y[:, 3:]
    # 4 s = 2.7 tau: the phase has decayed to exp(-3 * 2.7) = 3e-4 and the critically
    # damped system (alpha_z = 25) has converged: measured 3.6e-9 rad and 5.1e-9 m;
    # 1e-7 leaves a factor of 20
    assert angle(Q[-1], goal_q) < 1e-7
    np.testing.assert_allclose(P[-1], [0.1, 0.2, 0.3], atol=1e-7)
    # the start is the learned one
    _, P0, Q0 = demo()
    assert angle(Q[0], Q0[0]) < 1e-12 and np.abs(P[0] - P0[0]).max() < 1e-12
    assert np.abs(np.linalg.norm(Q, axis=1) - 1).max() < 1e-12


def test_derivatives(cdmp):
    out = cdmp.open_loop(derivatives=True)
    assert len(out) == 6
    T, Y, V, A, W, Wd = out
    P, Q = Y[:, :3], Y[:, 3:]
    for a in (V, A, W, Wd):
        assert a.shape == (len(T), 3)
    dt = T[1] - T[0]
    # central differences of the positions and of the orientation (q_{k+1} q_{k-1}^-1
    # as a rotation vector over 2 dt): measured 3.0e-5 m/s (peak 0.75) and 6.0e-5 rad/s
    # (peak 2.5); 1e-3 of the peak leaves a factor of 17 to 40
    fd = (P[2:] - P[:-2]) / (2 * dt)
    assert np.abs(fd - V[1:-1]).max() < 1e-3 * max(1.0, np.abs(V).max())
    conj = Q[:-2] * np.array([1, -1, -1, -1])
    dq = qmul(Q[2:], conj)
    dq *= np.sign(dq[:, :1])
    th = 2 * np.arccos(np.clip(dq[:, 0], -1, 1))
    sin_half = np.linalg.norm(dq[:, 1:], axis=1, keepdims=True)
    rv = np.where(sin_half > 0, dq[:, 1:] / np.where(sin_half > 0, sin_half, 1), 0) * th[:, None]
    assert np.abs(rv / (2 * dt) - W[1:-1]).max() < 1e-3 * max(1.0, np.abs(W).max())
    # the accelerations against central differences of the velocities: measured 1.9e-3
    # (linear) and 1.2e-3 (angular) of their peak, largest just before t = tau where the
    # acceleration changes fastest; 5e-3 of the peak leaves a factor of 2.5 to 4
    fa = (V[2:] - V[:-2]) / (2 * dt)
    assert np.abs(fa - A[1:-1]).max() < 5e-3 * np.abs(A).max()
    fw = (W[2:] - W[:-2]) / (2 * dt)
    assert np.abs(fw - Wd[1:-1]).max() < 5e-3 * np.abs(Wd).max()


def test_step_follows_open_loop(cdmp):
    T, Y, V, A, W, Wd = cdmp.open_loop(derivatives=True)
    cdmp.reset()
    worst_p = worst_q = worst_v = 0.0
    for k in range(1, 200):
        y, v, w = cdmp.step()
        assert y.shape == (7,) and v.shape == (3,) and w.shape == (3,)
        worst_p = max(worst_p, np.abs(y[:3] - Y[k, :3]).max())
        worst_q = max(worst_q, angle(y[3:], Y[k, 3:]))
        worst_v = max(worst_v, np.abs(v - V[k]).max(), np.abs(w - W[k]).max())
        assert abs(np.linalg.norm(y[3:]) - 1) < 1e-12
    # step() is the core's per-step path, open_loop() its batched rollout: the same
    # integrator, equal to rounding accumulated over 200 steps
    assert worst_p < 1e-9 and worst_q < 1e-9 and worst_v < 1e-7
    assert cdmp.t == pytest.approx(199 * 0.001)


def test_closed_loop_step_from_own_state_equals_internal_step(cdmp):
    other = dmpkit.CartesianDMP.from_json(cdmp.to_json())
    cdmp.reset()
    state = None
    worst = 0.0
    for k in range(300):
        internal = cdmp.step()
        if state is None:
            fed = other.step()
        elif k % 2:
            y, v, w = state
            # hand the DMP its own last output, the orientation in the other hemisphere
            fed = other.step(y=np.r_[y[:3], -y[3:]], velocity=v, angular_velocity=w)
        else:
            y, v, w = state
            fed = other.step(position=y[:3], velocity=v, orientation=-y[3:], angular_velocity=w)
        state = fed
        for a, b in zip(internal[1:], fed[1:]):
            worst = max(worst, np.abs(a - b).max())
        worst = max(worst, np.abs(internal[0][:3] - fed[0][:3]).max(), angle(internal[0][3:], fed[0][3:]))
    # set_measured with the state's own outputs changes it by rounding only (the core's
    # tests/pose.rs): measured 3.5e-13 over 300 steps (the velocity, ~0.75 m/s, and the
    # angular velocity carry it); 1e-10 leaves a factor of about 300
    assert worst < 1e-10


def test_closed_loop_measured_orientation_is_pulled_to_the_goal(cdmp):
    cdmp.reset()
    goal_q = cdmp.goal[1]
    off = qmul(qexp([0.3, 0.0, 0.0]), goal_q)
    cdmp.step(orientation=off, angular_velocity=[0.0, 0.0, 0.0])
    # a disturbed orientation is measured: the step starts from it
    y, v, w = cdmp.step()
    assert abs(np.linalg.norm(y[3:]) - 1) < 1e-12
    for _ in range(5000):
        y, v, w = cdmp.step()
    # 5 s = 5 tau after the disturbance: converged to the goal (global convergence of
    # the error system, docs/MODEL.md §14)
    assert angle(y[3:], goal_q) < 1e-5


def test_json_round_trip(cdmp):
    cdmp.configure(goal_orientation=qexp([0.0, 0.5, 0.0]))
    s = cdmp.to_json()
    assert json.loads(s)["kind"] == "cartesian"
    back = dmpkit.CartesianDMP.from_json(s)
    # the file holds the learned model, not the configuration: the learned path
    T1, Y1 = back.open_loop()
    T, P, Q = demo()
    assert angle(Y1[:, 3:], Q).max() < 1e-4
    assert back.to_json() == s
    # and equals the original's learned rollout exactly: numbers are written to
    # round-trip
    cdmp2 = dmpkit.CartesianDMP(n_basis=50, dt=0.001)
    cdmp2.imitate(*demo_y())
    np.testing.assert_array_equal(cdmp2.open_loop()[1], Y1)


def test_rhythmic():
    T = np.arange(0.0, 3.0 + 5e-4, 0.001)
    ph = 2 * np.pi * T  # period 1 s
    P = np.stack([0.4 + 0.1 * np.sin(ph), 0.05 * np.sin(2 * ph), 0.3 + 0.02 * np.cos(ph)], axis=1)
    r = np.stack([0.3 * np.sin(ph), 0.2 * np.cos(ph) - 0.2, 0.1 * np.sin(2 * ph)], axis=1)
    Q = qmul(qexp([0.0, 0.0, 0.5]), qexp(r))
    d = dmpkit.CartesianDMP(n_basis=30, dt=0.001, rhythmic=True)
    d.imitate(T, np.concatenate([P, Q], axis=1))
    assert d.rhythmic
    assert 2 * np.pi * d.tau == pytest.approx(1.0, rel=1e-3)
    T2, Y2 = d.open_loop(duration=3.0)
    P2, Q2 = Y2[:, :3], Y2[:, 3:]
    n = min(len(T), len(T2))
    # measured over the 3 periods: 9.2e-6 rad and 2.7e-6 m worst (the period is found
    # to 3.5e-6 s, which drifts the phase by about 1e-5 rad of the cycle per period);
    # the core's tests/pose.rs measures 4.6e-6 rad on its wiping movement. 5e-5 leaves
    # a factor of about 5
    assert angle(Q2[:n], Q[:n]).max() < 5e-5
    assert np.abs(P2[:n] - P[:n]).max() < 5e-5
    assert np.abs(np.linalg.norm(Q2, axis=1) - 1).max() < 1e-12
    back = dmpkit.CartesianDMP.from_json(d.to_json())
    assert back.rhythmic
    # measured: 1 ulp differences (1e-16) where the reloaded anchor's frame is rebuilt
    assert angle(back.open_loop(duration=3.0)[1][:, 3:], Q2).max() < 1e-12
    # start and anchor turned by R turn the whole periodic motion by R: the state lives
    # in the anchor's frame (docs/MODEL.md §14; the core's test measures it to 1e-12)
    rot = qexp([0.5, 0.5, 0.0])
    d.configure(start_orientation=qmul(rot, d.start[1]), goal_orientation=qmul(rot, d.goal[1]))
    _, Y3 = d.open_loop(duration=3.0)
    assert angle(Y3[:, 3:], qmul(rot, Q2)).max() < 1e-12
    np.testing.assert_array_equal(Y3[:, :3], P2)


def test_bad_shapes():
    T, P, Q = demo(dt=0.01)
    d = dmpkit.CartesianDMP()
    with pytest.raises(ValueError, match=r"T must have shape \(P,\)"):
        d.imitate(np.zeros((len(T), 2)), P, Q)
    with pytest.raises(ValueError, match=r"P must have shape \(101, 3\)"):
        d.imitate(T, P[:, :2], Q)
    with pytest.raises(ValueError, match=r"P must have shape \(101, 3\)"):
        d.imitate(T, P[:-1], Q)
    with pytest.raises(ValueError, match=r"Q must have shape \(101, 4\)"):
        d.imitate(T, P, Q[:, 1:])
    Y = np.concatenate([P, Q], axis=1)
    with pytest.raises(ValueError, match=r"Y must have shape \(101, 7\) \(a pose x, y, z, qw, qx, qy, qz"):
        d.imitate(T, Y[:, :6])
    with pytest.raises(ValueError, match=r"Y must have shape \(101, 7\)"):
        d.imitate(T, P)  # positions without Q
    with pytest.raises(ValueError, match="not Y and P"):
        d.imitate(T, Y, P=P)
    with pytest.raises(ValueError, match="needs the quaternions Q"):
        d.imitate(T, P=P)
    with pytest.raises(ValueError, match=r"needs Y \(P, 7\)"):
        d.imitate(T)


def test_both_demonstration_forms_learn_the_same_model():
    T, P, Q = demo(dt=0.01)
    a, b, c = (dmpkit.CartesianDMP(n_basis=10, dt=0.01) for _ in range(3))
    a.imitate(T, np.concatenate([P, Q], axis=1))
    b.imitate(T, P, Q)
    c.imitate(T=T, P=P, Q=Q)
    assert a.to_json() == b.to_json() == c.to_json()


def test_bad_values():
    T, P, Q = demo(dt=0.01)
    d = dmpkit.CartesianDMP()
    bad = Q.copy()
    bad[3] = 0.0
    with pytest.raises(ValueError, match=r"Q\[3\] has norm 0"):
        d.imitate(T, P, bad)
    bad = P.copy()
    bad[2, 1] = np.nan
    with pytest.raises(ValueError, match=r"P\[2, 1\] is NaN"):
        d.imitate(T, bad, Q)
    with pytest.raises(TypeError, match="T must be"):
        d.imitate("abc", P, Q)
    with pytest.raises(ValueError, match="no model yet"):
        d.open_loop()
    with pytest.raises(ValueError, match="no model yet"):
        d.step()
    Y = np.concatenate([P, Q], axis=1)
    bad = Y.copy()
    bad[3, 3:] = 0.0
    with pytest.raises(ValueError, match=r"Y\[3, 3:7\] \(the quaternion qw, qx, qy, qz\) has norm 0"):
        d.imitate(T, bad)
    bad = Y.copy()
    bad[2, 5] = np.nan
    with pytest.raises(ValueError, match=r"Y\[2, 5\] is NaN"):
        d.imitate(T, bad)
    d.imitate(T, Y)
    with pytest.raises(ValueError, match=r"goal_y\[3:7\] \(the quaternion qw, qx, qy, qz\) has norm 0"):
        d.configure(goal_y=[1, 2, 3, 0, 0, 0, 0])
    with pytest.raises(ValueError, match=r"start_y must have shape \(7,\) \(a pose x, y, z, qw, qx, qy, qz\)"):
        d.configure(start_y=[1, 2, 3, 1, 0, 0])
    with pytest.raises(ValueError, match=r"start_y\[6\] is NaN"):
        d.configure(start_y=[1, 2, 3, 1, 0, 0, np.nan])
    with pytest.raises(ValueError, match="give goal_y .* or goal_position/goal_orientation, not both"):
        d.configure(goal_y=[1, 2, 3, 1, 0, 0, 0], goal_position=[0, 0, 0])
    with pytest.raises(ValueError, match="give start_y .* not both"):
        d.configure(start_y=[1, 2, 3, 1, 0, 0, 0], start_orientation=[1, 0, 0, 0])
    with pytest.raises(ValueError, match="give y .* or position/orientation, not both"):
        d.step(y=[1, 2, 3, 1, 0, 0, 0], position=[0, 0, 0])
    with pytest.raises(ValueError, match=r"y\[3:7\] \(the quaternion qw, qx, qy, qz\) has norm 0"):
        d.step(y=[1, 2, 3, 0, 0, 0, 0])
    with pytest.raises(ValueError, match=r"y must have shape \(7,\)"):
        d.step(y=np.zeros(6))
    with pytest.raises(ValueError, match=r"position\[1\] is NaN"):
        d.step(position=np.array([0.0, np.nan, 0.0]))
    with pytest.raises(ValueError, match="goal_orientation has norm"):
        d.configure(goal_orientation=[0, 0, 0, 0])
    with pytest.raises(ValueError, match=r"goal_orientation must have shape \(4,\)"):
        d.configure(goal_orientation=[1, 0, 0])
    with pytest.raises(ValueError, match=r"start_position\[1\] is inf"):
        d.configure(start_position=[0, np.inf, 0])
    with pytest.raises(ValueError, match="tau must be"):
        d.configure(tau=-1.0)
    with pytest.raises(ValueError, match="orientation has norm"):
        d.step(orientation=[0, 0, 0, 0])
    with pytest.raises(ValueError, match=r"angular_velocity\[0\] is NaN"):
        d.step(angular_velocity=[np.nan, 0, 0])
    with pytest.raises(ValueError, match=r"velocity must have shape \(3,\)"):
        d.step(velocity=[0, 0])
    with pytest.raises(ValueError, match="dt must be"):
        d.open_loop(dt=0.0)
    # a failed call leaves the DMP as it was
    np.testing.assert_array_equal(d.open_loop()[1], dmpkit.CartesianDMP.from_json(d.to_json()).open_loop()[1])
    with pytest.raises(ValueError):
        dmpkit.CartesianDMP.from_json("{}")
    with pytest.raises(ValueError, match="n_basis"):
        dmpkit.CartesianDMP(n_basis=0)
    with pytest.raises(ValueError, match="regression"):
        dmpkit.CartesianDMP(regression="nope")
    # eq. 2.18's normalised scaling has no orientation counterpart: the core refuses it
    with pytest.raises(ValueError, match="scaling"):
        dmpkit.CartesianDMP(scaling="normalized").imitate(T, P, Q)


def test_stub_signature():
    import inspect

    from conftest import stub_classes, stub_new_params

    classes = stub_classes()
    assert stub_new_params(classes["CartesianDMP"]) == list(inspect.signature(dmpkit.CartesianDMP).parameters)


def test_stub_methods_and_functions_match():
    import ast
    import inspect
    from pathlib import Path

    from conftest import stub_classes, stub_method

    def names(args, skip):
        return [a.arg for a in args.posonlyargs + args.args + args.kwonlyargs][skip:]

    cls = stub_classes()["CartesianDMP"]
    for m in ("imitate", "configure", "reset", "step", "open_loop", "to_json"):
        runtime = [p for p in inspect.signature(getattr(dmpkit.CartesianDMP, m)).parameters if p != "self"]
        assert names(stub_method(cls, m).args, 1) == runtime, m
    tree = ast.parse((Path(__file__).parents[1] / "dmpkit.pyi").read_text())
    funcs = {n.name: n for n in tree.body if isinstance(n, ast.FunctionDef)}
    stub_all = next(n for n in tree.body if isinstance(n, ast.Assign) and n.targets[0].id == "__all__")
    exported = {e.value for e in stub_all.value.elts}
    rotations = sorted(f for f in exported if "quaternions" in f)
    assert len(rotations) == 6  # to and from matrices, rotation vectors, axis-angle
    for f in rotations + ["from_json"]:
        assert names(funcs[f].args, 0) == list(inspect.signature(getattr(dmpkit, f)).parameters), f


def test_configured_start_and_getters(cdmp):
    _, P0, Q0 = demo()
    p0, q0 = cdmp.start
    np.testing.assert_array_equal(p0, P0[0])
    # the learned start is the demonstration's first sample made unit (it already is)
    assert angle(q0, Q0[0]) < 1e-15
    new_q = qexp([0.2, 0.2, -0.5])
    cdmp.configure(start_position=[0.0, 0.0, 0.0], start_orientation=2.0 * new_q)
    p, q = cdmp.start
    np.testing.assert_array_equal(p, [0.0, 0.0, 0.0])
    np.testing.assert_allclose(q, new_q, atol=1e-15)  # normalised
    # a later configure keeps the parts it does not name
    cdmp.configure(tau=2.0)
    np.testing.assert_array_equal(cdmp.start[0], [0.0, 0.0, 0.0])
    np.testing.assert_array_equal(cdmp.start_y, np.r_[cdmp.start[0], cdmp.start[1]])
    T, Y = cdmp.open_loop()
    P, Q = Y[:, :3], Y[:, 3:]
    assert T[-1] == pytest.approx(2.0)  # default duration: tau
    assert angle(Q[0], new_q) < 1e-12 and np.abs(P[0]).max() < 1e-15
    # the running state starts there too
    cdmp.reset()
    y, v, w = cdmp.step()
    assert angle(y[3:], Q[1]) < 1e-12 and np.abs(y[:3] - P[1]).max() < 1e-12
    # the 7-vector form configures the same as the parts
    other = dmpkit.CartesianDMP.from_json(cdmp.to_json())
    other.configure(start_y=np.r_[[0.0, 0.0, 0.0], 2.0 * new_q], tau=2.0)
    np.testing.assert_array_equal(other.open_loop()[1], Y)


def test_failed_step_leaves_the_state(cdmp):
    ref = dmpkit.CartesianDMP.from_json(cdmp.to_json())
    for _ in range(10):
        cdmp.step()
        ref.step()
    with pytest.raises(ValueError, match="orientation has norm"):
        cdmp.step(position=[5.0, 5.0, 5.0], orientation=[0.0, 0.0, 0.0, 0.0])
    # the position given with the refused orientation was not applied either: the next
    # step is the one of the untouched twin, exactly
    a, b = cdmp.step(), ref.step()
    for x, y in zip(a, b):
        np.testing.assert_array_equal(x, y)
    assert cdmp.t == ref.t


# --- pickling -----------------------------------------------------------------------------


def rhythmic_demo_y():
    T = np.arange(0.0, 2.0 + 5e-4, 0.001)
    ph = 2 * np.pi * T
    P = np.stack([0.4 + 0.1 * np.sin(ph), 0.05 * np.sin(2 * ph), 0.3 + 0.02 * np.cos(ph)], axis=1)
    Q = qmul(qexp([0.0, 0.0, 0.5]), qexp(np.stack([0.3 * np.sin(ph), 0.2 * np.cos(ph) - 0.2, 0.1 * np.sin(2 * ph)], axis=1)))
    return T, np.concatenate([P, Q], axis=1)


def assert_same(a, b):
    assert len(a) == len(b)
    for x, y in zip(a, b):
        np.testing.assert_array_equal(x, y)


@pytest.mark.parametrize("rhythmic", [False, True])
@pytest.mark.parametrize("configured", [False, True])
def test_pickle_round_trip_is_bit_exact(rhythmic, configured):
    import copy
    import pickle

    d = dmpkit.CartesianDMP(n_basis=25, dt=0.002, rhythmic=rhythmic, alpha_z=20.0, regression="lwr")
    d.imitate(*(rhythmic_demo_y() if rhythmic else demo_y(dt=0.002)))
    if configured:
        d.configure(goal_y=np.r_[[0.1, 0.2, 0.3], -qexp([0.4, -1.1, 0.6])], tau=1.3 * d.tau)
        d.configure(start_orientation=qexp([0.1, 0.2, 0.3]))
    for _ in range(37):  # a running state mid-movement
        d.step()
    e = pickle.loads(pickle.dumps(d))
    assert type(e) is dmpkit.CartesianDMP and repr(e) == repr(d)
    assert (e.rhythmic, e.n_basis, e.dt, e.tau, e.t) == (d.rhythmic, d.n_basis, d.dt, d.tau, d.t)
    np.testing.assert_array_equal(e.start_y, d.start_y)
    np.testing.assert_array_equal(e.goal_y, d.goal_y)
    assert e.to_json() == d.to_json()
    # the configured movement, bit for bit (the learned quaternions are pickled exactly:
    # loading the model file alone renormalises them, an ulp off for the rhythmic anchor)
    assert_same(e.open_loop(derivatives=True), d.open_loop(derivatives=True))
    # and the running state: the next steps are the original's, bit for bit
    f = copy.deepcopy(d)
    for _ in range(50):
        a = d.step()
        assert_same(e.step(), a)
        assert_same(f.step(), a)
    assert e.t == d.t
    # the constructor's options survive: imitating again gives the same model
    T, Y = rhythmic_demo_y() if rhythmic else demo_y(dt=0.002)
    d.imitate(T, Y)
    e.imitate(T, Y)
    assert e.to_json() == d.to_json()


def test_pickle_of_an_unimitated_dmp_keeps_its_options():
    import pickle

    d = dmpkit.CartesianDMP(n_basis=7, dt=0.01, rhythmic=True, alpha_z=30.0, regression="lwr", scaling="amplitude")
    e = pickle.loads(pickle.dumps(d))
    assert repr(e) == repr(d)
    with pytest.raises(ValueError, match="no model yet"):
        e.open_loop()
    T, Y = rhythmic_demo_y()
    d.imitate(T, Y)
    e.imitate(T, Y)
    assert e.to_json() == d.to_json()
    assert_same(e.open_loop(), d.open_loop())


def test_pickle_of_a_loaded_model():
    import pickle

    d = dmpkit.CartesianDMP(n_basis=20, dt=0.01)
    d.imitate(*demo_y(dt=0.01))
    loaded = dmpkit.CartesianDMP.from_json(d.to_json())
    back = pickle.loads(pickle.dumps(loaded))
    assert_same(back.open_loop(derivatives=True), loaded.open_loop(derivatives=True))


def test_bad_pickle_state(cdmp):
    cls, args, state = cdmp.__reduce__()
    e = cls(*args)
    with pytest.raises(TypeError, match="expects the dict"):
        e.__setstate__([1, 2])
    with pytest.raises(ValueError, match="lacks options"):
        e.__setstate__({})
    bad = dict(state, options=dict(state["options"], rhythmic=True))
    with pytest.raises(ValueError, match="do not match the pickled model"):
        e.__setstate__(bad)
    bad = dict(state, state=dict(state["state"], y=[0.0] * 5))
    with pytest.raises(ValueError, match=r"y must have shape \(6,\)"):
        e.__setstate__(bad)
    bad = dict(state, orientation=([2.0, 0, 0, 0], [1.0, 0, 0, 0]))
    with pytest.raises(ValueError, match="start orientation has norm 2"):
        e.__setstate__(bad)
    bad = dict(state, config=dict(state["config"], goal_y=[0, 0, 0, 0, 0, 0, 0]))
    with pytest.raises(ValueError, match=r"goal_y\[3:7\]"):
        e.__setstate__(bad)
    # a refused state leaves the object as it was (not imitated)
    with pytest.raises(ValueError, match="no model yet"):
        e.open_loop()
    e.__setstate__(state)
    assert_same(e.open_loop(), cdmp.open_loop())


def test_huge_and_tiny_quaternion_norms():
    T, Y = demo_y(dt=0.01)
    a, b = dmpkit.CartesianDMP(n_basis=10, dt=0.01), dmpkit.CartesianDMP(n_basis=10, dt=0.01)
    a.imitate(T, Y)
    big = Y.copy()
    big[:, 3:] *= 1e300  # squares overflow: normalised over the largest component
    b.imitate(T, big)
    np.testing.assert_allclose(b.open_loop()[1], a.open_loop()[1], rtol=0, atol=1e-12)
    q = qexp([0.3, -0.2, 0.1])
    a.configure(goal_orientation=1e250 * q)
    np.testing.assert_allclose(a.goal[1], q, atol=1e-15)
    a.configure(goal_y=np.r_[[0.0, 0.0, 0.0], 1e-3 * q])  # small but above 1e-6: normalised
    np.testing.assert_allclose(a.goal_y[3:], q, atol=1e-15)
    with pytest.raises(ValueError, match=r"goal_orientation has norm 1e-7: a quaternion must be nonzero \(norm >= 1e-6\)"):
        a.configure(goal_orientation=[1e-7, 0, 0, 0])
    y, v, w = a.step(orientation=1e300 * q)
    assert np.all(np.isfinite(y)) and abs(np.linalg.norm(y[3:]) - 1) < 1e-12


def test_a_step_that_overflows_is_an_error(cdmp):
    cdmp.reset()
    with pytest.raises(ValueError, match=r"the step overflows double precision at t = .*reset\(\) to start over"):
        for _ in range(3):
            out = cdmp.step(angular_velocity=[1e300, 0.0, 0.0])
            assert all(np.all(np.isfinite(a)) for a in out)
    cdmp.reset()
    assert all(np.all(np.isfinite(a)) for a in cdmp.step())


def test_the_arrays_of_movement_primitives():
    mp = pytest.importorskip("movement_primitives.dmp")
    T, Y = demo_y()
    ref = mp.CartesianDMP(execution_time=T[-1], dt=0.001, n_weights_per_dim=50)
    ref.imitate(T, Y)
    T_ref, Y_ref = ref.open_loop()
    d = dmpkit.CartesianDMP(n_basis=50, dt=0.001)
    d.imitate(T, Y)  # the same arrays in ...
    T2, Y2 = d.open_loop()  # ... and the same arrays out: (P,), (P, 7) x, y, z, qw, qx, qy, qz
    assert T2.shape == T_ref.shape and Y2.shape == Y_ref.shape
    # both reproduce the demonstration: movement_primitives 0.9.1 to 1.4e-2 m and 3.8e-2 rad
    # worst (measured), dmpkit to 1e-5 (test_reproduces_the_demonstrated_pose_path); a
    # column in another order would be off by the whole movement (0.4 m, 1.7 rad)
    assert np.abs(Y2[:, :3] - Y_ref[:, :3]).max() < 0.03
    assert angle(Y2[:, 3:], Y_ref[:, 3:]).max() < 0.08
