"""Build a benchmark's report (markdown table, PNG figures, summary JSON) from its saved results only."""

import csv
import json
import pathlib

import numpy as np

from sb3_hmfp.run import read_result, read_state

#: How far apart (max / min) the machine speeds of a folder's commands may be before the report says that its
#: wall-clock figures may not compare across commands: below the 2.8x between two machines of one CPU model name.
#: The probe runs beside the runs already going, so one loaded 2-core machine spread over 1.0k-2.5k env steps/s
#: and 140-300 updates/s across 31 commands: the report cannot tell another machine from other load, and says so.
SPEED_TOLERANCE = 1.5

ALGO_ORDER = ("hmfp", "ppo", "ddpg", "td3", "sac", "tqc", "crossq")


def iqm(scores: np.ndarray) -> float:
    """
    rliable's ``metrics.aggregate_iqm`` (SciPy's 25% trimmed mean over every score), computed as SciPy computes it
    (the same partition and mean, so the same float) without the per-call argument handling of SciPy's wrapper,
    which took ~0.4 ms of each of the bootstrap's hundreds of thousands of calls: nine tenths of a report's time.
    """
    flat = np.asarray(scores).ravel()
    if not np.issubdtype(flat.dtype, np.floating):
        flat = flat.astype(np.float64)
    low = int(0.25 * flat.size)
    high = flat.size - low
    return np.mean(np.partition(flat, (low, high - 1))[low:high])


def iqm_interval(scores: np.ndarray, reps: int = 2000, seed: int = 0) -> tuple[float, float, float]:
    """IQM of ``scores`` (one per run) with its 95% stratified-bootstrap interval (rliable)."""
    from rliable import library as rly

    np.random.seed(seed)  # rliable draws its bootstrap from numpy's global generator
    points, intervals = rly.get_interval_estimates({"x": scores.reshape(-1, 1)}, lambda x: np.array([iqm(x)]), reps=reps)
    return float(points["x"][0]), float(intervals["x"][0][0]), float(intervals["x"][1][0])


def load_runs(folder: pathlib.Path) -> dict[str, list[dict]]:
    """
    Every run of the folder, grouped by algorithm: finished runs' results, or the curves so far (also for a run
    whose ``result.json`` its curve has gone beyond: one being extended to a larger budget).
    """
    meta = json.loads((folder / "meta.json").read_text())
    runs: dict[str, list[dict]] = {}
    for name in meta["runs"]:
        run_dir = folder / name
        algo = name.rsplit("_seed", 1)[0]
        state = read_state(run_dir)
        if state is None and (run_dir / "curve.csv").exists():  # a clone: checkpoints are not committed
            state = {"curve": read_csv(run_dir / "curve.csv"), "episodes": read_csv(run_dir / "episodes.csv")}
        entry = {"name": name, "result": read_result(run_dir), "state": state}
        curve = (state or {}).get("curve") or []
        if entry["result"] is not None and curve and curve[-1]["timesteps"] > entry["result"]["timesteps"]:
            # A finished run being extended to a larger budget: its result is of the old one, and it is unfinished.
            entry["result"] = None
        if entry["result"] is None and entry["state"] is None:
            continue
        runs.setdefault(algo, []).append(entry)
    return dict(
        sorted(
            runs.items(),
            key=lambda item: (ALGO_ORDER + (item[0],)).index(item[0]) if item[0] in ALGO_ORDER else len(ALGO_ORDER),
        )
    )


def _cell(value: str) -> int | float | str | None:
    if value == "":
        return None
    for number in (int, float):
        try:
            return number(value)
        except ValueError:
            pass
    return value


def read_csv(path: pathlib.Path) -> list[dict]:
    """Rows of a run's ``curve.csv`` / ``episodes.csv`` as the checkpoint state holds them (numbers as floats)."""
    if not path.exists():
        return []
    with open(path, newline="") as file:
        return [{key: _cell(value) for key, value in row.items()} for row in csv.DictReader(file)]


