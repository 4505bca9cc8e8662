"""quadgsl tune: the parameter space, bad input, studies shared by processes, kill -9 and resume,
show / export, and the TOML reader of controller parameters. Tiny budgets: 1-3 s walks."""

from __future__ import annotations

import contextlib
import math
import os
import signal
import sqlite3
import subprocess
import sys
import time
from pathlib import Path
from typing import Any

import pytest

optuna = pytest.importorskip("optuna")

from quadgsl import QuadgslError  # noqa: E402
from quadgsl.cli import main  # noqa: E402
from quadgsl.control.config_file import (  # noqa: E402
    config_toml_text,
    read_config_toml,
    write_config_toml,
)
from quadgsl.experiments import tune as T  # noqa: E402
from quadgsl.experiments import tune_trial  # noqa: E402
from quadgsl.experiments.tune_report import best_rows, export_toml  # noqa: E402
from quadgsl.experiments.tune_space import TuneSpec, parse_param, parse_seeds  # noqa: E402

REPO = Path(__file__).resolve().parents[2]

#: A tiny walking study: two parameters, one command, flat ground, 1.5 s walks.
TINY = [
    "tune",
    "--params",
    "gait.swing_height=0.02:0.05",
    "body.kp",
    "--objective",
    "tracking_error",
    "--terrain",
    "flat",
    "--seeds",
    "0",
    "--seconds",
    "1.5",
    "--prune-tracking",
    "100",
    "--no-progress",
]


def _study(name: str, url: str) -> Any:
    return optuna.load_study(study_name=name, storage=url)


def _finished(study: Any) -> list[Any]:
    states = (optuna.trial.TrialState.COMPLETE, optuna.trial.TrialState.PRUNED)
    return [t for t in study.get_trials(deepcopy=False) if t.state in states]


# ------------------------------------------------------------------------------------ the space
def test_parse_param_ranges() -> None:
    p = parse_param("gait.period")
    assert (p.name, p.type_name, p.lo, p.hi, p.log) == ("gait.period", "float", 0.15, 1.0, False)
    p = parse_param("body.ki=0.5:10:log")
    assert (p.lo, p.hi, p.log) == (0.5, 10.0, True)
    assert parse_param("body.repetitive_bins=10:40").type_name == "int"
    assert parse_param("mission.speed=0.1:0.2").is_mission
    assert parse_seeds("0-2") == (0, 1, 2)
    assert parse_seeds("4,7") == (4, 7)


@pytest.mark.parametrize(
    ("text", "needle"),
    [
        ("gait.nope", "unknown parameter 'gait.nope'"),
        ("gait.period=fast:0.5", "'fast' is not a float"),
        ("gait.period=0.1:0.5", "outside gait.period's declared [0.15, 1]"),
        ("gait.period=0.5:0.3", "LO must be < HI"),
        ("body.repetitive_bins=4.5:10", "is not a int"),
        ("mission.cell", "unknown mission parameter"),
        ("body.kd=0:0.5:log", "LO > 0"),
    ],
)
def test_parse_param_errors(text: str, needle: str) -> None:
    with pytest.raises(QuadgslError, match=None) as err:
        parse_param(text)
    assert needle in str(err.value)


def test_spec_errors() -> None:
    with pytest.raises(QuadgslError, match="unknown; walk objectives"):
        TuneSpec.from_args(["body.kp"], ["speed"])
    with pytest.raises(QuadgslError, match="cannot be mixed"):
        TuneSpec.from_args(["body.kp"], ["tracking_error", "success"])
    with pytest.raises(QuadgslError, match="mission parameter"):
        TuneSpec.from_args(["mission.speed"], ["tracking_error"])
    with pytest.raises(QuadgslError, match="need --scenarios"):
        TuneSpec.from_args(["mission.speed"], ["success"])
    with pytest.raises(QuadgslError, match="given twice"):
        TuneSpec.from_args(["body.kp"], ["tracking_error"], fixed=["body.kp=1"])
    with pytest.raises(QuadgslError, match="needs a --command that walks"):
        TuneSpec.from_args(["body.kp"], ["cost_of_transport"], commands=["0,0,0.5"])
    with pytest.raises(QuadgslError, match=r"limits\.max_vx"):
        TuneSpec.from_args(["body.kp"], ["tracking_error"], commands=["0.5,0,0"]).validate()


