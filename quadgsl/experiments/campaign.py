"""Campaigns: many gas-source searches (end-to-end on the walking robot, or on the grid environment)
over scenarios × policies × starts × seeds, in parallel through the shared executor
(:func:`quadgsl.experiments.executor.run_tasks`).

Each episode (:mod:`quadgsl.experiments.campaign_episodes`) is one row of a CSV table
(:data:`COLUMNS`); the summary (:mod:`quadgsl.experiments.campaign_summary`) groups the rows per
``(mode, policy)``: episodes, success rate, falls, collisions, mean overhead rate over the
successful episodes, and — when both modes ran on the same episodes — the paired ratio of the
end-to-end overhead rate to the grid environment's (over the episodes both found).

The CSV is a :class:`quadgsl.experiments.table.ResultsTable` keyed by :data:`KEY_COLUMNS`: rows are
appended as episodes finish, so a killed campaign keeps them and ``resume=True`` runs only the
missing episodes (and those that failed). When the campaign ends (or is interrupted) the CSV is
rewritten in task order with its summary next to it. A new campaign over an existing CSV streams
into :func:`partial_path` instead and replaces the CSV only once every episode has finished: an
interrupted run never replaces a complete file.
"""

from __future__ import annotations

import csv
import dataclasses
import json
import math
import zlib
from collections.abc import Iterable, Sequence
from pathlib import Path
from typing import Any

import numpy as np

from quadgsl import QuadgslError
from quadgsl.experiments.campaign_episodes import (
    COLUMNS,
    MODES,
    EpisodeTask,
    run_episode,
    run_grid_episode,
)
from quadgsl.experiments.campaign_summary import format_summary, summarize
from quadgsl.experiments.executor import TaskResult, run_tasks
from quadgsl.experiments.table import ResultsTable, csv_text, interrupt_hook
from quadgsl.io import atomic_write
from quadgsl.plume.field import load_field
from quadgsl.robot.params import RobotParams
from quadgsl.scenario import load_scenario
from quadgsl.sim.mission import MissionConfig, cell_centre, load_navigation, prepare_mission

__all__ = [
    "COLUMNS",
    "KEY_COLUMNS",
    "MODES",
    "EpisodeTask",
    "expand_starts",
    "format_summary",
    "make_tasks",
    "parse_list",
    "parse_row",
    "parse_seeds",
    "parse_starts",
    "partial_path",
    "random_starts",
    "read_csv",
    "rows_to_csv",
    "run_campaign",
    "run_episode",
    "run_grid_episode",
    "summarize",
    "validate_tasks",
]

#: The columns that identify an episode: a resumed campaign skips the keys already in its CSV.
KEY_COLUMNS = ("policy", "scenario", "start", "seed", "mode")


def parse_list(text: str, what: str) -> list[str]:
    """A comma-separated list of non-empty items."""
    items = [s.strip() for s in text.split(",") if s.strip()]
    if not items:
        raise QuadgslError(f"--{what}: empty list")
    return items


def parse_starts(text: str) -> list[str]:
    """Starts: ``;``-separated items when given (``X,Y;X,Y;exp1``), else comma-separated names; a
    lone ``X,Y`` of two numbers is one start."""
    if ";" in text:
        items = [s.strip() for s in text.split(";") if s.strip()]
    else:
        parts = [s.strip() for s in text.split(",") if s.strip()]
        items = [text.strip()] if len(parts) == 2 and all(_is_number(p) for p in parts) else parts
    if not items:
        raise QuadgslError("--starts: empty list")
    return items


def _is_number(text: str) -> bool:
    try:
        float(text)
        return True
    except ValueError:
        return False


def parse_seeds(text: str) -> list[int]:
    """Seeds: ``0,1,2``, a range ``0-4`` (inclusive) or ``xN`` meaning ``0..N-1``
    (``x5`` = 0,1,2,3,4)."""
    text = text.strip()
    try:
        if text.startswith("x"):
            n = int(text[1:])
            if n < 1:
                raise ValueError
            return list(range(n))
        if "-" in text[1:] and "," not in text:
            a, b = text.split("-", 1) if not text.startswith("-") else (text, "")
            lo, hi = int(a), int(b)
            if hi < lo:
                raise ValueError
            return list(range(lo, hi + 1))
        return [int(s) for s in text.split(",") if s.strip()]
    except ValueError:
        raise QuadgslError(
            f"--seeds {text!r}: expected 0,1,2 or a range 0-4 or x5 (= 0..4)"
        ) from None


