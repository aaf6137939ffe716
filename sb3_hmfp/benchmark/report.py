"""Build a benchmark's report (markdown tables, PNG figures, summary JSON) from its saved results only."""

import json
import pathlib

import numpy as np

from sb3_hmfp.run import read_curves, read_result

#: How far apart (max / min) the machine speeds of a folder's commands may be before the report says that its
#: wall-clock figures may not compare across commands: below the 2.8x seen between two machines of one CPU model
#: name. The probe runs beside the runs already going, so it cannot tell another machine from other load.
SPEED_TOLERANCE = 1.5

ALGO_ORDER = ("hmfp", "ppo", "ddpg", "td3", "sac", "tqc", "crossq")


def iqm(scores: np.ndarray) -> float:
    """
    rliable's ``metrics.aggregate_iqm`` (SciPy's 25% trimmed mean over every score), computed as SciPy computes it
    (the same partition and mean, so the same float) without the argument handling of SciPy's wrapper, which took
    nine tenths of a report's time over the bootstrap's hundreds of thousands of calls.
    """
    flat = np.asarray(scores).ravel()
    if not np.issubdtype(flat.dtype, np.floating):
        flat = flat.astype(np.float64)
    low = int(0.25 * flat.size)
    high = flat.size - low
    return np.mean(np.partition(flat, (low, high - 1))[low:high])


def iqm_curves(scores: np.ndarray, reps: int = 500, seed: int = 0) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """IQM over runs at every point of ``scores`` (runs x points) with 95% stratified-bootstrap intervals (rliable)."""
    from rliable import library as rly

    np.random.seed(seed)  # rliable draws its bootstrap from numpy's global generator
    frames = scores.shape[1]
    points, intervals = rly.get_interval_estimates(
        {"x": scores.reshape(scores.shape[0], 1, frames)},
        lambda x: np.array([iqm(x[..., frame]) for frame in range(frames)]),
        reps=reps,
    )
    return points["x"], intervals["x"][0], intervals["x"][1]


def iqm_interval(scores: np.ndarray | list) -> tuple[float, float, float]:
    """IQM of ``scores`` (one per run) with its 95% stratified-bootstrap interval over 2,000 draws (rliable)."""
    point, low, high = iqm_curves(np.asarray(scores).reshape(-1, 1), reps=2000)
    return float(point[0]), float(low[0]), float(high[0])


def load_runs(folder: pathlib.Path) -> dict[str, list[dict]]:
    """
    Every run of the folder, grouped by algorithm: its result (None: unfinished, or being extended to a larger
    budget, its curve gone beyond its result), evaluation curve, training episodes and config entry.
    """
    runs: dict[str, list[dict]] = {}
    for name in json.loads((folder / "meta.json").read_text())["runs"]:
        state, result = read_curves(folder / name), read_result(folder / name)
        if result is None and state is None:
            continue
        curve = (state or {}).get("curve") or []
        if result is not None and curve and curve[-1]["timesteps"] > result["timesteps"]:
            result = None
        entry = {"name": name, "result": result, "curve": curve, "episodes": (state or {}).get("episodes") or []}
        entry["config_entry"] = (result or state or {}).get("config_entry")
        runs.setdefault(name.rsplit("_seed", 1)[0], []).append(entry)
    order = {algo: index for index, algo in enumerate(ALGO_ORDER)}
    return dict(sorted(runs.items(), key=lambda item: order.get(item[0], len(ALGO_ORDER))))


def return_at_minutes(entry: dict, minutes: float) -> float | None:
    """
    A run's evaluation return once ``minutes`` of training had passed: its first evaluation at or after then (runs
    evaluated every ``--eval-minutes`` make one then), or its last when it finished on another budget before then
    (None: an unfinished run not there yet).
    """
    later = [p["mean_return"] for p in entry["curve"] if p["train_seconds"] >= minutes * 60]
    if later:
        return later[0]
    return entry["curve"][-1]["mean_return"] if entry["curve"] and entry["result"] is not None else None


