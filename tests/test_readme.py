"""The README is a landing page whose links hold, the reference is generated, CI runs the README's test command."""

import inspect
import pathlib
import re

import pytest

from sb3_hmfp import HMFP

ROOT = pathlib.Path(__file__).resolve().parent.parent


def test_every_hyperparameter_is_documented_where_the_reference_is_generated():
    """The hyperparameter reference is autodoc of HMFP's docstring (defaults come from the signature itself)."""
    documented = set(re.findall(r":param (\w+):", HMFP.__doc__))
    for name in inspect.signature(HMFP.__init__).parameters:
        if name not in ("self", "_init_setup_model"):
            assert name in documented, f"{name} has no :param: in HMFP's docstring"
    assert ".. autoclass:: sb3_hmfp.HMFP" in (ROOT / "docs" / "modules" / "hmfp.md").read_text()


def test_readme_is_a_landing_page():
    readme = (ROOT / "README.md").read_text()
    assert len(readme.splitlines()) <= 160
    for link in re.findall(r"\]\(((?!https?://)[^)#]+)\)", readme):
        assert (ROOT / link).exists(), f"README links to {link}, which does not exist"


def test_ci_runs_the_readme_test_command():
    readme = (ROOT / "README.md").read_text()
    test_command = next(line for line in readme.splitlines() if line.startswith("python3 -m venv") and "pytest" in line)
    assert test_command in (ROOT / ".ci" / "run").read_text().splitlines()


def test_ci_tests_the_oldest_and_newest_python_that_the_package_claims():
    tomllib = pytest.importorskip("tomllib")  # Python 3.11+; the test runs on the default interpreter

    claim = tomllib.loads((ROOT / "pyproject.toml").read_text())["project"]["requires-python"]
    oldest = claim.removeprefix(">=").split(",")[0]
    classifiers = tomllib.loads((ROOT / "pyproject.toml").read_text())["project"]["classifiers"]
    versions = sorted(
        c.rsplit(" :: ", 1)[1] for c in classifiers if re.fullmatch(r"Programming Language :: Python :: 3\.\d+", c)
    )
    assert versions[0] == oldest
    ci = (ROOT / ".ci" / "run").read_text()
    assert re.search(rf"for version in {re.escape(oldest)} .*{re.escape(versions[-1])}; do", ci)
