"""Adaptive frequency and phase locking (paper eq. 3.7, Figure 10) of a RhythmicDMP to a
rhythm heard only as beat events: AdaptiveFrequency + BeatTracker on the core's terms."""

import pickle

import numpy as np
import pytest

import dmpkit
from conftest import stub_classes, stub_method, stub_new_params

PI = np.pi


def wrap_pi(a):
    return (a + PI) % (2 * PI) - PI


def drum_dmp():
    """Figure 10's drumming pattern: one slow beat and two quick ones per 1 s period."""

    def bump(p, c, w):
        d = wrap_pi(2 * PI * p - 2 * PI * c)
        return np.exp(-d * d / (2 * w * w))

    T = np.linspace(0.0, 3.0, 3001)
    Y = bump(T, 0.0, 0.6) - 0.5 * bump(T, 0.55, 0.25) - 0.5 * bump(T, 0.75, 0.25)
    dmp = dmpkit.RhythmicDMP(n_dims=1, n_basis=30)
    dmp.imitate(T, Y[:, None])
    dmp.reset()
    return dmp


def test_locks_to_a_speeding_up_metronome_from_its_beats():
    dmp = drum_dmp()
    assert dmp.period == pytest.approx(1.0, abs=1e-3)
    lock, beats = dmpkit.AdaptiveFrequency(10.0), dmpkit.BeatTracker()
    dt, theta, n_beats, errors = 0.001, 0.0, 0, []
    t_end = 160.0
    for k in range(int(t_end / dt)):
        t = k * dt
        # metronome: 0.15 Hz for 20 s, then a smooth geometric ramp to 0.5 Hz at 140 s
        u = min(max((t - 20.0) / 120.0, 0.0), 1.0)
        f = 0.15 * (0.5 / 0.15) ** (u * u * (3 - 2 * u))
        before, theta = theta, theta + 2 * PI * f * dt
        if k == 0 or np.floor(theta / (2 * PI)) > np.floor(before / (2 * PI)):
            beats.beat(t)
            n_beats += 1
            if n_beats >= 3:
                errors.append(abs(wrap_pi(dmp.phase)))
        est = beats.estimate(t)
        if est is not None:
            lock.set_external(*est)
        dmp.step(frequency=lock)
    # Locked from the third beat (two beats give the tempo): the bounds of the Rust core's
    # Figure 10 test, same schedule (measured here: 0.0009 rad at the third beat, worst
    # 0.103 rad where the beat-to-beat tempo changes by up to 6 %).
    assert errors[0] < 0.01, errors[:3]
    assert max(errors) < 0.15, max(errors)
    # at the end it runs at the metronome's 0.5 Hz: ω times the learned 1 Hz
    assert lock.omega == pytest.approx(0.5, abs=2e-3)
    assert len(errors) > 10


def test_without_a_rhythm_omega_stays_and_waveform_is_kept():
    dmp = drum_dmp()
    ref = drum_dmp()
    lock = dmpkit.AdaptiveFrequency(omega=1.0)
    # no external rhythm: ω = 1 replays the learned movement (the same steps to rounding)
    for _ in range(1500):
        y, _, _ = dmp.step(frequency=lock)
        y_ref, _, _ = ref.step()
        assert y[0] == pytest.approx(y_ref[0], abs=1e-12)
    assert lock.omega == 1.0
    # ω = 0.5 plays the same waveform at half the speed: after 2 s it is where the
    # learned one is after 1 s
    slow = drum_dmp()
    lock.omega = 0.5
    for _ in range(2000):
        ys, _, _ = slow.step(frequency=lock)
    fast = drum_dmp()
    for _ in range(1000):
        yf, _, _ = fast.step()
    assert ys[0] == pytest.approx(yf[0], abs=2e-3)
    assert slow.phase == pytest.approx(fast.phase, abs=1e-9)


def test_beat_tracker_estimates():
    b = dmpkit.BeatTracker()
    assert b.estimate(0.0) is None and b.predicted_period is None
    b.beat(0.0)
    assert b.estimate(0.5) is None
    b.beat(2.0)
    phase, w = b.estimate(2.5)
    assert b.predicted_period == 2.0 and w == pytest.approx(PI) and phase == pytest.approx(0.5 * PI)
    # a steady speed-up is extrapolated: intervals 2.0 then 1.5 predict 1.0
    b.beat(3.5)
    assert b.predicted_period == pytest.approx(1.0)
    assert repr(b) == "BeatTracker(predicted_period=1.0)"
    with pytest.raises(ValueError, match="t must be finite"):
        b.beat(np.nan)
    with pytest.raises(TypeError):
        pickle.dumps(b)


def test_adaptive_frequency_errors_and_pickling():
    for kw, msg in (
        ({"k_omega": -1.0}, "k_omega must be finite and ≥ 0"),
        ({"k_phi": np.inf}, "k_phi must be finite and ≥ 0"),
        ({"phase_offset": np.nan}, "phase_offset must be finite"),
        ({"omega": -0.1}, "omega must be finite and ≥ 0"),
    ):
        with pytest.raises(ValueError, match=msg):
            dmpkit.AdaptiveFrequency(**kw)
    lock = dmpkit.AdaptiveFrequency(4.0, k_phi=2.0, phase_offset=0.3, omega=0.7)
    with pytest.raises(ValueError, match="angular_frequency must be finite and ≥ 0"):
        lock.set_external(0.0, -1.0)
    with pytest.raises(ValueError, match="phase must be finite"):
        lock.set_external(np.inf, 1.0)
    with pytest.raises(ValueError, match="omega must be finite"):
        lock.omega = np.nan
    lock.set_external(1.0, 2 * PI)
    back = pickle.loads(pickle.dumps(lock))
    assert repr(back) == repr(lock) == "AdaptiveFrequency(k_omega=4.0, k_phi=2.0, phase_offset=0.3, omega=0.7)"
    # the external rhythm survives pickling: both copies step identically
    a, b = drum_dmp(), drum_dmp()
    for _ in range(200):
        assert np.array_equal(a.step(frequency=lock)[0], b.step(frequency=back)[0])
    assert lock.omega == back.omega != 0.7
    lock.clear_external()
    w = lock.omega
    a.step(frequency=lock)
    assert lock.omega == w
    assert dmpkit.AdaptiveFrequency(3.0).k_phi == 3.0
    # DiscreteDMP has no frequency locking
    assert "frequency" not in __import__("inspect").signature(dmpkit.DiscreteDMP.step).parameters


def test_stubs_declare_frequency_locking():
    import inspect

    classes = stub_classes()
    for cls in ("AdaptiveFrequency", "BeatTracker"):
        assert stub_new_params(classes[cls]) == list(inspect.signature(getattr(dmpkit, cls)).parameters)
    params = inspect.signature(dmpkit.RhythmicDMP.step).parameters
    assert params["frequency"].kind is inspect.Parameter.KEYWORD_ONLY
    assert "frequency" in {x.arg for x in stub_method(classes["RhythmicDMP"], "step").args.kwonlyargs}
