"""The README documents every hyperparameter with its real default, and CI runs the README's test command."""

import inspect
import pathlib
import re

from sb3_hmfp import HMFP

ROOT = pathlib.Path(__file__).resolve().parent.parent


def test_every_hyperparameter_is_in_the_readme_table_with_its_default():
    readme = (ROOT / "README.md").read_text()
    rows = dict(re.findall(r"^\| `(\w+)` \| `([^`]*)` \|", readme, re.M))
    for name, parameter in inspect.signature(HMFP.__init__).parameters.items():
        if name in ("self", "_init_setup_model"):
            continue
        assert name in rows, f"{name} is missing from the README's hyperparameter table"
        if parameter.default is not inspect.Parameter.empty:
            assert eval(rows[name]) == parameter.default, name


def test_ci_runs_the_readme_test_command():
    readme = (ROOT / "README.md").read_text()
    commands = [line for line in (ROOT / ".ci" / "run").read_text().splitlines() if "pytest" in line]
    assert commands and all(command in readme for command in commands)