def random_starts(scenario_spec: str, n: int) -> list[str]:
    """``n`` distinct random start cells of a scenario as ``"X,Y"`` cell centres (m): free cells of
    the mission's navigation grid (obstacles dilated by the robot's footprint) that can reach the
    source and are not at or next to it — the evaluation's start distribution. Deterministic per
    scenario name, so every policy and mode of a campaign gets the same starts."""
    cell = MissionConfig().cell
    scen, _fld, maps = load_navigation(scenario_spec, cell, RobotParams().footprint_radius)
    free = maps.free_starts()
    if n < 1 or n > len(free):
        raise QuadgslError(
            f"--starts random:{n}: scenario {scen.name!r} has {len(free)} possible start cells"
        )
    rng = np.random.default_rng(zlib.crc32(scen.name.encode()))
    pick = free[np.sort(rng.choice(len(free), size=n, replace=False))]
    return ["{:g},{:g}".format(*cell_centre((int(iy), int(ix)), cell)) for iy, ix in pick]


def _scenario_of(spec: str) -> Any:
    """The scenario of a name or TOML path, or the one a field ``.npz`` carries."""
    return load_field(spec).scenario if Path(spec).suffix == ".npz" else load_scenario(spec)


def expand_starts(scenario_spec: str, starts: Sequence[str]) -> list[str]:
    """Starts of one scenario: ``all`` = its named starts (sorted); ``random:N`` = N random start
    cells (:func:`random_starts`); names and ``X,Y`` pass through."""
    out: list[str] = []
    for s in starts:
        if s.startswith("random:"):
            try:
                n = int(s.split(":", 1)[1])
            except ValueError:
                raise QuadgslError(
                    f"--starts {s!r}: expected random:N with N a whole number"
                ) from None
            out.extend(random_starts(scenario_spec, n))
        elif s == "all":
            named = sorted(dict(_scenario_of(scenario_spec).starts))
            if not named:
                raise QuadgslError(f"scenario {scenario_spec!r} has no named starts (--starts all)")
            out.extend(named)
        else:
            out.append(s)
    return out


def make_tasks(
    scenarios: Sequence[str],
    policies: Sequence[str],
    starts: Sequence[str],
    seeds: Sequence[int],
    modes: Sequence[str] = ("e2e",),
    max_steps: int | None = None,
    rough: bool = False,
    sensing: str = "robot",
) -> list[EpisodeTask]:
    """Every combination, modes innermost (so paired e2e/grid episodes sit next to each other);
    ``sensing``: the grid episodes' sensing mode."""
    for m in modes:
        if m not in MODES:
            raise QuadgslError(f"--mode {m!r}: choose from {', '.join(MODES)}")
    tasks = []
    for sc in scenarios:
        for st in expand_starts(sc, starts):
            for pol in policies:
                for seed in seeds:
                    for m in modes:
                        tasks.append(
                            EpisodeTask(m, sc, pol, st, int(seed), max_steps, rough, sensing)
                        )
    return tasks


def validate_tasks(tasks: Iterable[EpisodeTask]) -> None:
    """Check every (scenario, policy, start) once, in this process, BEFORE any episode runs: a bad
    start, a policy of another window size or a scenario without a field raises here."""
    seen = set()
    for t in tasks:
        key = (t.scenario, t.policy, t.start)
        if key in seen:
            continue
        seen.add(key)
        prepare_mission(t.scenario, t.policy, t.start, MissionConfig())


# ---------------------------------------------------------------------------------------------
# tables


def _fmt(v: Any) -> str:
    """A row value as CSV text: None empty, bools 1/0, floats to 6 significant digits (non-finite
    empty)."""
    if v is None:
        return ""
    if isinstance(v, bool):
        return "1" if v else "0"
    if isinstance(v, float):
        return "" if not math.isfinite(v) else f"{v:.6g}"
    return str(v)


def rows_to_csv(rows: Sequence[dict[str, Any]]) -> str:
    """The CSV text of ``rows`` (header :data:`COLUMNS`; missing values empty)."""
    return csv_text(COLUMNS, (_full_row(r) for r in rows), _fmt)


def read_csv(path: str | Path) -> list[dict[str, str]]:
    """Every row of a campaign CSV, as strings."""
    with open(path, newline="") as fh:
        return list(csv.DictReader(fh))


_INT_COLUMNS = ("seed", "steps")
_BOOL_COLUMNS = ("success", "fell", "collision")
_TEXT_COLUMNS = ("mode", "scenario", "policy", "start", "reason", "error")


def parse_row(row: dict[str, str]) -> dict[str, Any]:
    """A CSV row read back as the values :func:`run_episode` returns: ints, bools (``1``/``0``),
    floats, text; an empty number is None."""
    out: dict[str, Any] = {}
    for k in COLUMNS:
        v = row.get(k, "")
        if k in _TEXT_COLUMNS:
            out[k] = v
        elif v == "":
            out[k] = None
        elif k in _BOOL_COLUMNS:
            out[k] = v == "1"
        elif k in _INT_COLUMNS:
            out[k] = int(v) if v.lstrip("-").isdigit() else float(v)
        else:
            out[k] = float(v)
    return out


def _full_row(row: dict[str, Any]) -> dict[str, Any]:
    return {k: row.get(k) for k in COLUMNS}


