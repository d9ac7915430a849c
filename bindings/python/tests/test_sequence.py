"""Sequences of primitives without stops (docs/MODEL.md §13) and discrete DMPs that end in
motion, configure(goal_yd=...) (moving goal, docs/MODEL.md §12)."""

import csv
import os
import pathlib
import pickle
import subprocess

import numpy as np
import pytest

import dmpkit

DT = 0.002


def primitive(a, b, bump, n_basis=20):
    """A 2-D minimum-jerk reach from a to b with a sideways bump, 1 s (the Rust tests')."""
    t = np.linspace(0.0, 1.0, int(round(1.0 / DT)) + 1)
    s = t**3 * (10 - 15 * t + 6 * t * t)
    e = bump * np.sin(np.pi * t) ** 2
    a, b = np.asarray(a, float), np.asarray(b, float)
    Y = np.stack(
        [a[0] + s * (b[0] - a[0]) - e * (b[1] - a[1]), a[1] + s * (b[1] - a[1]) + e * (b[0] - a[0])],
        axis=1,
    )
    d = dmpkit.DiscreteDMP(2, n_basis=n_basis, dt=DT)
    d.imitate(t, Y)
    return d


def reach_pass_place():
    return [
        primitive([0.0, 0.0], [0.5, 0.4], 0.1),
        primitive([0.5, 0.4], [0.9, 0.5], 0.0),
        primitive([0.9, 0.5], [1.2, 0.1], -0.1),
    ]


def at(t, dt=DT):
    return int(round(t / dt))


def test_junctions_are_continuous_and_the_end_is_at_rest():
    seq = dmpkit.Sequence(reach_pass_place())
    assert len(seq) == seq.n_segments == 3 and seq.n_dims == 2
    T, Y, YD, YDD = seq.open_loop(derivatives=True)
    Ts, _, YDs, _ = seq.open_loop(derivatives=True, stops=True)
    np.testing.assert_allclose(np.diff(T), DT, rtol=1e-9)  # one grid, junctions on it
    assert abs(T[-1] - 3.5) < 1e-9  # τ + τ + 1.5 τ
    speed = np.linalg.norm(YD, axis=1)
    peak_v, peak_a = speed.max(), np.abs(YDD).max()
    # positions: no sample moves further than the peak speed allows in one step (1 %,
    # the Rust test's margin for the discrete step against the sampled peak)
    assert np.abs(np.diff(Y, axis=0)).max() <= 1.01 * peak_v * DT
    # velocities: no step changes yd by more than the peak acceleration allows (1 %)
    assert np.abs(np.diff(YD, axis=0)).max() / DT <= 1.01 * peak_a
    goals = seq.goals
    via = seq.via_velocities
    for i, k in enumerate([at(1.0), at(2.0)]):
        # passing, not stopping: at least a fifth of the peak speed (docs/MODEL.md §13)
        assert speed[k] > 0.2 * peak_v
        # the junction passes its goal with its via velocity: docs/MODEL.md §12 meets other
        # goals and final velocities to 1e-4 in position and 2e-3 in velocity; 10x and 5x
        # that here (measured: 1e-5 and 2e-4)
        np.testing.assert_allclose(Y[k], goals[i], rtol=0, atol=1e-3)
        np.testing.assert_allclose(YD[k], via[i], rtol=0, atol=1e-2)
    # the last segment ends at rest at its goal (the Rust test's bounds)
    np.testing.assert_allclose(Y[-1], goals[2], atol=5e-3)
    assert speed[-1] < 0.01 * peak_v
    np.testing.assert_array_equal(via[2], [0.0, 0.0])
    # with stops the speed at the first junction (1.5 s) falls to (nearly) 0, and it is longer
    assert np.linalg.norm(YDs[at(1.5)]) < 0.02 * peak_v
    assert Ts[-1] > T[-1]
    # derivatives=False: the same positions
    T2, Y2 = seq.open_loop()
    np.testing.assert_array_equal(Y2, Y)