def _curve(entry: dict) -> list[dict]:
    state = entry["state"] or {}
    return state.get("curve", [])


def _episodes(entry: dict) -> list[dict]:
    state = entry["state"] or {}
    return state.get("episodes", [])


def time_budget(folder: pathlib.Path) -> float | None:
    """The largest training-time budget (minutes) the folder's commands gave (None: none had one)."""
    meta = json.loads((folder / "meta.json").read_text())
    budgets = [entry["time_budget"] for entry in meta["commands"] if entry.get("time_budget")]
    return max(budgets) if budgets else None


def return_at_minutes(entry: dict, minutes: float) -> float | None:
    """
    A run's evaluation return once ``minutes`` of training wall-clock had passed: its first evaluation made at
    or after that time (runs evaluated every ``--eval-minutes`` make one then, within one update), or its last
    evaluation when it finished on another budget before then (None: an unfinished run not there yet).
    """
    curve = _curve(entry)
    later = [p["mean_return"] for p in curve if p["train_seconds"] >= minutes * 60]
    if later:
        return later[0]
    return curve[-1]["mean_return"] if curve and entry["result"] is not None else None


def iqm_curves(scores: np.ndarray, reps: int = 500, seed: int = 0) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """
    IQM over runs at every point of ``scores`` (runs x points) with 95% stratified-bootstrap intervals, the way
    rliable draws its sample-efficiency curves.
    """
    from rliable import library as rly

    np.random.seed(seed)
    frames = scores.shape[1]
    points, intervals = rly.get_interval_estimates(
        {"x": scores.reshape(scores.shape[0], 1, frames)},
        lambda x: np.array([iqm(x[..., frame]) for frame in range(frames)]),
        reps=reps,
    )
    return points["x"], intervals["x"][0], intervals["x"][1]


def summarize(folder: pathlib.Path, runs: dict[str, list[dict]] | None = None) -> dict:
    """
    Per-algorithm figures of the table (IQM and CI of final returns, speed, time-to-threshold...).

    :param folder: the benchmark folder
    :param runs: its runs (:func:`load_runs`; None: read them)
    """
    meta = json.loads((folder / "meta.json").read_text())
    runs = load_runs(folder) if runs is None else runs
    reached = [max((p["timesteps"] for p in _curve(e)), default=0) for entries in runs.values() for e in entries]
    matched = min(reached) if reached else 0
    budget = time_budget(folder)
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
            row["final_iqm"], row["final_ci_low"], row["final_ci_high"] = iqm_interval(finals)
            row["final_mean"], row["final_std"] = float(finals.mean()), float(finals.std())
            row["timesteps"] = min(r["timesteps"] for r in finished)
            row["steps_per_second"] = float(np.mean([r["steps_per_second"] for r in finished]))
            row["peak_memory_mb"] = float(max(r["peak_memory_mb"] for r in finished))
            hits = [r["threshold_timesteps"] for r in finished if r["threshold_timesteps"] is not None]
            row["threshold_reached"] = len(hits)
            row["threshold_median_timesteps"] = float(np.median(hits)) if hits else None
            seconds = [r["threshold_seconds"] for r in finished if r.get("threshold_seconds") is not None]
            row["threshold_median_seconds"] = float(np.median(seconds)) if seconds else None
            train_seconds = [r["train_seconds"] for r in finished if r.get("train_seconds") is not None]
            row["train_minutes_max"] = max(train_seconds) / 60 if train_seconds else None
            # Set-up, training, evaluations and checkpoints; unknown ("—") unless every finished run recorded it
            # (runs from before it was recorded have none).
            wall_seconds = [r.get("wall_seconds") for r in finished]
            row["wall_minutes_max"] = None if None in wall_seconds else max(wall_seconds) / 60
        # The best-evaluated model of each run, re-evaluated on final_eval_episodes fresh episodes.
        best_models = [r["best_mean_return"] for r in finished if r.get("best_mean_return") is not None]
        if best_models:
            row["best_model_iqm"], row["best_model_ci_low"], row["best_model_ci_high"] = iqm_interval(np.array(best_models))
            row["best_model_runs"] = len(best_models)
        # Each run's best evaluation (10-episode mean), so that a run that never reaches the threshold shows how close.
        bests = [max(p["mean_return"] for p in _curve(e)) for e in entries if _curve(e)]
        if bests:
            row["best_eval_iqm"], row["best_eval_ci_low"], row["best_eval_ci_high"] = iqm_interval(np.array(bests))
        at_matched = [next((p["mean_return"] for p in _curve(e) if p["timesteps"] >= matched), None) for e in entries]
        at_matched = np.array([x for x in at_matched if x is not None])
        if len(at_matched) and matched > 0:
            row["matched_iqm"], row["matched_ci_low"], row["matched_ci_high"] = iqm_interval(at_matched)
        row["at_minutes"] = {}
        for minutes in summary["time_marks"]:
            values = [return_at_minutes(e, minutes) for e in entries]
            values = np.array([v for v in values if v is not None])
            if len(values):
                iqm, low, high = iqm_interval(values)
                row["at_minutes"][f"{minutes:g}"] = {"iqm": iqm, "ci_low": low, "ci_high": high, "runs": len(values)}
        if finished:
            row["stopped_by"] = sorted({r.get("stopped_by", "n_timesteps") for r in finished})
            row["timesteps_median"] = float(np.median([r["timesteps"] for r in finished]))
        summary["algos"][algo] = row
    speeds = {algo: row.get("steps_per_second") for algo, row in summary["algos"].items()}
    if speeds.get("hmfp"):
        summary["speed_ratios"] = {
            f"hmfp/{algo}": speeds["hmfp"] / speed for algo, speed in speeds.items() if algo != "hmfp" and speed
        }
        for algo, row in summary["algos"].items():
            if speeds.get(algo):
                row["speed_vs_hmfp"] = speeds[algo] / speeds["hmfp"]
    return summary