def grid_scores(entries: list[dict], grid: np.ndarray, key: str = "train_seconds", scale: float = 60.0):
    """
    The runs' returns on a grid of ``key / scale`` (runs x points; training minutes by default): at each point, the
    last evaluation made by then, held after a finished run's end; only the points where every run has one are kept.

    :return: the kept grid points and the scores there
    """
    rows = []
    for entry in entries:
        x = np.array([p[key] / scale for p in entry["curve"]])
        index = np.searchsorted(x, grid, side="right") - 1
        row = np.where(index >= 0, np.array([p["mean_return"] for p in entry["curve"]])[np.clip(index, 0, None)], np.nan)
        if entry["result"] is None:  # unfinished: nothing known past its last evaluation
            row[grid > x[-1]] = np.nan
        rows.append(row)
    scores = np.array(rows)
    keep = ~np.isnan(scores).any(axis=0)
    return grid[keep], scores[:, keep]


def _interval_of(values: list, into: dict, name: str = "") -> None:
    """``into``'s ``<name>_iqm``, ``<name>_ci_low``, ``<name>_ci_high`` (no name: ``iqm``...) of ``values`` (none: none)."""
    prefix = f"{name}_" if name else ""
    if values:
        into[f"{prefix}iqm"], into[f"{prefix}ci_low"], into[f"{prefix}ci_high"] = iqm_interval(values)


def _median(values: list) -> float | None:
    return float(np.median(values)) if values else None


def summarize(folder: pathlib.Path, runs: dict[str, list[dict]] | None = None) -> dict:
    """
    Per-algorithm figures of the tables (IQM and CI of final returns, speed, time-to-threshold...).

    :param folder: the benchmark folder
    :param runs: its runs (:func:`load_runs`; None: read them)
    """
    meta = json.loads((folder / "meta.json").read_text())
    runs = load_runs(folder) if runs is None else runs
    matched = min((max((p["timesteps"] for p in e["curve"]), default=0) for es in runs.values() for e in es), default=0)
    budgets = [entry["time_budget"] for entry in meta["commands"] if entry.get("time_budget")]
    budget = max(budgets) if budgets else None
    summary = {
        "env_id": meta["protocol"]["env_id"],
        "threshold": meta["protocol"]["threshold"],
        "matched_timesteps": matched,
        "time_budget": budget,
        # The equal-compute view: every algorithm's return at each quarter of the time budget.
        "time_marks": [round(budget * quarter / 4, 6) for quarter in (1, 2, 3, 4)] if budget else [],
        "algos": {},
    }
    for algo, entries in runs.items():
        finished = [e["result"] for e in entries if e["result"] is not None]
        row: dict = {"runs": len(entries), "finished": len(finished)}
        if finished:
            finals = np.array([r["final_mean_return"] for r in finished])
            _interval_of(list(finals), row, "final")
            row["final_mean"], row["final_std"] = float(finals.mean()), float(finals.std())
            row["timesteps"] = min(r["timesteps"] for r in finished)
            row["steps_per_second"] = float(np.mean([r["steps_per_second"] for r in finished]))
            row["peak_memory_mb"] = float(max(r["peak_memory_mb"] for r in finished))
            hits = [r["threshold_timesteps"] for r in finished if r["threshold_timesteps"] is not None]
            row["threshold_reached"] = len(hits)
            row["threshold_median_timesteps"] = _median(hits)
            seconds = [r["threshold_seconds"] for r in finished if r.get("threshold_seconds") is not None]
            row["threshold_median_seconds"] = _median(seconds)
            train_seconds = [r["train_seconds"] for r in finished if r.get("train_seconds") is not None]
            row["train_minutes_max"] = max(train_seconds) / 60 if train_seconds else None
            # The whole run's wall-clock: unknown ("—") unless every finished run recorded it.
            wall_seconds = [r.get("wall_seconds") for r in finished]
            row["wall_minutes_max"] = None if None in wall_seconds else max(wall_seconds) / 60
            row["stopped_by"] = sorted({r.get("stopped_by", "n_timesteps") for r in finished})
            row["timesteps_median"] = _median([r["timesteps"] for r in finished])
        # The best-evaluated model of each run, re-evaluated on final_eval_episodes fresh episodes.
        best_models = [r["best_mean_return"] for r in finished if r.get("best_mean_return") is not None]
        _interval_of(best_models, row, "best_model")
        if best_models:
            row["best_model_runs"] = len(best_models)
        # Each run's best evaluation (10-episode mean), so that a run that never reaches the threshold shows how close.
        _interval_of([max(p["mean_return"] for p in e["curve"]) for e in entries if e["curve"]], row, "best_eval")
        at_matched = [next((p["mean_return"] for p in e["curve"] if p["timesteps"] >= matched), None) for e in entries]
        _interval_of([x for x in at_matched if x is not None] if matched > 0 else [], row, "matched")
        row["at_minutes"] = {}
        for minutes in summary["time_marks"]:
            values = [v for v in (return_at_minutes(e, minutes) for e in entries) if v is not None]
            if values:
                row["at_minutes"][f"{minutes:g}"] = cell = {"runs": len(values)}
                _interval_of(values, cell)
        summary["algos"][algo] = row
    speeds = {algo: row.get("steps_per_second") for algo, row in summary["algos"].items()}
    if speeds.get("hmfp"):
        summary["speed_ratios"] = {f"hmfp/{a}": speeds["hmfp"] / s for a, s in speeds.items() if a != "hmfp" and s}
        for algo, row in summary["algos"].items():
            if speeds.get(algo):
                row["speed_vs_hmfp"] = speeds[algo] / speeds["hmfp"]
    return summary


