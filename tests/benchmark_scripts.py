"""The scripts of ``benchmarks/`` (not a package), loaded as modules for the tests."""

import importlib.util
import pathlib
from types import ModuleType

BENCHMARKS_DIR = pathlib.Path(__file__).resolve().parent.parent / "benchmarks"


def load_benchmark_script(name: str) -> ModuleType:
    """``benchmarks/<name>.py`` as a module, run from its file."""
    spec = importlib.util.spec_from_file_location(name, BENCHMARKS_DIR / f"{name}.py")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module