def _fmt(value, digits: int = 1) -> str:
    return "—" if value is None else f"{value:,.{digits}f}"


def markdown_table(summary: dict) -> str:
    """The report's table: final return IQM [95% CI], mean ± std, matched-steps IQM, speed, threshold, memory."""
    threshold = summary["threshold"]
    lines = [
        f"| algorithm | runs finished | env steps | final return IQM [95% CI] | final mean ± std | "
        f"eval IQM at {summary['matched_timesteps']:,} steps | best eval IQM [95% CI] | "
        f"best model's final return IQM [95% CI] (runs) | "
        f"steps to {_fmt(threshold, 0)} (median, reached) | training minutes to {_fmt(threshold, 0)} (median) | "
        f"longest run (training minutes) | longest run (wall-clock minutes) | env steps/s | peak memory (MiB) |",
        "| --- | --- | --- | --- | --- | --- | --- | --- | --- | --- | --- | --- | --- | --- |",
    ]
    for algo, row in summary["algos"].items():
        final, matched, best = (_row_interval(row, name) for name in ("final", "matched", "best_eval"))
        mean = f"{_fmt(row.get('final_mean'))} ± {_fmt(row.get('final_std'))}" if "final_mean" in row else "—"
        best_model = _row_interval(row, "best_model") + (f" ({row['best_model_runs']})" if "best_model_iqm" in row else "")
        seconds = row.get("threshold_median_seconds")
        minutes = _fmt(None if seconds is None else seconds / 60)
        hit = (
            f"{_fmt(row.get('threshold_median_timesteps'), 0)} ({row['threshold_reached']}/{row['finished']})"
            if "threshold_reached" in row
            else "—"
        )
        lines.append(
            f"| {algo} | {row['finished']}/{row['runs']} | {_fmt(row.get('timesteps'), 0)} | {final} | {mean} | "
            f"{matched} | {best} | {best_model} | {hit} | {minutes} | {_fmt(row.get('train_minutes_max'))} | "
            f"{_fmt(row.get('wall_minutes_max'))} | {_fmt(row.get('steps_per_second'), 0)} | "
            f"{_fmt(row.get('peak_memory_mb'), 0)} |"
        )
    ratios = summary.get("speed_ratios", {})
    if ratios:
        lines.append("")
        lines.append(
            "Speed ratios (env steps/s, measured in this benchmark): "
            + ", ".join(f"{name} = {ratio:.2f}" for name, ratio in ratios.items())
        )
    return "\n".join(lines)