# ------------------------------------------------------------------------------------ bad input
@pytest.mark.parametrize(
    ("extra", "needle"),
    [
        (["--params", "gait.nope"], "unknown parameter"),
        (["--params", "gait.period=a:b"], "is not a float"),
        (["--params", "gait.period=0.05:0.3"], "declared"),
        (["--objective", "happiness"], "unknown"),
        (["--storage", "nosuchdialect://x"], "cannot open it"),
        (["--sampler", "cmaes", "--objective", "tracking_error", "tilt_rms_deg"], "single-obj"),
        (["--objective", "success", "--scenarios", "lab", "--starts", "nowhere"], "named start"),
    ],
)
def test_bad_input_one_error_nothing_written(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch, capsys: Any, extra: list[str], needle: str
) -> None:
    monkeypatch.chdir(tmp_path)
    argv = [*TINY, "--study", "bad", "--trials", "1", *extra]
    assert main(argv) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and needle in err[0], err
    assert list(tmp_path.iterdir()) == []


def test_storage_that_cannot_be_opened(tmp_path: Path, capsys: Any) -> None:
    blocker = tmp_path / "a_file"
    blocker.write_text("not a folder")
    url = f"sqlite:///{blocker}/study.db"
    assert main([*TINY, "--study", "s", "--trials", "1", "--storage", url]) == 2
    assert "cannot create" in capsys.readouterr().err
    garbage = tmp_path / "garbage.db"
    garbage.write_bytes(b"this is not an SQLite database" * 100)
    assert main([*TINY, "--study", "s", "--trials", "1", "--storage", f"sqlite:///{garbage}"]) == 2
    assert "cannot open it" in capsys.readouterr().err
    assert garbage.read_bytes() == b"this is not an SQLite database" * 100


def test_study_space_mismatch_refused(tmp_path: Path, capsys: Any) -> None:
    url = f"sqlite:///{tmp_path / 's.db'}"
    assert main([*TINY, "--study", "s", "--trials", "1", "--storage", url]) == 0
    before = [(t.number, t.state, t.params) for t in _study("s", url).trials]
    other = [a if a != "body.kp" else "body.kp=0.5:2" for a in TINY]
    capsys.readouterr()
    assert main([*other, "--study", "s", "--trials", "3", "--storage", url]) == 2
    err = capsys.readouterr().err
    assert "different parameter space" in err and "params" in err
    assert (
        main(
            [
                *TINY,
                "--objective",
                "tilt_rms_deg",
                "--study",
                "s",
                "--trials",
                "3",
                "--storage",
                url,
            ]
        )
        == 2
    )
    assert "objectives" in capsys.readouterr().err
    assert [(t.number, t.state, t.params) for t in _study("s", url).trials] == before


# ------------------------------------------------------------------------------------ a study
def test_tune_show_export_roundtrip(tmp_path: Path, capsys: Any) -> None:
    url = f"sqlite:///{tmp_path / 't.db'}"
    argv = [*TINY, "--study", "t", "--trials", "3", "--storage", url, "--seed", "1"]
    assert main(argv) == 0
    assert len(_finished(_study("t", url))) == 3
    assert main(argv) == 0  # rerun: the study is complete, nothing more runs
    assert len(_study("t", url).trials) == 3
    capsys.readouterr()
    out_dir, toml = tmp_path / "plots", tmp_path / "best.toml"
    show = ["tune", "show", "--study", "t", "--storage", url, "--out", str(out_dir)]
    assert main([*show, "--export", str(toml)]) == 0
    text = capsys.readouterr().out
    assert "| trial | tracking_error | gait.swing_height | body.kp |" in text
    assert {p.name for p in out_dir.iterdir()} >= {"history.png", "importances.png", "slice.png"}
    best = best_rows(_study("t", url))[0]
    sets = read_config_toml(toml)
    assert sets == [
        f"gait.swing_height={best['gait.swing_height']!r}",
        f"body.kp={best['body.kp']!r}",
    ]
    assert "[gait]\nswing_height = " in toml.read_text()


def _fake_run_one(outcomes: dict[int, dict[str, Any]]) -> Any:
    """A run_one stand-in: per seed, the row's ``fell`` and ``tracking_error``."""

    def fake(run: Any) -> dict[str, Any]:
        o = outcomes[run.seed]
        return {
            "tracking_error": o["tracking_error"],
            "roll_rms_deg": 1.0,
            "pitch_rms_deg": 1.0,
            "cost_of_transport": math.nan,
            "mech_power_w": 50.0,
            "foot_slip": 0.05,
            "fell": o["fell"],
        }

    return fake