def test_one_primitive_is_the_ordinary_open_loop_to_rest():
    d = primitive([0.0, 0.0], [1.0, 1.0], 0.2)
    d.configure(start_yd=[0.0, 0.0])  # the sequence starts at rest
    T, Y, YD, _ = dmpkit.Sequence([d]).open_loop(derivatives=True)
    T0, Y0, YD0, _ = d.open_loop(duration=1.5, derivatives=True)
    np.testing.assert_array_equal(Y, Y0)  # bit for bit: the same core rollout
    np.testing.assert_array_equal(YD, YD0)


def test_configured_goals_tau_and_start_are_taken():
    a, b = primitive([0.0, 0.0], [0.5, 0.4], 0.1), primitive([0.5, 0.4], [0.9, 0.5], 0.0)
    a.configure(start_y=[0.1, -0.1], goal_y=[0.6, 0.5])
    b.configure(tau=2.0)
    seq = dmpkit.Sequence([a, b], goals=[None, [1.5, 0.0]])
    np.testing.assert_array_equal(seq.start_y, [0.1, -0.1])
    np.testing.assert_array_equal(seq.goals, [[0.6, 0.5], [1.5, 0.0]])
    T, Y = seq.open_loop(dt=0.001)
    np.testing.assert_array_equal(Y[0], [0.1, -0.1])
    assert abs(T[-1] - (1.0 + 1.5 * 2.0)) < 1e-9  # b runs 1.5 × its configured tau
    np.testing.assert_allclose(Y[-1], [1.5, 0.0], atol=5e-3)
    np.testing.assert_allclose(Y[at(1.0, 0.001)], [0.6, 0.5], atol=2e-2)
    # a copy: later changes to the DiscreteDMP do not reach the sequence
    a.configure(goal_y=[3.0, 3.0])
    np.testing.assert_array_equal(seq.open_loop(dt=0.001)[1], Y)


def cli():
    """The dmp executable: $DMPKIT_CLI or the repository's target/release/dmp."""
    path = os.environ.get("DMPKIT_CLI") or pathlib.Path(__file__).resolve().parents[3] / "target/release/dmp"
    return str(path) if pathlib.Path(path).is_file() else None


@pytest.mark.skipif(cli() is None, reason="no dmp executable (set DMPKIT_CLI or build the CLI)")
def test_equals_the_rust_cli(tmp_path):
    dmps = reach_pass_place()
    files = []
    for i, d in enumerate(dmps):
        f = tmp_path / f"m{i}.json"
        f.write_text(d.to_json())
        files.append(str(f))
    out = tmp_path / "seq.csv"
    subprocess.run([cli(), "sequence", *files, "-o", str(out), "--goal", "1:1.0,0.8"], check=True, capture_output=True)
    with open(out) as fh:
        rows = list(csv.reader(fh))
    data = np.array(rows[1:], dtype=float)
    T, Y, YD, YDD = dmpkit.Sequence(dmps, goals=[None, [1.0, 0.8], None]).open_loop(derivatives=True)
    assert data.shape == (len(T), 7)
    # the CSV's numbers are the shortest decimal that reads back as the same double
    np.testing.assert_array_equal(data[:, 0], T)
    np.testing.assert_array_equal(data[:, 1:3], Y)
    np.testing.assert_array_equal(data[:, 3:5], YD)
    np.testing.assert_array_equal(data[:, 5:7], YDD)


