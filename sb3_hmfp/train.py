"""
rl-zoo's ``train`` command with HMFP registered: ``python -m sb3_hmfp.train --algo hmfp --env BipedalWalker-v3``.

Every ``rl_zoo3.train`` flag works. ``--algo hmfp`` reads ``hyperparams/hmfp.yml`` unless ``-conf`` is
given; ``--algo ppo|ddpg|td3|sac|...`` read the configs shipped with rl_zoo3. A sweep (``-optimize``)
without ``--storage`` keeps its study in an Optuna journal file, ``<log-folder>/optuna/<algo>_<env>.log``,
under the study name ``<algo>_<env>``, so that running the same command again continues it.
"""

import sys

from sb3_hmfp.zoo.cli import command_line, hide_password, prepare_train_args, sweep_storage


def main(argv: list[str] | None = None) -> None:
    argv = command_line(prepare_train_args, argv)
    import torch as th
    from rl_zoo3.train import train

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
    train()


def journal_sweep(argv: list[str]) -> tuple[str, str] | None:
    """(journal file, study name) of a sweep on a journal file (None: no sweep, or a database storage)."""
    sweep = sweep_storage(argv)
    return sweep if sweep is not None and sweep[0].endswith(".log") else None


if __name__ == "__main__":
    main()