def _fmt(value, digits: int = 1) -> str:
    return "—" if value is None else f"{value:,.{digits}f}"


def _ci(cell: dict | None, name: str = "") -> str:
    """``cell``'s IQM [95% CI] under the keys ``<name>_iqm``, ``<name>_ci_low``, ``<name>_ci_high`` ("—": none)."""
    prefix = f"{name}_" if name else ""
    if cell is None or f"{prefix}iqm" not in cell:
        return "—"
    return f"{_fmt(cell[f'{prefix}iqm'])} [{_fmt(cell[f'{prefix}ci_low'])}, {_fmt(cell[f'{prefix}ci_high'])}]"


def _table(header: list[str], rows: list[list[str]]) -> str:
    return "\n".join("| " + " | ".join(cells) + " |" for cells in [header, ["---"] * len(header), *rows])


def _minutes_to_threshold(row: dict) -> str:
    return _fmt(row["threshold_median_seconds"] / 60 if row.get("threshold_median_seconds") is not None else None)


def markdown_table(summary: dict) -> str:
    """The report's table: final return IQM [95% CI], mean ± std, matched-steps IQM, speed, threshold, memory."""
    threshold = _fmt(summary["threshold"], 0)
    header = [
        "algorithm", "runs finished", "env steps", "final return IQM [95% CI]", "final mean ± std",
        f"eval IQM at {summary['matched_timesteps']:,} steps", "best eval IQM [95% CI]",
        "best model's final return IQM [95% CI] (runs)", f"steps to {threshold} (median, reached)",
        f"training minutes to {threshold} (median)", "longest run (training minutes)",
        "longest run (wall-clock minutes)", "env steps/s", "peak memory (MiB)",
    ]  # fmt: skip
    rows = []
    for algo, row in summary["algos"].items():
        mean = f"{_fmt(row['final_mean'])} ± {_fmt(row['final_std'])}" if "final_mean" in row else "—"
        best_model = _ci(row, "best_model") + (f" ({row['best_model_runs']})" if "best_model_iqm" in row else "")
        reached = f"{_fmt(row.get('threshold_median_timesteps'), 0)} ({row.get('threshold_reached')}/{row['finished']})"
        rows.append([
            algo, f"{row['finished']}/{row['runs']}", _fmt(row.get("timesteps"), 0), _ci(row, "final"), mean,
            _ci(row, "matched"), _ci(row, "best_eval"), best_model, reached if "threshold_reached" in row else "—",
            _minutes_to_threshold(row), _fmt(row.get("train_minutes_max")), _fmt(row.get("wall_minutes_max")),
            _fmt(row.get("steps_per_second"), 0), _fmt(row.get("peak_memory_mb"), 0),
        ])  # fmt: skip
    ratios = summary.get("speed_ratios", {})
    speed = ", ".join(f"{name} = {ratio:.2f}" for name, ratio in ratios.items())
    return _table(header, rows) + (f"\n\nSpeed ratios (env steps/s, measured in this benchmark): {speed}" if ratios else "")