def test_sequence_errors():
    a = primitive([0.0, 0.0], [0.5, 0.4], 0.1)
    with pytest.raises(ValueError, match="empty"):
        dmpkit.Sequence([])
    one = dmpkit.DiscreteDMP(1)
    one.imitate(np.linspace(0, 1, 101), np.linspace(0, 1, 101))
    with pytest.raises(ValueError, match=r"dmps\[1\] has n_dims=1, dmps\[0\] has n_dims=2"):
        dmpkit.Sequence([a, one])
    with pytest.raises(ValueError, match=r"dmps\[1\] has not learned anything yet"):
        dmpkit.Sequence([a, dmpkit.DiscreteDMP(2)])
    with pytest.raises(TypeError, match=r"dmps\[0\] must be a DiscreteDMP"):
        dmpkit.Sequence([dmpkit.RhythmicDMP(2)])
    with pytest.raises(ValueError, match="goals has 2 entries for 1 segments"):
        dmpkit.Sequence([a], goals=[None, None])
    with pytest.raises(ValueError, match=r"goals\[0\] must have shape \(2,\)"):
        dmpkit.Sequence([a], goals=[[1.0]])
    with pytest.raises(ValueError, match=r"goals\[0\]\[1\] is NaN"):
        dmpkit.Sequence([a], goals=[[1.0, float("nan")]])
    with pytest.raises(ValueError, match="dt"):
        dmpkit.Sequence([a]).open_loop(dt=-1.0)


# ---------------------------------------------------------------------------------------
# configure(goal_yd=...)


def test_goal_yd_zero_or_unset_is_the_ordinary_dmp_bit_for_bit():
    d = primitive([0.0, 0.0], [1.0, 0.5], 0.2)
    plain = d.open_loop(derivatives=True)
    np.testing.assert_array_equal(d.goal_yd, [0.0, 0.0])
    for gd in ([0.0, 0.0], None, [-0.0, 0.0]):
        d.configure(goal_yd=gd)
        for a, b in zip(d.open_loop(derivatives=True), plain):
            np.testing.assert_array_equal(a, b)
    d.configure(goal_yd=[0.3, 0.0])
    d.configure(tau=1.0)  # not given: unchanged
    np.testing.assert_array_equal(d.goal_yd, [0.3, 0.0])
    d.configure(goal_yd=None)
    for a, b in zip(d.open_loop(derivatives=True), plain):
        np.testing.assert_array_equal(a, b)


def test_goal_yd_is_reached_at_tau():
    d = primitive([0.0, 0.0], [1.0, 0.5], 0.2)
    d.configure(start_yd=[0.0, 0.0])
    gd = np.array([0.6, -0.4])
    d.configure(goal_yd=gd)
    np.testing.assert_array_equal(d.goal_yd, gd)
    T, Y, YD, YDD = d.open_loop(derivatives=True)
    assert abs(T[-1] - d.tau) < 1e-12
    # eq. 12.1 in y − ġ t is the ordinary DMP towards g − ġ τ from ẏ0 − ġ (docs/MODEL.md
    # §12): the same rollout, up to the rounding of adding ġ t back (1e-12)
    o = primitive([0.0, 0.0], [1.0, 0.5], 0.2)
    o.configure(goal_y=d.goal_y - gd * d.tau, start_yd=-gd)
    T0, Y0, YD0, _ = o.open_loop(derivatives=True)
    np.testing.assert_allclose(Y - gd * T[:, None], Y0, rtol=0, atol=1e-12)
    np.testing.assert_allclose(YD - gd, YD0, rtol=0, atol=1e-12)
    # so the end errors are the ordinary DMP's residual at t = τ (its phase x(τ) =
    # e^(−α_x) is not 0): the Rust final-velocity test's bounds for a forcing term learned
    # from rest, 1e-2 in position and 2e-2 in velocity
    np.testing.assert_allclose(Y[-1], d.goal_y, atol=1e-2)
    np.testing.assert_allclose(YD[-1], gd, atol=2e-2)
    # and the end is in motion, unlike the ordinary DMP's
    assert np.linalg.norm(YD[-1]) > 0.5 * np.linalg.norm(gd)
    # past τ it keeps moving with ġ (the inner DMP settles): yd → ġ
    _, _, YDl, _ = d.open_loop(duration=3.0, derivatives=True)
    np.testing.assert_allclose(YDl[-1], gd, atol=1e-3)


