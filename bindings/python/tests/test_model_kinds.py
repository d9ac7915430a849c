"""dmpkit.from_json returns the class of each model-file kind.

tests/models holds one small model file of each kind the core writes, made by the command
line tool from short demonstrations (`dmp learn ... --basis 5 --dt 0.01`, with
`--canonical second-order`, `--local-frame`, `--kind rhythmic [--canonical hopf |
--fourier]`, `--kind cartesian`, `--kind cartesian-rhythmic`).
"""

import json
import pathlib
import re

import numpy as np
import pytest

import dmpkit

MODELS = pathlib.Path(__file__).parent / "models"

# kind -> its class, for the kinds the package runs
RUNS = {
    "discrete": dmpkit.DiscreteDMP,
    "rhythmic": dmpkit.RhythmicDMP,
    "cartesian": dmpkit.CartesianDMP,
    "cartesian_rhythmic": dmpkit.CartesianDMP,
}
# kind -> the core's name of it, which the refusal quotes
REFUSED = {
    "discrete_second_order": "discrete (second-order canonical system)",
    "discrete_local_frame": "discrete (local frame)",
    "rhythmic_hopf": "rhythmic (Hopf oscillator)",
    "rhythmic_fourier": "rhythmic (2-D Fourier input)",
}
CLASSES = (dmpkit.DiscreteDMP, dmpkit.RhythmicDMP, dmpkit.CartesianDMP)


def test_one_file_of_every_kind():
    kinds = sorted(json.loads(p.read_text())["kind"] for p in MODELS.glob("*.json"))
    assert kinds == sorted(list(RUNS) + list(REFUSED))


@pytest.mark.parametrize("kind", sorted(RUNS))
def test_from_json_returns_the_class_of_the_kind(kind):
    text = (MODELS / f"{kind}.json").read_text()
    assert json.loads(text)["kind"] == kind
    m = dmpkit.from_json(text)
    cls = RUNS[kind]
    assert type(m) is cls
    if cls is dmpkit.CartesianDMP:
        assert m.rhythmic == (kind == "cartesian_rhythmic")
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
            with pytest.raises(ValueError, match="load it with"):
                other.from_json(text)


@pytest.mark.parametrize("kind", sorted(REFUSED))
def test_kinds_without_a_python_class_are_refused_by_name(kind):
    text = (MODELS / f"{kind}.json").read_text()
    assert json.loads(text)["kind"] == kind
    name = REFUSED[kind]
    with pytest.raises(
        ValueError,
        match=re.escape(
            f"holds a {name} model: the Python package runs the kinds discrete, rhythmic, "
            "cartesian and cartesian_rhythmic"
        ),
    ):
        dmpkit.from_json(text)
    with pytest.raises(ValueError, match="the Python package runs"):
        dmpkit.DiscreteDMP.from_json(text)
    with pytest.raises(ValueError, match="not a Cartesian pose model"):
        dmpkit.CartesianDMP.from_json(text)