def equal_compute_section(summary: dict) -> list[str]:
    """
    The equal-compute view's paragraphs (a folder whose runs had ``--time-budget``; none without): each algorithm's
    return at every quarter of the budget, env steps reached, minutes to the threshold, env steps/s ÷ HMFP's.
    """
    marks = summary.get("time_marks") or []
    if not marks:
        return []
    threshold = _fmt(summary["threshold"], 0)
    header = [
        "algorithm", "runs finished", *(f"return at {minutes:g} min, IQM [95% CI] (runs)" for minutes in marks),
        "env steps reached (median)", "stopped by", f"training minutes to {threshold} (median; runs reached)",
        "env steps/s", "env steps/s ÷ HMFP's",
    ]  # fmt: skip
    rows = []
    for algo, row in summary["algos"].items():
        cells = [row["at_minutes"].get(f"{minutes:g}") for minutes in marks]
        reached = f"{_minutes_to_threshold(row)} ({row.get('threshold_reached')}/{row['finished']})"
        rows.append([
            algo, f"{row['finished']}/{row['runs']}", *("—" if c is None else f"{_ci(c)} ({c['runs']})" for c in cells),
            _fmt(row.get("timesteps_median"), 0), ", ".join(row.get("stopped_by", [])) or "—",
            reached if "threshold_reached" in row else "—", _fmt(row.get("steps_per_second"), 0),
            _fmt(row.get("speed_vs_hmfp"), 2),
        ])  # fmt: skip
    return [
        f"## At equal compute: {summary['time_budget']:g} minutes of training per run",
        "Return at t minutes: each run's first evaluation once t minutes of training wall-clock had passed "
        "(evaluations and checkpoints not counted; runs also evaluate every --eval-minutes, so that evaluation "
        "falls at t within one update), or its last evaluation if it ended on its step budget before t; IQM over "
        "seeds with a 95% stratified-bootstrap interval (rliable). Env steps/s ÷ HMFP's: the ratio of training "
        "speeds measured in this folder.",
        _table(header, rows),
    ]


def run_rows(folder: pathlib.Path, runs: dict[str, list[dict]] | None = None) -> list[dict]:
    """
    One row per run: its budget, final and best-model returns, and the paper's per-run figures from its training
    episodes (max episode reward, max 100-episode average, last critic loss, hull velocity).
    """
    rows = []
    for algo, entries in (load_runs(folder) if runs is None else runs).items():
        for entry in entries:
            result, episodes, curve = entry["result"] or {}, entry["episodes"], entry["curve"]
            wall = result.get("wall_seconds", max((p.get("wall_seconds") or 0.0 for p in curve), default=0.0))
            hit = result.get("threshold_wall_seconds")
            row = {
                "run": entry["name"],
                "algo": algo,
                "finished": bool(result),
                "timesteps": result.get("timesteps", max((p["timesteps"] for p in curve), default=0)),
                "episodes": len(episodes),
                "train_minutes": result.get("train_seconds", max((p["train_seconds"] for p in curve), default=0.0)) / 60,
                "wall_minutes": wall / 60 if wall else None,
                "threshold_wall_minutes": None if hit is None else hit / 60,
            }
            for key in ("final_mean", "final_std", "best_eval_timesteps", "best_eval_return", "best_mean", "best_std"):
                key = key if key.startswith("best_eval") else f"{key}_return"
                row[key] = result.get(key)
            if episodes:
                losses = [e for e in episodes if e["critic_loss"] is not None]
                speeds = [e["mean_velocity"] for e in episodes[-100:] if e["mean_velocity"] is not None]
                peaks = [e["max_velocity"] for e in episodes if e["max_velocity"] is not None]
                row |= {
                    "max_episode_reward": max(e["reward"] for e in episodes),
                    "max_avg100_reward": max(e["avg100_reward"] for e in episodes[99:]) if len(episodes) >= 100 else None,
                    "critic_loss": losses[-1]["critic_loss"] if losses else None,
                    "critic_loss_key": losses[-1]["critic_loss_key"] if losses else None,
                    "mean_velocity_last100": float(np.mean(speeds)) if speeds else None,
                    "max_velocity": max(peaks) if peaks else None,
                }
            rows.append(row)
    return rows