def stepped(d, n):
    """Positions and velocities of reset() then n steps, the start included."""
    d.reset()
    y, yd = [d.current_y.copy()], [d.current_yd.copy()]
    for _ in range(n):
        a, b, _ = d.step()
        y.append(a.copy())
        yd.append(b.copy())
    return np.array(y), np.array(yd)


def test_step_honours_goal_yd_and_pickle_keeps_it():
    d = primitive([0.0, 0.0], [1.0, 0.5], 0.2)
    d.configure(goal_yd=[0.5, -0.2], goal_y=[1.2, 0.4])
    T, Y, YD, _ = d.open_loop(derivatives=True)
    y, yd = stepped(d, len(T) - 1)
    np.testing.assert_allclose(y, Y, rtol=0, atol=1e-12)  # stepping = open_loop
    np.testing.assert_allclose(yd, YD, rtol=0, atol=1e-12)
    np.testing.assert_allclose(yd[-1], [0.5, -0.2], atol=2e-2)
    # goal_yd changed while step() runs: position and velocity stay continuous
    d.reset()
    for _ in range(250):
        d.step()
    before = (d.current_y.copy(), d.current_yd.copy())
    d.configure(goal_yd=[0.0, 0.0])
    a, b, _ = d.step()
    assert np.abs(a - before[0]).max() < 5 * DT and np.abs(b - before[1]).max() < 0.05
    for _ in range(len(T) - 251):
        a, b, _ = d.step()
    np.testing.assert_allclose(b, [0.0, 0.0], atol=5e-2)
    e = pickle.loads(pickle.dumps(d))
    np.testing.assert_array_equal(e.goal_yd, [0.0, 0.0])
    d.configure(goal_yd=[0.5, 0.5])
    e = pickle.loads(pickle.dumps(d))
    np.testing.assert_array_equal(e.goal_yd, [0.5, 0.5])
    for a, b in zip(e.open_loop(derivatives=True), d.open_loop(derivatives=True)):
        np.testing.assert_array_equal(a, b)
    with pytest.raises(ValueError, match="goal_yd, max_velocity and max_acceleration do not combine"):
        d.step(coupling_t=[0.1, 0.0])
    d.imitate(*d.open_loop())  # imitate resets the configuration
    np.testing.assert_array_equal(d.goal_yd, [0.0, 0.0])


def test_sequence_step_equals_open_loop():
    seq = dmpkit.Sequence(reach_pass_place())
    for stops in [False, True]:
        T, Y, YD, YDD = seq.open_loop(derivatives=True, stops=stops)
        seq.reset(stops=stops)
        assert seq.t == 0.0 and seq.segment == 0 and not seq.finished
        rows = [seq.step() for _ in range(len(T) - 1)]
        assert seq.finished and seq.segment == 2
        np.testing.assert_allclose(seq.t, T[-1], atol=1e-12)
        y = np.array([r[0] for r in rows])
        yd = np.array([r[1] for r in rows])
        ydd = np.array([r[2] for r in rows])
        np.testing.assert_allclose(y, Y[1:], rtol=0, atol=1e-12)
        np.testing.assert_allclose(yd, YD[1:], rtol=0, atol=1e-12)
        np.testing.assert_allclose(ydd, YDD[1:], rtol=0, atol=1e-9)
    with pytest.raises(ValueError, match="dt"):
        seq.reset(dt=-1.0)


