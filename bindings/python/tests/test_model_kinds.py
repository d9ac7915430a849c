"""Every model kind of the core runs in Python: files, learning, stepping, pickling.

tests/models holds one small model file of each kind the core writes, made by the command
line tool from short demonstrations (`dmp learn ... --basis 5 --dt 0.01`, with
`--canonical second-order`, `--local-frame`, `--kind rhythmic [--canonical hopf |
--fourier]`, `--kind cartesian`, `--kind cartesian-rhythmic`).
"""

import csv
import json
import os
import pathlib
import pickle
import subprocess

import numpy as np
import pytest

import dmpkit
from conftest import discrete_demo, rhythmic_demo, rmse

MODELS = pathlib.Path(__file__).parent / "models"

# kind -> its class
CLASS = {
    "discrete": dmpkit.DiscreteDMP,
    "discrete_second_order": dmpkit.DiscreteDMP,
    "discrete_local_frame": dmpkit.DiscreteDMP,
    "rhythmic": dmpkit.RhythmicDMP,
    "rhythmic_hopf": dmpkit.RhythmicDMP,
    "rhythmic_fourier": dmpkit.RhythmicDMP,
    "cartesian": dmpkit.CartesianDMP,
    "cartesian_rhythmic": dmpkit.CartesianDMP,
}
JOINT = sorted(k for k, c in CLASS.items() if c is not dmpkit.CartesianDMP)
CLASSES = (dmpkit.DiscreteDMP, dmpkit.RhythmicDMP, dmpkit.CartesianDMP)
# the constructor options of each kind
OPTIONS = {
    "discrete": {},
    "discrete_second_order": {"canonical": "second_order"},
    "discrete_local_frame": {"local_frame": True},
    "rhythmic": {},
    "rhythmic_hopf": {"oscillator": "hopf"},
    "rhythmic_fourier": {"fourier": True},
}


def load(kind):
    return (MODELS / f"{kind}.json").read_text()


def test_one_file_of_every_kind():
    kinds = sorted(json.loads(p.read_text())["kind"] for p in MODELS.glob("*.json"))
    assert kinds == sorted(CLASS)


@pytest.mark.parametrize("kind", sorted(CLASS))
def test_from_json_returns_the_class_of_the_kind(kind):
    text = load(kind)
    assert json.loads(text)["kind"] == kind
    m = dmpkit.from_json(text)
    cls = CLASS[kind]
    assert type(m) is cls
    if cls is dmpkit.CartesianDMP:
        assert m.rhythmic == (kind == "cartesian_rhythmic")
    else:
        assert m.kind == kind
    # the class's own loader gives the same model, and the file round-trips
    same = cls.from_json(text)
    for a, b in zip(m.open_loop(), same.open_loop()):
        np.testing.assert_array_equal(a, b)
    back, orig = json.loads(m.to_json()), json.loads(text)
    if kind == "cartesian_rhythmic":
        # the anchor (a mean orientation) is normalised again on loading: an ulp apart
        np.testing.assert_allclose(back.pop("orientation")["goal"], orig.pop("orientation")["goal"], rtol=0, atol=1e-15)
    assert back == orig
    out = m.open_loop()
    assert all(np.all(np.isfinite(a)) for a in out)
    # the other classes refuse it and name the loader to use
    for other in CLASSES:
        if other is not cls:
            with pytest.raises(ValueError, match="load it with|not a Cartesian pose model"):
                other.from_json(text)


@pytest.mark.parametrize("kind", JOINT)
def test_loaded_model_reloads_and_unpickles_bit_for_bit(kind):
    m = dmpkit.from_json(load(kind))
    want = m.open_loop(derivatives=True)
    for other in (dmpkit.from_json(m.to_json()), pickle.loads(pickle.dumps(m))):
        assert type(other) is type(m) and other.kind == kind
        for a, b in zip(other.open_loop(derivatives=True), want):
            np.testing.assert_array_equal(a, b)
    # the options of the kind follow the model
    opts = OPTIONS[kind]
    for k, v in opts.items():
        assert getattr(m, k) == v
    assert (kind in repr(m)) == bool(opts)