def runs_table(rows: list[dict]) -> str:
    """The per-run table of the report (see :func:`run_rows`)."""

    def pm(row: dict, key: str) -> str:
        mean, std = row[f"{key}_mean_return"], row[f"{key}_std_return"]
        return "—" if mean is None else f"{mean:.1f} ± {std:.1f}"

    header = [
        "run", "env steps", "training episodes", "training minutes", "wall-clock minutes",
        "wall-clock minutes to the threshold", "final return (mean ± std)", "best eval (steps: return)",
        "best model's final return", "max episode reward", "max 100-episode average", "last critic loss",
        "mean hull velocity, last 100 episodes (m/s)", "max hull velocity (m/s)",
    ]  # fmt: skip
    lines = []
    for row in rows:
        steps, loss = row["best_eval_timesteps"], row.get("critic_loss")
        value_loss = " (value loss)" if row.get("critic_loss_key") == "train/value_loss" else ""
        best_eval = "—" if steps is None else f"{steps:,}: {row['best_eval_return']:.1f}"
        lines.append([
            row["run"] + ("" if row["finished"] else " (unfinished)"), f"{row['timesteps']:,}", f"{row['episodes']:,}",
            f"{row['train_minutes']:.1f}", _fmt(row["wall_minutes"]), _fmt(row["threshold_wall_minutes"]),
            pm(row, "final"), best_eval, pm(row, "best"), _fmt(row.get("max_episode_reward")),
            _fmt(row.get("max_avg100_reward")), "—" if loss is None else f"{loss:.3g}{value_loss}",
            _fmt(row.get("mean_velocity_last100"), 2), _fmt(row.get("max_velocity"), 2),
        ])  # fmt: skip
    return _table(header, lines)


def _iqm_curve(ax, entries: list[dict], label: str, color, key: str, scale: float) -> None:
    """One algorithm's IQM return over runs against ``key / scale`` with its 95% CI (rliable's curve)."""
    from rliable import plot_utils

    entries = [e for e in entries if e["curve"]]
    if not entries:
        return
    end = max(e["curve"][-1][key] / scale for e in entries)
    x, scores = grid_scores(entries, np.linspace(0, end, 121), key, scale)
    if not len(x):
        return
    iqm_values, low, high = iqm_curves(scores)
    name = f"{label} (n={len(entries)})"
    plot_utils.plot_sample_efficiency_curve(
        x, {name: iqm_values}, {name: (low, high)}, colors={name: color}, ax=ax, marker="", linewidth=1.5,
        xlabel="", ylabel="", labelsize="medium", ticklabelsize="medium",
    )  # fmt: skip


def _save_figure(fig, path: pathlib.Path, dpi: int = 100) -> pathlib.Path:
    import matplotlib.pyplot as plt

    fig.tight_layout()
    fig.savefig(path, dpi=dpi)
    plt.close(fig)
    return path