def test_goal_yd_errors():
    d = primitive([0.0, 0.0], [1.0, 0.5], 0.2)
    with pytest.raises(ValueError, match=r"goal_yd must have shape \(2,\)"):
        d.configure(goal_yd=[1.0])
    with pytest.raises(ValueError, match=r"goal_yd\[0\] is NaN"):
        d.configure(goal_yd=[float("nan"), 0.0])
    d.configure(goal_yd=[0.5, 0.0])
    with pytest.raises(ValueError, match="goal_yd .* cannot be combined"):
        d.open_loop(max_velocity=[1.0, 1.0])
    with pytest.raises(ValueError, match="goal_yd .* cannot be combined"):
        d.open_loop(obstacles=dmpkit.Obstacles([[0.5, 0.5]]))
    with pytest.raises(ValueError, match="has not learned"):
        dmpkit.DiscreteDMP(2).configure(goal_yd=[0.0, 0.0])
    with pytest.raises(ValueError, match=r"dmps\[0\] has a goal_yd"):
        dmpkit.rollout_batch([d])


def test_stubs_declare_the_sequence_and_goal_yd():
    import ast
    import inspect

    from conftest import stub_classes, stub_method, stub_new_params

    classes = stub_classes()
    assert stub_new_params(classes["Sequence"]) == list(inspect.signature(dmpkit.Sequence).parameters)
    a = stub_method(classes["Sequence"], "open_loop").args
    assert [x.arg for x in a.args[1:] + a.kwonlyargs] == list(inspect.signature(dmpkit.Sequence.open_loop).parameters)[1:]
    a = stub_method(classes["DiscreteDMP"], "configure").args
    runtime = list(inspect.signature(dmpkit.DiscreteDMP.configure).parameters)[1:]
    assert [x.arg for x in a.kwonlyargs] == runtime and "goal_yd" in runtime
    members = {n.name for n in classes["Sequence"].body if isinstance(n, ast.FunctionDef)}
    assert {n for n in dir(dmpkit.Sequence) if not n.startswith("_")} <= members


def moving_demo(v):
    """A 2-D reach that ends in motion with velocity v (minimum jerk plus v t³/3), 1 s."""
    t = np.linspace(0.0, 1.0, 501)
    s = t**3 * (10 - 15 * t + 6 * t * t)
    c = t**3 / 3.0
    return t, np.stack([0.5 * s + v[0] * c, 0.4 * s + v[1] * c], axis=1)


def test_final_velocity_is_kept_by_the_model():
    T, Y = moving_demo([0.6, -0.3])
    plain = dmpkit.DiscreteDMP(2, dt=DT)
    plain.imitate(T, Y)
    np.testing.assert_array_equal(plain.goal_yd, [0.0, 0.0])  # default: unchanged
    assert "goal_velocity" not in plain.to_json()
    d = dmpkit.DiscreteDMP(2, dt=DT, final_velocity=True)
    d.imitate(T, Y)
    np.testing.assert_allclose(d.goal_yd, [0.6, -0.3], atol=1e-3)  # the stored ġ
    np.testing.assert_allclose(d.goal_y, Y[-1], atol=1e-9)  # the goal reached at tau
    _, Yo, YDo, _ = d.open_loop(derivatives=True)
    np.testing.assert_allclose(YDo[-1], d.goal_yd, atol=1e-2 * 0.6)
    np.testing.assert_allclose(Yo, Y, atol=1e-3)
    # the file and pickle keep it; the CLI's file format
    e = dmpkit.DiscreteDMP.from_json(d.to_json())
    np.testing.assert_array_equal(e.goal_yd, d.goal_yd)
    np.testing.assert_array_equal(e.open_loop()[1], Yo)
    f = pickle.loads(pickle.dumps(d))
    np.testing.assert_array_equal(f.open_loop()[1], Yo)
    # step() equals open_loop(); configure(goal_yd=...) overrides the stored one
    y, _ = stepped(d, len(Yo) - 1)
    np.testing.assert_allclose(y, Yo, rtol=0, atol=1e-12)
    d.configure(goal_yd=[0.0, 0.0])
    _, _, YD0, _ = d.open_loop(derivatives=True, duration=1.5)
    np.testing.assert_allclose(YD0[-1], [0.0, 0.0], atol=1e-2)
