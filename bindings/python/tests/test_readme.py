"""The Python quick start of the top-level README runs as written."""

import pathlib
import re

import numpy as np

README = pathlib.Path(__file__).resolve().parents[3] / "README.md"


def python_blocks(text):
    """The ```python blocks of the README's "## Python" section."""
    section = text.split("\n## Python\n", 1)[1].split("\n## ", 1)[0]
    return re.findall(r"```python\n(.*?)```", section, flags=re.S)


def test_readme_python_quick_start_runs():
    blocks = python_blocks(README.read_text(encoding="utf-8"))
    assert blocks, "no python block in the README's Python section"
    scope = {}
    for code in blocks:
        exec(compile(code, str(README), "exec"), scope)
    # what the quick start claims: the replay ends at the configured goal, finite output
    Y2 = scope["Y2"]
    assert np.all(np.isfinite(Y2))
    np.testing.assert_allclose(Y2[-1], [1.5, -0.5], atol=0.05)
    assert np.all(np.isfinite(scope["Y3"]))