def figures(folder: pathlib.Path, runs: dict[str, list[dict]] | None = None) -> list[pathlib.Path]:
    """
    The evaluation return against env steps and against training minutes (IQM over runs with its 95% CI, rliable's
    sample-efficiency curves: ``returns.png``, and the minutes alone with the threshold, ``returns_by_minute.png``),
    and the paper's four panels per algorithm (``episodes_<algo>.png``).
    """
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    meta = json.loads((folder / "meta.json").read_text())
    env_id, threshold = meta["protocol"]["env_id"], meta["protocol"].get("threshold")
    runs = load_runs(folder) if runs is None else runs
    colors = plt.rcParams["axes.prop_cycle"].by_key()["color"] * 2
    (fig, axes), (single, minute_axis) = plt.subplots(1, 2, figsize=(12, 4.5)), plt.subplots(figsize=(8, 5))
    minutes = ("train_seconds", 60.0, "training wall-clock (minutes; evaluations not counted)")
    for ax, key, scale, xlabel in [(axes[0], "timesteps", 1.0, "env steps"), (axes[1], *minutes), (minute_axis, *minutes)]:
        for (algo, entries), color in zip(runs.items(), colors):
            _iqm_curve(ax, entries, algo, color, key, scale)
        ax.set(xlabel=xlabel, ylabel="deterministic eval return")
        ax.grid(alpha=0.3)
        ax.legend()
    if threshold is not None:
        minute_axis.axhline(threshold, color="grey", ls="--", lw=0.8)
    fig.suptitle(f"{env_id}: evaluation return (IQM over seeds, 95% CI)")
    minute_axis.set_title(f"{env_id}: evaluation return against training time (IQM over seeds, 95% CI)")
    written = [_save_figure(fig, folder / "returns.png"), _save_figure(single, folder / "returns_by_minute.png")]
    for algo, entries in runs.items():
        fig, axes = plt.subplots(2, 2, figsize=(12, 8))
        loss_label, velocity_title = "critic loss", f"D) hull velocity: {env_id} has none"
        for entry in (e for e in entries if e["episodes"]):
            episodes, name = entry["episodes"], entry["name"]
            x = [e["episode"] for e in episodes]
            axes[0, 0].plot(x, [e["reward"] for e in episodes], lw=0.5, label=name)
            axes[0, 1].plot(x, [e["avg100_reward"] for e in episodes], label=name)
            losses = [(e["episode"], e["critic_loss"]) for e in episodes if e["critic_loss"] is not None]
            if losses:
                axes[1, 0].plot(*zip(*losses), lw=0.7, label=name)
                if (entry["result"] or {}).get("critic_loss_key") == "train/value_loss":
                    loss_label = "value loss (no Q-critic)"
            velocities = [(e["episode"], e["mean_velocity"]) for e in episodes if e["mean_velocity"] is not None]
            if velocities:
                axes[1, 1].plot(*zip(*velocities), lw=0.5, label=name)
                velocity_title = "D) mean hull velocity per episode (m/s, obs[2] / 0.12)"
        titles = ["A) reward per episode", "B) average reward (100 episodes)", f"C) {loss_label} per episode", velocity_title]
        for ax, title in zip(axes.flat, titles):
            ax.set(title=title, xlabel="training episode")
            ax.grid(alpha=0.3)
        axes[1, 0].set_yscale("log")
        axes[0, 0].legend(fontsize=7)
        fig.suptitle(f"{algo} on {env_id}: the paper's per-episode curves")
        written.append(_save_figure(fig, folder / f"episodes_{algo}.png", dpi=90))
    return written


def machine_lines(meta: dict) -> list[str]:
    """
    The report's machine paragraph: the last command's machine; where the folder's commands ran their runs with
    different numbers of torch threads, which commands had which; and where the speeds they measured
    (``machine.speed``, :func:`sb3_hmfp.benchmark.suite.machine_speed`) differ by more than :data:`SPEED_TOLERANCE`,
    a warning that its minutes and env steps/s may not compare across those commands.
    """
    machine = meta["commands"][-1]["machine"]
    speed = machine.get("speed")
    measured = (
        f", {speed['env_steps_per_second']:,.0f} walker env steps/s and {speed['updates_per_second']:,.0f} MLP "
        "updates/s on one core"
        if speed
        else ""
    )
    changes = " (with uncommitted changes)" if machine["uncommitted_changes"] else ""
    commit = f"; commit {machine['commit'][:10]}{changes}" if machine["commit"] else ""
    commit = commit or "; no git commit recorded (not a git checkout, or git unavailable)"
    threads = machine["torch_threads_per_run"]
    lines = [
        f"Machine (last command): {machine['cpu']}, {machine['cores']} cores, {threads} torch "
        f"thread{'s' if threads != 1 else ''} per run{measured}{commit}.  ",
        "Versions: " + ", ".join(f"{k} {v}" for k, v in machine["versions"].items() if v) + ".",
    ]
    by_threads: dict[int, list[str]] = {}
    for entry in meta["commands"]:
        by_threads.setdefault(entry["machine"].get("torch_threads_per_run", 1), []).append(entry["date"])
    if len(by_threads) > 1:
        commands = "; ".join(f"{n} for the commands of {', '.join(dates)}" for n, dates in sorted(by_threads.items()))
        lines += ["", f"**Torch threads per run differ between this folder's commands** ({commands}): a run's "
                  "minutes and env steps/s depend on them."]  # fmt: skip
    speeds = [entry["machine"].get("speed") for entry in meta["commands"]]
    for key, what in (("env_steps_per_second", "env steps/s"), ("updates_per_second", "updates/s")):
        values = [s[key] for s in speeds if s]
        if values and max(values) > SPEED_TOLERANCE * min(values):
            lines += [
                "",
                f"**Speeds measured apart:** this folder's commands measured the CPU at {min(values):,.0f} to "
                f"{max(values):,.0f} {what}, more than {SPEED_TOLERANCE:g}× apart: another machine, or this one "
                "under other load (the probe runs beside the runs already going). Its minutes and env steps/s "
                "compare only between runs made side by side on one machine.",
            ]
            break
    unmeasured = [entry["date"] for entry, s in zip(meta["commands"], speeds) if not s]
    if unmeasured and len(unmeasured) < len(speeds):
        lines += ["", f"Machine speed not measured for the commands of {', '.join(unmeasured)} (made before the "
                  "benchmark measured it): minutes and env steps/s compare across commands only if those ran on the "
                  "same machine."]  # fmt: skip
    return lines


