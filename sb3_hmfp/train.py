"""
rl-zoo's ``train`` command over the run module's :class:`~sb3_hmfp.zoo.experiment.ZooExperiment` (the
``ExperimentManager`` the main job and the benchmark build their runs with):
``python -m sb3_hmfp.train --algo hmfp --env BipedalWalker-v3``.

Every ``rl_zoo3.train`` flag works. ``--save-freq`` checkpoints are the run layer's (model, replay buffer
and VecNormalize statistics, then a manifest that marks them complete); ``--resume`` continues the newest run
of the algorithm on the env from its newest complete checkpoint to its budget, after a kill at any instant.
``--algo hmfp`` reads ``hyperparams/hmfp.yml`` unless ``-conf`` is given; ``--algo ppo|ddpg|td3|sac|...``
read the configs shipped with rl_zoo3. A sweep (``-optimize``) without ``--storage`` keeps its study in an
Optuna journal file, ``<log-folder>/optuna/<algo>_<env>.log``, under the study name ``<algo>_<env>``, so that
running the same command again continues it.
"""

import functools
import signal
import sys
from typing import Any

from sb3_hmfp.checks import UsageError, require_zoo


def main(argv: list[str] | None = None) -> None:
    require_zoo("python -m sb3_hmfp.train")
    from sb3_hmfp.zoo.cli import command_line, hide_password, prepare_train_args, train_resume_point

    argv = command_line(prepare_train_args, argv)
    resume = None
    if "--resume" in argv:
        argv.remove("--resume")
        folder, steps = command_line(train_resume_point, argv)
        if steps is None:
            print(f"{folder} is finished: nothing to resume")
            return
        resume = (folder, steps)
    import rl_zoo3.train
    import torch as th

    from sb3_hmfp.zoo.experiment import ZooExperiment

    if "--num-threads" not in argv:
        th.set_num_threads(1)  # fastest on CPU for these small networks; rl-zoo's flag overrides
    # rl-zoo stores the command line in the study: never with a database password in it.
    sys.orig_argv = [hide_password(arg) if "://" in arg else arg for arg in sys.orig_argv]
    journal = journal_sweep(argv)
    if journal is not None:
        from sb3_hmfp.zoo.sweeps import prepare_journal_sweep

        failed = prepare_journal_sweep(*journal)
        if failed:
            print(f"Marked as failed the trials {failed}, whose workers died while running them")
    sys.argv = ["sb3_hmfp.train", *argv]
    # rl-zoo catches Ctrl-C (it saves the model so far, or ends the sweep) and exits 0, as if all went well: note it.
    interrupted = []

    def on_interrupt(signum: int, frame: Any) -> None:
        interrupted.append(signum)
        signal.default_int_handler(signum, frame)

    previous = signal.signal(signal.SIGINT, on_interrupt)
    # rl-zoo's train() builds the ExperimentManager its module names: ours.
    manager = ZooExperiment if resume is None else functools.partial(ZooExperiment, resume=resume)
    rl_zoo_manager, rl_zoo3.train.ExperimentManager = rl_zoo3.train.ExperimentManager, manager
    try:
        rl_zoo3.train.train()
    except ValueError as error:  # HMFP's own check of a hyperparameter (-params n_steps:0): its one line
        if not str(error).startswith("HMFP"):
            raise
        raise SystemExit(f"error: {error}") from None
    except UsageError as error:  # a resumed run's changed config
        raise SystemExit(f"error: {error}") from None
    except KeyboardInterrupt:
        interrupted.append(signal.SIGINT)
    finally:
        signal.signal(signal.SIGINT, previous)
        rl_zoo3.train.ExperimentManager = rl_zoo_manager
    if interrupted:
        raise SystemExit("interrupted: rl-zoo kept what was done (the model so far; a sweep, its finished trials)")


def journal_sweep(argv: list[str]) -> tuple[str, str] | None:
    """(journal file, study name) of a sweep on a journal file (None: no sweep, or a database storage)."""
    from sb3_hmfp.zoo.cli import sweep_storage

    sweep = sweep_storage(argv)
    return sweep if sweep is not None and sweep[0].endswith(".log") else None


if __name__ == "__main__":
    main()