def partial_path(out: str | Path) -> Path:
    """Where a new campaign over an existing CSV ``out`` keeps its rows until it completes."""
    return Path(out).with_suffix(".partial.csv")


def open_table(out: Path, resume: bool) -> ResultsTable:
    """The table a campaign into ``out`` appends to: ``out`` itself when it is new or resumed, the
    :func:`partial_path` when a new campaign would replace an existing ``out`` (and when resuming
    such a campaign). A stale partial file is dropped when not resuming."""
    work = partial_path(out)
    if not resume and work.exists():
        work.unlink()
    if resume and work.exists():
        path = work
    elif resume or not out.exists():
        path = out
    else:
        path = work
    path.parent.mkdir(parents=True, exist_ok=True)
    return ResultsTable(path, COLUMNS, KEY_COLUMNS, fmt=_fmt, what="campaign")


def run_campaign(
    tasks: Sequence[EpisodeTask],
    out: str | Path,
    executor: str = "local",
    workers: int | None = None,
    progress: bool = True,
    resume: bool = False,
) -> tuple[list[dict[str, Any]], dict[str, Any]]:
    """Run the episodes into the CSV ``out`` and its summary ``out`` with suffix ``.summary.json``.

    Rows are appended to the table (:func:`open_table`) as episodes finish. At the end ``out``
    holds one row per task in task order (then any other rows a resumed table held) and the summary
    of those rows, both written atomically. On an interruption (Ctrl-C, an error) the finished rows
    are kept: ``out`` and its summary are rewritten from them when ``out`` was the table, while a
    new campaign over an existing ``out`` leaves it untouched (its rows stay in
    :func:`partial_path` for ``resume``).

    resume: skip the episodes whose key (:data:`KEY_COLUMNS`) already has a row without an error;
    the stored rows enter the summary with the 6 significant digits of the CSV. The key does not
    hold ``max_steps`` or ``rough``: resume with the same settings. Returns ``(rows, summary)``.
    """
    out = Path(out)
    tasks = list(tasks)
    table = open_table(out, resume)
    stored: dict[tuple[str, ...], dict[str, Any]] = {}
    if resume:  # the last row of a key wins: a retried episode's row follows its failed one
        for r in table.read():
            stored[table.key_of(r)] = parse_row(r)
    done = {k for k, r in stored.items() if not r["error"]}
    todo = [i for i, t in enumerate(tasks) if _task_key(table, t) not in done]
    fresh: dict[int, dict[str, Any]] = {}
    complete = False
    try:
        stream = run_tasks(
            run_episode,
            [tasks[i] for i in todo],
            executor=executor,
            workers=workers,
            progress=progress,
            desc="episodes",
        )
        for n, res in enumerate(stream, 1):
            row = _row_of(res)
            fresh[todo[res.index]] = row
            table.append(_full_row(row))
            interrupt_hook(n)
        complete = True
    finally:
        rows = _final_rows(table, tasks, fresh, stored)
        if complete or table.path == out:
            summary = _write_final(table, rows, out)
            if table.path != out:
                table.path.unlink()
    return rows, summary


def _task_key(table: ResultsTable, t: EpisodeTask) -> tuple[str, ...]:
    """The key (:data:`KEY_COLUMNS`) of a task's row, as stored."""
    return table.key_of(dataclasses.asdict(t))


def _row_of(res: TaskResult) -> dict[str, Any]:
    """The CSV row of one finished episode; a failed one names the last line of its error."""
    if res.ok:
        row: dict[str, Any] = res.value
        return row
    t = res.task
    err = (res.error or "").strip().splitlines()
    return dict(
        mode=t.mode,
        scenario=t.scenario,
        policy=t.policy,
        start=t.start,
        seed=t.seed,
        error=err[-1] if err else "failed",
    )


def _final_rows(
    table: ResultsTable,
    tasks: Sequence[EpisodeTask],
    fresh: dict[int, dict[str, Any]],
    stored: dict[tuple[str, ...], dict[str, Any]],
) -> list[dict[str, Any]]:
    """One row per task that has one, in task order (this run's, else the stored one), then the
    stored rows of no task, in table order."""
    rows = []
    keys = set()
    for i, t in enumerate(tasks):
        key = _task_key(table, t)
        keys.add(key)
        row = fresh.get(i, stored.get(key))
        if row is not None:
            rows.append(row)
    rows += [r for k, r in stored.items() if k not in keys]
    return rows


def _write_final(table: ResultsTable, rows: Sequence[dict[str, Any]], out: Path) -> dict[str, Any]:
    """``out`` (the rows, in ``table``'s format) and ``out.summary.json`` (their summary), each
    atomically."""
    summary = summarize(rows)
    table.rewrite([_full_row(r) for r in rows], out)
    with atomic_write(out.with_suffix(".summary.json"), "w") as fh:
        json.dump(summary, fh, indent=2)
    return summary