def cli():
    """The dmp executable: $DMPKIT_CLI or the repository's target/release/dmp."""
    path = os.environ.get("DMPKIT_CLI") or pathlib.Path(__file__).resolve().parents[3] / "target/release/dmp"
    return str(path) if pathlib.Path(path).is_file() else None


@pytest.mark.skipif(cli() is None, reason="no dmp executable (set DMPKIT_CLI or build the CLI)")
@pytest.mark.parametrize("kind", JOINT)
def test_the_cli_rollout_equals_python(kind, tmp_path):
    out = tmp_path / "r.csv"
    subprocess.run([cli(), "rollout", str(MODELS / f"{kind}.json"), "-o", str(out)], check=True, capture_output=True)
    with open(out) as fh:
        data = np.array(list(csv.reader(fh))[1:], dtype=float)
    m = dmpkit.from_json(load(kind))
    T, Y, YD, YDD = m.open_loop(derivatives=True)
    d = Y.shape[1]
    cli_arrays = [data[:, 1 + k * d : 1 + (k + 1) * d] for k in range(3)]
    # the CSV's numbers are the shortest decimal that reads back as the same double
    np.testing.assert_array_equal(data[:, 0], T)
    if kind == "discrete_local_frame":
        # the core replays a local-frame model whole, as open_loop() does
        for a, b in zip(cli_arrays, (Y, YD, YDD)):
            np.testing.assert_array_equal(a, b)
        return
    # `dmp rollout` steps the model (Model::rollout_with): step() bit for bit, and
    # open_loop() (the batched rollout) as closely as step() follows it
    m.reset()
    steps = [m.step() for _ in range(len(T) - 1)]
    for k, (a, b) in enumerate(zip(cli_arrays, (Y, YD, YDD))):
        np.testing.assert_array_equal(a[1:], np.array([s[k] for s in steps]))
        np.testing.assert_allclose(a, b, rtol=0, atol=1e-11 * np.abs(b).max())


def looped(n=1001, angle=0.6):
    """The Figure 14 shape (frames.rs): (0, 0) to (1, 0) with a loop, rotated by `angle`."""
    t = np.linspace(0.0, 1.0, n)
    s = t**3 * (10 - 15 * t + 6 * t * t)
    a, b = s + 0.25 * np.sin(2 * np.pi * s), 0.25 * (1 - np.cos(2 * np.pi * s))
    c, si = np.cos(angle), np.sin(angle)
    return t, np.stack([c * a - si * b, si * a + c * b], axis=1)


def learned(kind):
    """A model of `kind` learned from a smooth demonstration, and the demonstration."""
    opts = OPTIONS[kind]
    if kind == "discrete_local_frame":
        T, Y = looped()
        m = dmpkit.DiscreteDMP(2, n_basis=30, **opts)
    elif kind.startswith("discrete"):
        T, Y = discrete_demo(2)
        m = dmpkit.DiscreteDMP(2, n_basis=30, **opts)
    else:
        T, Y = rhythmic_demo(duration=3.0)
        m = dmpkit.RhythmicDMP(1, n_basis=20, **opts)
    m.imitate(T, Y)
    return m, T, Y


# Reproduction bounds, relative to the demonstration's range, from the Rust tests of each
# kind: variants.rs (second order: RMSE < 0.05 on the Figure 1 reach of range ~1; Fourier:
# < 0.03 of the range; the phase oscillator's reproduction ≪ 1 %), frames.rs (local frame:
# < 0.02 on a shape of range ~1). The Hopf oscillator grows from rest at the start, so its
# cycle is compared once settled (variants.rs compares its settled extent to 1 %).
BOUND = {
    "discrete": 0.01,
    "discrete_second_order": 0.05,
    "discrete_local_frame": 0.02,
    "rhythmic": 0.01,
    "rhythmic_hopf": 0.03,
    "rhythmic_fourier": 0.03,
}