def write_report(folder: str | pathlib.Path) -> str:
    """Rebuild ``report.md``, ``summary.json`` and the figures of a benchmark folder; return the markdown."""
    folder = pathlib.Path(folder)
    if not (folder / "meta.json").exists():
        raise FileNotFoundError(f"{folder} is not a benchmark folder (no meta.json)")
    meta = json.loads((folder / "meta.json").read_text())
    protocol = meta["protocol"]
    runs = load_runs(folder)
    summary, rows, images = summarize(folder, runs), run_rows(folder, runs), figures(folder, runs)
    env_id = summary["env_id"]
    entries = []  # algorithms that trained with another env's config entry (an earlier version's)
    for algo, runs_of in runs.items():
        names = ", ".join(f"`{n}`" for n in sorted({e["config_entry"] for e in runs_of} - {None, env_id}))
        if names:
            entries.append(f"{algo} trains with its config's {names} entry, unchanged: the config has none for {env_id}.")
    paragraphs = [
        f"# Benchmark: {env_id}",
        "Commands that built this folder (a run started again with a larger budget resumes from its checkpoint):",
        "\n".join(f"- {entry['date']}: `{entry['command']}`" for entry in meta["commands"]),
        "\n".join(machine_lines(meta)),
        *entries,
        f"Protocol: deterministic evaluation on a separate env every {protocol['eval_freq']:,} env steps "
        f"({protocol['eval_episodes']} episodes), final evaluation over {protocol['final_eval_episodes']} "
        "episodes. Final return: IQM over seeds of each run's final mean, 95% stratified-bootstrap interval (rliable). "
        "Training minutes exclude evaluation and checkpoint time; wall-clock minutes are the whole run (set-up, "
        "training, evaluations, checkpoints, final evaluations; summed over the pieces of a resumed run). Both are "
        "measured on a shared machine (up to n-jobs runs at once, plus any other benchmark started beside them), "
        "so compare speeds within one table. "
        "Best eval: IQM over seeds of each run's best periodic evaluation. Best model: the model of that "
        "evaluation (kept as SB3's EvalCallback keeps best_model.zip), re-evaluated on as many fresh episodes "
        "as the final evaluation.",
        markdown_table(summary),
        *equal_compute_section(summary),
        "Per run (the last five columns are the paper's figures, from the training episodes; hull velocity is "
        "obs[2] / 0.12, the hull's horizontal velocity in Box2D metres per second):",
        runs_table(rows),
        "\n".join(f"![{image.stem}]({image.name})" for image in images),
    ]
    text = "\n\n".join(paragraphs) + "\n"
    (folder / "report.md").write_text(text)
    (folder / "summary.json").write_text(json.dumps(dict(summary, runs=rows), indent=1))
    return text
