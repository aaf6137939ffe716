"""The package as ``pip install sb3-hmfp`` installs it: a built wheel, installed outside the clone, runs the main job."""

import os
import pathlib
import subprocess
import sys
import zipfile

import pytest

ROOT = pathlib.Path(__file__).resolve().parent.parent


@pytest.fixture(scope="module")
def installed_wheel(tmp_path_factory) -> pathlib.Path:
    """The project's wheel, built from the clone and installed (without dependencies) into a scratch folder."""
    scratch = tmp_path_factory.mktemp("wheel")
    subprocess.run(
        [
            sys.executable,
            "-m",
            "pip",
            "wheel",
            "--no-deps",
            "--no-build-isolation",
            "-q",
            "-w",
            str(scratch / "dist"),
            str(ROOT),
        ],
        check=True,
        capture_output=True,
    )
    wheel = next((scratch / "dist").glob("sb3_hmfp-*.whl"))
    names = zipfile.ZipFile(wheel).namelist()
    assert "sb3_hmfp/hyperparams/hmfp.yml" in names and "sb3_hmfp/data/walker/hmfp_walker.zip" in names
    site = scratch / "site"
    subprocess.run(
        [sys.executable, "-m", "pip", "install", "--no-deps", "-q", "--target", str(site), str(wheel)],
        check=True,
        capture_output=True,
    )
    return site


def run_installed(site: pathlib.Path, cwd: pathlib.Path, *args: str) -> subprocess.CompletedProcess:
    """``python ARGS`` importing ``sb3_hmfp`` from the installed wheel only (not from the clone), run in ``cwd``."""
    env = dict(os.environ, PYTHONPATH=str(site))
    return subprocess.run([sys.executable, *args], cwd=cwd, env=env, capture_output=True, text=True, timeout=600)


@pytest.mark.slow
def test_wheel_runs_the_main_job_and_rl_zoo_training_from_outside_the_clone(installed_wheel, tmp_path):
    where = run_installed(
        installed_wheel,
        tmp_path,
        "-c",
        "import sb3_hmfp, sb3_hmfp.config as c; print(sb3_hmfp.__file__, c.DEFAULT_HYPERPARAMS)",
    )
    module, config = where.stdout.split()
    assert pathlib.Path(module).is_relative_to(installed_wheel) and pathlib.Path(config).is_relative_to(installed_wheel)

    job = run_installed(
        installed_wheel,
        tmp_path,
        "-m",
        "sb3_hmfp.walker",
        "--env",
        "Pendulum-v1",
        "-n",
        "300",
        "--eval-freq",
        "300",
        "--eval-episodes",
        "1",
        "--final-eval-episodes",
        "1",
        "--no-progress-bar",
    )
    assert job.returncode == 0, job.stderr[-2000:]
    assert (tmp_path / "runs" / "Pendulum-v1" / "hmfp_Pendulum-v1.zip").exists()

    train = run_installed(
        installed_wheel,
        tmp_path,
        "-m",
        "sb3_hmfp.train",
        "--algo",
        "hmfp",
        "--env",
        "Pendulum-v1",
        "-n",
        "300",
        "--eval-freq",
        "-1",
        "-f",
        "logs",
    )
    assert train.returncode == 0, train.stderr[-2000:]
    assert list((tmp_path / "logs" / "hmfp").glob("Pendulum-v1_*/Pendulum-v1.zip"))