def _row_interval(row: dict, name: str) -> str:
    """``row``'s ``<name>_iqm [<name>_ci_low, <name>_ci_high]`` ("—": not measured)."""
    if f"{name}_iqm" not in row:
        return "—"
    return f"{_fmt(row[f'{name}_iqm'])} [{_fmt(row.get(f'{name}_ci_low'))}, {_fmt(row.get(f'{name}_ci_high'))}]"


def _interval(cell: dict | None) -> str:
    if cell is None:
        return "—"
    return f"{_fmt(cell.get('iqm'))} [{_fmt(cell.get('ci_low'))}, {_fmt(cell.get('ci_high'))}]"


def equal_compute_table(summary: dict) -> str:
    """
    The equal-compute view (a folder whose runs had ``--time-budget``): each algorithm's evaluation return at
    every quarter of the budget, env steps reached, training minutes to the threshold, env steps/s as a ratio
    to HMFP's. Empty when no command gave a time budget.
    """
    marks = summary.get("time_marks") or []
    if not marks:
        return ""
    threshold = _fmt(summary["threshold"], 0)
    lines = [
        "| algorithm | runs finished | "
        + " | ".join(f"return at {minutes:g} min, IQM [95% CI] (runs)" for minutes in marks)
        + f" | env steps reached (median) | stopped by | training minutes to {threshold} (median; runs reached) | "
        "env steps/s | env steps/s ÷ HMFP's |",
        "| --- | --- | " + " | ".join("---" for _ in marks) + " | --- | --- | --- | --- | --- |",
    ]
    for algo, row in summary["algos"].items():
        cells = []
        for minutes in marks:
            cell = row["at_minutes"].get(f"{minutes:g}")
            cells.append("—" if cell is None else f"{_interval(cell)} ({cell['runs']})")
        seconds = row.get("threshold_median_seconds")
        reached = (
            f"{_fmt(None if seconds is None else seconds / 60)} ({row['threshold_reached']}/{row['finished']})"
            if "threshold_reached" in row
            else "—"
        )
        lines.append(
            f"| {algo} | {row['finished']}/{row['runs']} | {' | '.join(cells)} | {_fmt(row.get('timesteps_median'), 0)} | "
            f"{', '.join(row.get('stopped_by', [])) or '—'} | {reached} | {_fmt(row.get('steps_per_second'), 0)} | "
            f"{_fmt(row.get('speed_vs_hmfp'), 2)} |"
        )
    return "\n".join(lines)


def equal_compute_section(summary: dict) -> list[str]:
    """The report's equal-compute heading, reading and table (nothing when no command gave a time budget)."""
    table = equal_compute_table(summary)
    if not table:
        return []
    return [
        f"## At equal compute: {summary['time_budget']:g} minutes of training per run",
        "",
        "Return at t minutes: each run's first evaluation once t minutes of training wall-clock had passed "
        "(evaluations and checkpoints not counted; runs also evaluate every --eval-minutes, so that evaluation "
        "falls at t within one update), or its last evaluation if it ended on its step budget before t; IQM over "
        "seeds with a 95% stratified-bootstrap interval (rliable). Env steps/s ÷ HMFP's: the ratio of training "
        "speeds measured in this folder.",
        "",
        table,
        "",
    ]