@pytest.mark.parametrize("kind", JOINT)
def test_imitate_reproduces_the_demonstration(kind):
    m, T, Y = learned(kind)
    assert m.kind == kind and m.imitated
    t, y = m.open_loop(dt=T[1] - T[0], duration=T[-1] - T[0])
    assert y.shape == Y.shape
    span = np.ptp(Y, axis=0).max()
    if kind == "rhythmic_hopf":
        # the last period, after the oscillator settled on its limit cycle
        k = len(T) - int(round(m.period / (T[1] - T[0])))
        e = rmse(y[k:], Y[k:])
    else:
        e = rmse(y, Y)
    assert e < BOUND[kind] * span, f"{kind}: RMSE {e:.3e} of range {span:.3f}"
    assert m.fit_report is not None


@pytest.mark.parametrize("kind", [k for k in JOINT if k != "discrete_local_frame"])
def test_step_equals_open_loop(kind):
    m, _, _ = learned(kind)
    T, Y, YD, YDD = m.open_loop(derivatives=True)
    m.reset()
    out = [m.step() for _ in range(len(T) - 1)]
    for k, want in enumerate((Y, YD, YDD)):
        got = np.array([o[k] for o in out])
        scale = max(np.abs(want).max(), 1e-300)
        np.testing.assert_allclose(got, want[1:], rtol=0, atol=1e-11 * scale)


@pytest.mark.parametrize("kind", JOINT)
def test_learned_model_round_trips(kind):
    m, _, _ = learned(kind)
    m.configure(tau=1.3 * m.tau)
    want = m.open_loop()
    # the file holds the learned model: the reload runs it at the learned tau
    back = type(m).from_json(m.to_json())
    assert back.kind == kind
    m.configure(tau=back.tau)
    for a, b in zip(back.open_loop(), m.open_loop()):
        np.testing.assert_array_equal(a, b)
    # a pickle keeps the configuration too
    m.configure(tau=1.3 * back.tau)
    p = pickle.loads(pickle.dumps(m))
    assert p.kind == kind
    for a, b in zip(p.open_loop(), want):
        np.testing.assert_array_equal(a, b)
    # so does the pickle of one not learned yet
    fresh = pickle.loads(pickle.dumps(type(m)(m.n_dims, **OPTIONS[kind])))
    assert fresh.kind == kind and not fresh.imitated


def test_local_frame_rotates_and_scales_to_a_new_goal():
    m, T, Y = learned("discrete_local_frame")
    _, base = m.open_loop()
    # a goal twice as far, a quarter turn on: the movement rotated and zoomed (frames.rs)
    g = 2.0 * np.array([[0.0, -1.0], [1.0, 0.0]]) @ Y[-1]
    m.configure(start_y=[0.0, 0.0], goal_y=g)
    _, y = m.open_loop()
    want = 2.0 * base @ np.array([[0.0, 1.0], [-1.0, 0.0]])
    np.testing.assert_allclose(y, want, rtol=0, atol=1e-9)


def test_local_frame_refuses_what_the_core_runs_in_world_coordinates_only():
    m, _, _ = learned("discrete_local_frame")
    name = r"discrete \(local frame\)"
    with pytest.raises(ValueError, match=rf"step\(\) is not available for a {name} model"):
        m.step()
    with pytest.raises(ValueError, match=name):
        m.open_loop(obstacles=dmpkit.Obstacles([[0.5, 0.5]]))
    with pytest.raises(ValueError, match=name):
        m.open_loop(max_velocity=[1.0, 1.0])
    with pytest.raises(ValueError, match=name):
        m.configure(goal_yd=[0.1, 0.0])


@pytest.mark.parametrize("kind", ["discrete_second_order", "discrete_local_frame"])
def test_sequences_and_optimizers_name_the_kind_they_do_not_run(kind):
    m, _, _ = learned(kind)
    with pytest.raises(ValueError, match=r"dmps\[0\]: a Sequence is not available for a discrete \("):
        dmpkit.Sequence([m])
    with pytest.raises(ValueError, match=r"dmps\[0\]: rollout_batch is not available for a discrete \("):
        dmpkit.rollout_batch([m])
    with pytest.raises(ValueError, match=r"policy improvement is not available for a discrete \("):
        dmpkit.Optimizer(m)