@pytest.mark.parametrize(
    ("outcomes", "stopped", "walks"),
    [
        ({0: {"fell": 1, "tracking_error": 0.1}, 1: {"fell": 0, "tracking_error": 0.1}}, "fell", 1),
        (
            {0: {"fell": 0, "tracking_error": 0.9}, 1: {"fell": 0, "tracking_error": 0.1}},
            "tracking",
            1,
        ),
        ({0: {"fell": 0, "tracking_error": 0.1}, 1: {"fell": 1, "tracking_error": 0.1}}, "fell", 2),
        ({0: {"fell": 0, "tracking_error": 0.1}, 1: {"fell": 0, "tracking_error": 0.3}}, None, 2),
    ],
)
@pytest.mark.parametrize("objectives", [["tracking_error"], ["tracking_error", "tilt_rms_deg"]])
def test_falls_and_bad_tracking_stop_a_trial(
    tmp_path: Path,
    monkeypatch: pytest.MonkeyPatch,
    outcomes: Any,
    stopped: Any,
    walks: int,
    objectives: list[str],
) -> None:
    monkeypatch.setattr(tune_trial, "run_one", _fake_run_one(outcomes))
    spec = TuneSpec.from_args(["body.kp"], objectives, seeds="0-1", prune_tracking=0.5)
    url = f"sqlite:///{tmp_path / 'f.db'}"
    report = T.run_tune(spec, "f", 1, storage=url, progress=False)
    (trial,) = _study("f", url).trials
    assert len(trial.user_attrs["walks"]) == walks
    if stopped is None:
        assert trial.state == optuna.trial.TrialState.COMPLETE
        assert trial.values[0] == pytest.approx(0.2)
        assert report.best and report.best[0]["trial"] == 0
    else:
        assert trial.state == optuna.trial.TrialState.PRUNED
        assert trial.user_attrs["stopped"] == stopped
        assert report.best == []


def test_mission_study(tmp_path: Path) -> None:
    url = f"sqlite:///{tmp_path / 'm.db'}"
    argv = ["tune", "--study", "m", "--storage", url, "--params", "mission.speed=0.1:0.2",
            "--fixed", "mission.max_steps=2", "--objective", "success", "--scenarios", "lab",
            "--starts", "exp1", "--policy", "gradient", "--trials", "1"]  # fmt: skip
    assert main(argv) == 0
    (trial,) = _study("m", url).trials
    assert trial.state == optuna.trial.TrialState.COMPLETE and trial.values == [0.0]
    (mission,) = trial.user_attrs["missions"]
    assert mission["reason"] == "max_steps" and mission["start"] == "exp1"


# ------------------------------------------------------------------------------------ processes
def _spawn(argv: list[str], cwd: Path) -> subprocess.Popen:
    env = dict(os.environ, PYTHONPATH=str(REPO), MUJOCO_GL="egl")
    return subprocess.Popen(
        [sys.executable, "-m", "quadgsl", *argv],
        cwd=cwd,
        env=env,
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
    )


def test_two_processes_share_one_sqlite_study(tmp_path: Path) -> None:
    url = f"sqlite:///{tmp_path / 'p.db'}"
    argv = [*TINY, "--study", "p", "--trials", "8", "--storage", url]
    procs = [_spawn([*argv, "--seed", str(i)], tmp_path) for i in range(2)]
    outs = [p.communicate(timeout=300) for p in procs]
    assert all(p.returncode == 0 for p in procs), outs
    trials = _study("p", url).get_trials(deepcopy=False)
    assert len(_finished(_study("p", url))) == 8
    assert len({t.number for t in trials}) == len(trials)
    extra = [t for t in trials if t.state not in (optuna.trial.TrialState.COMPLETE,
                                                  optuna.trial.TrialState.PRUNED)]  # fmt: skip
    assert all(t.state == optuna.trial.TrialState.FAIL for t in extra)  # surplus asks only
    ran = [int(o[0].split("(")[1].split(" run now")[0]) for o in outs]
    assert sum(ran) >= 8 and min(ran) >= 1, outs


def _count_finished(db: Path) -> int:
    """Finished trials in an Optuna SQLite file, read without creating its tables."""
    if not db.exists():
        return 0
    with contextlib.closing(sqlite3.connect(db, timeout=30)) as con:
        try:
            sql = "SELECT COUNT(*) FROM trials WHERE state IN ('COMPLETE', 'PRUNED')"
            return int(con.execute(sql).fetchone()[0])
        except sqlite3.OperationalError:  # no tables yet
            return 0


def test_killed_study_resumes(tmp_path: Path) -> None:
    db = tmp_path / "k.db"
    url = f"sqlite:///{db}"
    argv = [*TINY, "--study", "k", "--trials", "30", "--storage", url, "--heartbeat", "1"]
    proc = _spawn(argv, tmp_path)
    deadline = time.monotonic() + 120
    while time.monotonic() < deadline and proc.poll() is None and _count_finished(db) < 3:
        time.sleep(0.2)
    proc.send_signal(signal.SIGKILL)
    proc.wait(timeout=30)
    before = {t.number: (t.params, t.values) for t in _finished(_study("k", url))}
    assert 3 <= len(before) < 30
    resumed = _spawn(argv, tmp_path)
    _, err = resumed.communicate(timeout=300)
    assert resumed.returncode == 0, err
    study = _study("k", url)
    after = {t.number: (t.params, t.values) for t in _finished(study)}
    assert len(after) == 30
    assert all(after[n] == v for n, v in before.items())
    assert not study.get_trials(states=(optuna.trial.TrialState.RUNNING,))