def run_rows(folder: pathlib.Path, runs: dict[str, list[dict]] | None = None) -> list[dict]:
    """
    One row per run: its budget, final and best-model returns, and the paper's per-run figures from its
    training episodes (max episode reward, max 100-episode average, last critic loss, hull velocity).

    :param folder: the benchmark folder
    :param runs: its runs (:func:`load_runs`; None: read them)
    """
    rows = []
    for algo, entries in (load_runs(folder) if runs is None else runs).items():
        for entry in entries:
            result, episodes = entry["result"] or {}, _episodes(entry)
            row = {"run": entry["name"], "algo": algo, "finished": bool(result)}
            row["timesteps"] = result.get("timesteps", max((p["timesteps"] for p in _curve(entry)), default=0))
            row["episodes"] = len(episodes)
            seconds = result.get("train_seconds", max((p["train_seconds"] for p in _curve(entry)), default=0.0))
            row["train_minutes"] = seconds / 60
            wall = result.get("wall_seconds", max((p.get("wall_seconds") or 0.0 for p in _curve(entry)), default=0.0))
            row["wall_minutes"] = wall / 60 if wall else None
            hit = result.get("threshold_wall_seconds")
            row["threshold_wall_minutes"] = None if hit is None else hit / 60
            for key in (
                "final_mean_return",
                "final_std_return",
                "best_eval_timesteps",
                "best_eval_return",
                "best_mean_return",
                "best_std_return",
            ):
                row[key] = result.get(key)
            if episodes:
                row["max_episode_reward"] = max(e["reward"] for e in episodes)
                row["max_avg100_reward"] = max(e["avg100_reward"] for e in episodes[99:]) if len(episodes) >= 100 else None
                losses = [e for e in episodes if e["critic_loss"] is not None]
                row["critic_loss"] = losses[-1]["critic_loss"] if losses else None
                row["critic_loss_key"] = losses[-1]["critic_loss_key"] if losses else None
                speeds = [e["mean_velocity"] for e in episodes[-100:] if e["mean_velocity"] is not None]
                row["mean_velocity_last100"] = float(np.mean(speeds)) if speeds else None
                peaks = [e["max_velocity"] for e in episodes if e["max_velocity"] is not None]
                row["max_velocity"] = max(peaks) if peaks else None
            rows.append(row)
    return rows


def runs_table(rows: list[dict]) -> str:
    """The per-run table of the report (see ``run_rows``)."""

    def pm(mean, std) -> str:
        return "—" if mean is None else f"{mean:.1f} ± {std:.1f}"

    lines = [
        "| run | env steps | training episodes | training minutes | wall-clock minutes | "
        "wall-clock minutes to the threshold | final return (mean ± std) | "
        "best eval (steps: return) | best model's final return | max episode reward | max 100-episode average | "
        "last critic loss | mean hull velocity, last 100 episodes (m/s) | max hull velocity (m/s) |",
        "| --- | --- | --- | --- | --- | --- | --- | --- | --- | --- | --- | --- | --- | --- |",
    ]
    for row in rows:
        best_eval = (
            "—" if row["best_eval_timesteps"] is None else f"{row['best_eval_timesteps']:,}: {row['best_eval_return']:.1f}"
        )
        loss = row.get("critic_loss")
        loss_text = (
            "—" if loss is None else f"{loss:.3g}" + (" (value loss)" if row["critic_loss_key"] == "train/value_loss" else "")
        )
        lines.append(
            f"| {row['run']}{'' if row['finished'] else ' (unfinished)'} | {row['timesteps']:,} | {row['episodes']:,} | "
            f"{row['train_minutes']:.1f} | {_fmt(row['wall_minutes'])} | {_fmt(row['threshold_wall_minutes'])} | "
            f"{pm(row['final_mean_return'], row['final_std_return'])} | {best_eval} | "
            f"{pm(row['best_mean_return'], row['best_std_return'])} | {_fmt(row.get('max_episode_reward'))} | "
            f"{_fmt(row.get('max_avg100_reward'))} | {loss_text} | {_fmt(row.get('mean_velocity_last100'), 2)} | "
            f"{_fmt(row.get('max_velocity'), 2)} |"
        )
    return "\n".join(lines)


