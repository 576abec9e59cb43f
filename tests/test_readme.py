"""README.md's quickstart runs as written."""

import contextlib
import io
import re
from pathlib import Path

README = Path(__file__).resolve().parents[1] / "README.md"


def quickstart() -> str:
    section = README.read_text().split("## Quickstart\n", 1)[1].split("\n## ", 1)[0]
    (code,) = re.findall(r"```python\n(.*?)```", section, flags=re.S)
    return code


def test_the_quickstart_runs_and_prints_the_error_and_the_tensions():
    out = io.StringIO()
    namespace: dict = {}
    with contextlib.redirect_stdout(out):
        exec(compile(quickstart(), "README.md quickstart", "exec"), namespace)
    printed = out.getvalue().split(maxsplit=1)
    assert 0.0 < float(printed[0]) < 50.0  # rmse_pos_mm of the circle at 3.5 kg under the SMC
    assert printed[1].startswith("[")  # the four tensions
    assert namespace["venv"].num_envs == 256
    namespace["venv"].close()