# ------------------------------------------------------------------------------------ TOML
def test_config_toml_roundtrip(tmp_path: Path) -> None:
    values = {"gait.period": 0.4, "body.kp": 1.25, "body.repetitive_bins": 20}
    path = write_config_toml(values, tmp_path / "c.toml", header="a header")
    assert path.read_text().startswith("# a header\n\n[gait]\nperiod = 0.4\n\n[body]\nkp = 1.25\n")
    assert read_config_toml(path) == ["gait.period=0.4", "body.kp=1.25", "body.repetitive_bins=20"]
    assert config_toml_text({"mission.speed": 0.1}) == "[mission]\nspeed = 0.1\n"


@pytest.mark.parametrize(
    ("text", "needle"),
    [
        ("[gait]\nperiod = 0.1\n", "gait.period = 0.1 is out of range [0.15, 1.0]"),
        ("[gait]\nperiodd = 0.3\n", "unknown parameter 'gait.periodd'"),
        ("[gaitt]\nperiod = 0.3\n", "unknown section [gaitt]"),
        ("[gait]\nperiod = 'slow'\n", "must be a finite float"),
        ("[body]\nrepetitive_bins = 2.5\n", "must be a finite int"),
        ("period = 0.3\n", "must be a table"),
        ("[gait\n", "not valid TOML"),
        ("[gait]\nswing_height = 0.08\nbody_height = 0.12\n", "swing_height"),
    ],
)
def test_config_toml_errors(tmp_path: Path, text: str, needle: str) -> None:
    path = tmp_path / "bad.toml"
    path.write_text(text)
    with pytest.raises(QuadgslError) as err:
        read_config_toml(path)
    assert str(path) in str(err.value) and needle in str(err.value)


def test_export_of_a_mission_study_skips_mission_table(tmp_path: Path) -> None:
    spec = TuneSpec.from_args(
        ["mission.speed=0.1:0.2", "body.kp"], ["success"], fixed=["mission.max_steps=2"],
        scenarios=("lab",), starts=("exp1",), policy="gradient",
    )  # fmt: skip
    url = f"sqlite:///{tmp_path / 'x.db'}"
    T.run_tune(spec, "x", 1, storage=url, progress=False)
    path = export_toml(_study("x", url), tmp_path / "x.toml")
    text = path.read_text()
    assert "[mission]\nspeed = " in text and "max_steps = 2" in text and "[body]\nkp = " in text
    (kp,) = read_config_toml(path, skip_sections=("mission",))
    assert kp.startswith("body.kp=")
    with pytest.raises(QuadgslError, match="unknown section"):
        read_config_toml(path)


def test_enqueue_defaults_starts_from_the_shipped_point(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    ok = {"fell": 0, "tracking_error": 0.1}
    monkeypatch.setattr(tune_trial, "run_one", _fake_run_one({0: ok}))
    spec = TuneSpec.from_args(["body.kp=1.5:2", "gait.period"], ["tracking_error"], seeds="0")
    assert spec.default_point() == {"body.kp": 1.5, "gait.period": 0.5}  # kp clipped into range
    url = f"sqlite:///{tmp_path / 'd.db'}"
    T.run_tune(spec, "d", 2, storage=url, progress=False, enqueue_defaults=True)
    first, second = _study("d", url).trials
    assert first.params == {"body.kp": 1.5, "gait.period": 0.5}
    assert first.user_attrs["defaults"] is True and "defaults" not in second.user_attrs


def test_a_trial_killed_before_its_first_heartbeat_is_failed(tmp_path: Path) -> None:
    """Optuna's stale check skips a RUNNING trial that never beat; a study waiting for its last
    trials would wait for ever. fail_silent_trials fails such a trial, not one that beats."""
    from quadgsl.experiments.tune import fail_silent_trials

    storage = optuna.storages.RDBStorage(f"sqlite:///{tmp_path / 's.db'}", heartbeat_interval=1)
    study = optuna.create_study(storage=storage, study_name="s")
    silent, beating = study.ask(), study.ask()
    storage.record_heartbeat(beating._trial_id)
    time.sleep(0.05)
    assert fail_silent_trials(study, grace_s=10.0) == []  # both too young to judge
    assert fail_silent_trials(study, grace_s=0.0) == [silent.number]
    states = {t.number: t.state for t in study.get_trials()}
    assert states == {
        silent.number: optuna.trial.TrialState.FAIL,
        beating.number: optuna.trial.TrialState.RUNNING,
    }