def _band(ax, entries: list[dict], x_key: str, label: str) -> None:
    curves = [_curve(e) for e in entries if _curve(e)]
    if not curves:
        return
    length = min(len(c) for c in curves)
    x = np.mean([[p[x_key] for p in c[:length]] for c in curves], axis=0)
    y = np.array([[p["mean_return"] for p in c[:length]] for c in curves])
    mean, std = y.mean(0), y.std(0)
    ax.plot(x, mean, label=f"{label} (n={len(curves)})")
    ax.fill_between(x, mean - std, mean + std, alpha=0.2)


def minute_grid_scores(entries: list[dict], grid: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """
    The runs' returns on a grid of training minutes (runs x points): at each minute, the last evaluation made
    by then, held after a finished run's end; only the grid points where every run has a value are kept.

    :return: the kept minutes and the scores there
    """
    rows = []
    for entry in entries:
        curve = _curve(entry)
        minutes = np.array([p["train_seconds"] / 60 for p in curve])
        returns = np.array([p["mean_return"] for p in curve])
        index = np.searchsorted(minutes, grid, side="right") - 1
        row = np.where(index >= 0, returns[np.clip(index, 0, None)], np.nan)
        if entry["result"] is None:  # unfinished: nothing known past its last evaluation
            row[grid > minutes[-1]] = np.nan
        rows.append(row)
    scores = np.array(rows)
    keep = ~np.isnan(scores).any(axis=0)
    return grid[keep], scores[:, keep]


def _iqm_band_by_minute(ax, entries: list[dict], label: str, color) -> None:
    """One algorithm's IQM over runs against training minutes with its 95% CI (rliable's sample-efficiency curve)."""
    from rliable import plot_utils

    entries = [e for e in entries if _curve(e)]
    if not entries:
        return
    end = max(_curve(e)[-1]["train_seconds"] / 60 for e in entries)
    minutes, scores = minute_grid_scores(entries, np.linspace(0, end, 121))
    if not len(minutes):
        return
    iqm, low, high = iqm_curves(scores)
    name = f"{label} (n={len(entries)})"
    plot_utils.plot_sample_efficiency_curve(
        minutes,
        {name: iqm},
        {name: (low, high)},
        colors={name: color},
        ax=ax,
        marker="",
        linewidth=1.5,
        xlabel="",
        ylabel="",
        labelsize="medium",
        ticklabelsize="medium",
    )


def _label_return_axes(ax, xlabel: str) -> None:
    ax.set_xlabel(xlabel)
    ax.set_ylabel("deterministic eval return")
    ax.grid(alpha=0.3)
    ax.legend()


def _save_figure(fig, path: pathlib.Path) -> pathlib.Path:
    import matplotlib.pyplot as plt

    fig.tight_layout()
    fig.savefig(path, dpi=100)
    plt.close(fig)
    return path


def figures(folder: pathlib.Path, runs: dict[str, list[dict]] | None = None) -> list[pathlib.Path]:
    """
    Return-vs-steps and return-vs-wall-clock (mean ± std band per algorithm), return against training minutes (IQM
    with its 95% CI, rliable's sample-efficiency curve), and the paper's four panels per algorithm.

    :param folder: the benchmark folder, where the PNG files are written
    :param runs: its runs (:func:`load_runs`; None: read them)
    """
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    meta = json.loads((folder / "meta.json").read_text())
    env_id = meta["protocol"]["env_id"]
    runs = load_runs(folder) if runs is None else runs
    written = []
    fig, axes = plt.subplots(1, 2, figsize=(12, 4.5))
    for algo, entries in runs.items():
        _band(axes[0], entries, "timesteps", algo)
        _band(axes[1], entries, "train_seconds", algo)
    for ax, xlabel in zip(axes, ["env steps", "training wall-clock (s)"]):
        _label_return_axes(ax, xlabel)
    fig.suptitle(f"{env_id}: evaluation return (mean ± std over seeds)")
    written.append(_save_figure(fig, folder / "returns.png"))

    # The equal-compute view: every algorithm on one plot against training minutes, IQM with its 95% CI.
    fig, ax = plt.subplots(figsize=(8, 5))
    for (algo, entries), color in zip(runs.items(), plt.rcParams["axes.prop_cycle"].by_key()["color"] * 2):
        _iqm_band_by_minute(ax, entries, algo, color)
    threshold = meta["protocol"].get("threshold")
    if threshold is not None:
        ax.axhline(threshold, color="grey", ls="--", lw=0.8)
    _label_return_axes(ax, "training wall-clock (minutes; evaluations not counted)")
    ax.set_title(f"{env_id}: evaluation return against training time (IQM over seeds, 95% CI)")
    written.append(_save_figure(fig, folder / "returns_by_minute.png"))

    for algo, entries in runs.items():
        fig, axes = plt.subplots(2, 2, figsize=(12, 8))
        loss_label = "critic loss"
        velocity_title = f"D) hull velocity: {env_id} has none"
        for entry in entries:
            episodes = _episodes(entry)
            if not episodes:
                continue
            x = [e["episode"] for e in episodes]
            axes[0, 0].plot(x, [e["reward"] for e in episodes], lw=0.5, label=entry["name"])
            axes[0, 1].plot(x, [e["avg100_reward"] for e in episodes], label=entry["name"])
            losses = [(e["episode"], e["critic_loss"]) for e in episodes if e["critic_loss"] is not None]
            if losses:
                axes[1, 0].plot(*zip(*losses), lw=0.7, label=entry["name"])
                if (entry["result"] or {}).get("critic_loss_key") == "train/value_loss":
                    loss_label = "value loss (no Q-critic)"
            velocities = [(e["episode"], e["mean_velocity"]) for e in episodes if e["mean_velocity"] is not None]
            if velocities:
                axes[1, 1].plot(*zip(*velocities), lw=0.5, label=entry["name"])
                velocity_title = "D) mean hull velocity per episode (m/s, obs[2] / 0.12)"
        titles = ["A) reward per episode", "B) average reward (100 episodes)", f"C) {loss_label} per episode", velocity_title]
        for ax, title in zip(axes.flat, titles):
            ax.set_title(title)
            ax.set_xlabel("training episode")
            ax.grid(alpha=0.3)
        axes[1, 0].set_yscale("log")
        axes[0, 0].legend(fontsize=7)
        fig.suptitle(f"{algo} on {env_id}: the paper's per-episode curves")
        fig.tight_layout()
        path = folder / f"episodes_{algo}.png"
        fig.savefig(path, dpi=90)
        plt.close(fig)
        written.append(path)
    return written


def machine_lines(meta: dict) -> list[str]:
    """
    The report's machine paragraph: the last command's machine, and, where the machine speeds measured by the
    folder's commands (``machine.speed``, see :func:`sb3_hmfp.benchmark.suite.machine_speed`) differ by more than
    :data:`SPEED_TOLERANCE`, a warning that its minutes and env steps/s may not compare across those commands.
    """
    machine = meta["commands"][-1]["machine"]
    speed = machine.get("speed")
    lines = [
        f"Machine (last command): {machine['cpu']}, {machine['cores']} cores, "
        f"{machine['torch_threads_per_run']} torch thread per run"
        + (
            f", {speed['env_steps_per_second']:,.0f} walker env steps/s and {speed['updates_per_second']:,.0f} "
            "MLP updates/s on one core"
            if speed
            else ""
        )
        + (
            f"; commit {machine['commit'][:10]}{' (with uncommitted changes)' if machine['uncommitted_changes'] else ''}"
            if machine["commit"]
            else "; no git commit recorded (not a git checkout, or git unavailable)"
        )
        + ".  ",
        "Versions: " + ", ".join(f"{k} {v}" for k, v in machine["versions"].items() if v) + ".",
    ]
    speeds = [(entry["date"], entry["machine"].get("speed")) for entry in meta["commands"]]
    measured = [s for _, s in speeds if s]
    unmeasured = [date for date, s in speeds if not s]
    for key, what in (("env_steps_per_second", "env steps/s"), ("updates_per_second", "updates/s")):
        values = [s[key] for s in measured]
        if values and max(values) > SPEED_TOLERANCE * min(values):
            lines += [
                "",
                f"**Speeds measured apart:** this folder's commands measured the CPU at {min(values):,.0f} to "
                f"{max(values):,.0f} {what}, more than {SPEED_TOLERANCE:g}× apart: another machine, or this one "
                "under other load (the probe runs beside the runs already going). Its minutes and env steps/s "
                "compare only between runs made side by side on one machine.",
            ]
            break
    if measured and unmeasured:
        lines += [
            "",
            f"Machine speed not measured for the commands of {', '.join(unmeasured)} (made before the benchmark "
            "measured it): minutes and env steps/s compare across commands only if those ran on the same machine.",
        ]
    return lines


def config_entry_lines(runs: dict[str, list[dict]], env_id: str) -> list[str]:
    """One line for each algorithm whose runs trained with another env's config entry (an earlier version's)."""
    lines = []
    for algo, entries in runs.items():
        names = {((entry["result"] or entry["state"] or {}).get("config_entry")) for entry in entries} - {None, env_id}
        if names:
            quoted = ", ".join(f"`{name}`" for name in sorted(names))
            lines += [f"{algo} trains with its config's {quoted} entry, unchanged: the config has none for {env_id}.", ""]
    return lines


def write_report(folder: str | pathlib.Path) -> str:
    """Rebuild ``report.md``, ``summary.json`` and the figures of a benchmark folder; return the markdown."""
    folder = pathlib.Path(folder)
    if not (folder / "meta.json").exists():
        raise FileNotFoundError(f"{folder} is not a benchmark folder (no meta.json)")
    meta = json.loads((folder / "meta.json").read_text())
    runs = load_runs(folder)
    summary = summarize(folder, runs)
    table = markdown_table(summary)
    rows = run_rows(folder, runs)
    images = figures(folder, runs)
    commands = [f"- {entry['date']}: `{entry['command']}`" for entry in meta["commands"]]
    text = "\n".join(
        [
            f"# Benchmark: {summary['env_id']}",
            "",
            "Commands that built this folder (a run started again with a larger budget resumes from its checkpoint):",
            "",
            *commands,
            "",
            *machine_lines(meta),
            "",
            *config_entry_lines(runs, summary["env_id"]),
            f"Protocol: deterministic evaluation on a separate env every {meta['protocol']['eval_freq']:,} env steps "
            f"({meta['protocol']['eval_episodes']} episodes), final evaluation over {meta['protocol']['final_eval_episodes']} "
            "episodes. Final return: IQM over seeds of each run's final mean, 95% stratified-bootstrap interval (rliable). "
            "Training minutes exclude evaluation and checkpoint time; wall-clock minutes are the whole run (set-up, "
            "training, evaluations, checkpoints, final evaluations; summed over the pieces of a resumed run). Both are "
            "measured on a shared machine (up to n-jobs runs at once, plus any other benchmark started beside them), "
            "so compare speeds within one table. "
            "Best eval: IQM over seeds of each run's best periodic evaluation. Best model: the model of that "
            "evaluation (kept as rl-zoo's EvalCallback keeps best_model.zip), re-evaluated on as many fresh episodes "
            "as the final evaluation.",
            "",
            table,
            "",
            *equal_compute_section(summary),
            "Per run (the last five columns are the paper's figures, from the training episodes; hull velocity is "
            "obs[2] / 0.12, the hull's horizontal velocity in Box2D metres per second):",
            "",
            runs_table(rows),
            "",
            *[f"![{image.stem}]({image.name})" for image in images],
            "",
        ]
    )
    (folder / "report.md").write_text(text)
    (folder / "summary.json").write_text(json.dumps(dict(summary, runs=rows), indent=1))
    return text