@pytest.mark.parametrize(
    "cls, kwargs, message",
    [
        (dmpkit.DiscreteDMP, {"canonical": "second_order", "local_frame": True}, "local_frame=True applies to"),
        (dmpkit.DiscreteDMP, {"canonical": "phase"}, "canonical must be 'exponential'"),
        (dmpkit.DiscreteDMP, {"canonical": "second_order", "alpha_x": 3.0}, "takes alpha_v"),
        (dmpkit.DiscreteDMP, {"alpha_v": 20.0}, "alpha_v applies to canonical='second_order'"),
        (dmpkit.DiscreteDMP, {"canonical": "second_order", "alpha_v": -1.0}, "alpha_v"),
        (dmpkit.DiscreteDMP, {"local_frame": True, "scaling": "goal_offset"}, "drop scaling"),
        (dmpkit.DiscreteDMP, {"canonical": "second_order", "final_velocity": True}, "final_velocity=True applies"),
        (dmpkit.DiscreteDMP, {"local_frame": True, "final_velocity": True}, "final_velocity=True applies"),
        (dmpkit.RhythmicDMP, {"oscillator": "hopf", "fourier": True}, "fourier=True applies to"),
        (dmpkit.DiscreteDMP, {"local_frame": True, "n_dims": 4}, "needs 2 or 3 DOFs"),
        (dmpkit.RhythmicDMP, {"oscillator": "exponential"}, "oscillator must be 'phase'"),
    ],
)
def test_combinations_the_cli_refuses_are_refused(cls, kwargs, message):
    kwargs = {"n_dims": 2, **kwargs}
    with pytest.raises(ValueError, match=message):
        cls(**kwargs)


def test_pickle_of_the_wrong_family_is_refused():
    r = dmpkit.from_json(load("rhythmic_hopf"))
    cls, args, state = r.__reduce__()
    d = dmpkit.DiscreteDMP(1)
    with pytest.raises(ValueError, match=r"pickled DiscreteDMP holds a rhythmic \(Hopf oscillator\) model"):
        d.__setstate__(state)


def test_second_order_alpha_v_is_learned_kept_and_pickled():
    T, Y = discrete_demo(2)
    fast = dmpkit.DiscreteDMP(2, n_basis=30, canonical="second_order", alpha_v=40.0)
    fast.imitate(T, Y)
    default = learned("discrete_second_order")[0]
    assert json.loads(fast.to_json())["constants"]["alpha_v"] == 40.0
    assert json.loads(default.to_json())["constants"]["alpha_v"] == 25.0  # alpha_z
    assert not np.array_equal(fast.weights, default.weights)
    for other in (pickle.loads(pickle.dumps(fast)), dmpkit.DiscreteDMP.from_json(fast.to_json())):
        other.imitate(T, Y)
        np.testing.assert_array_equal(other.weights, fast.weights)


def test_local_frame_start_yd_is_the_replay_start_velocity():
    m, _, _ = learned("discrete_local_frame")
    m.configure(start_y=[0.0, 0.0], goal_y=[-1.0, 2.0])
    np.testing.assert_array_equal(m.start_yd, m.open_loop(derivatives=True)[2][0])
    m.configure(start_yd=[0.3, -0.2])
    np.testing.assert_allclose(m.open_loop(derivatives=True)[2][0], [0.3, -0.2], rtol=0, atol=1e-12)
    np.testing.assert_allclose(m.start_yd, [0.3, -0.2], rtol=0, atol=1e-12)


def test_fourier_weights_hold_a_cosine_and_a_sine_per_kernel():
    m = learned("rhythmic_fourier")[0]
    assert m.n_basis == 20 and m.weights.shape == (1, 40)
    w = m.weights
    m.weights = 2 * w
    np.testing.assert_array_equal(m.weights, 2 * w)
