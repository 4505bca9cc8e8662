"""The bad inputs of :mod:`bad_inputs` (the issue's classes): one function per class, each
a list of :class:`Case` (CLI arguments with ``{tmp}`` for the case's folder, files made first,
paths that must stay absent and files that must keep their bytes)."""

from __future__ import annotations

import os
import shutil
import subprocess
import sys
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path

from bad_inputs_gaden import gaden_entries

REPO = Path(__file__).resolve().parents[1]
FIELD = REPO / "fields" / "test_00.npz"
SCENARIO = REPO / "scenarios" / "test_00.toml"
POLICY = REPO / "quadgsl" / "search" / "checkpoints" / "dqn_default.pt"


@dataclass
class Case:
    """One bad input: the CLI arguments (``{tmp}`` is the case's folder), files made first, the
    paths that must not appear and the files that must keep their bytes."""

    cls: str
    argv: list[str]
    setup: Callable[[Path], None] | None = None
    absent: list[str] = field(default_factory=list)
    keep: list[str] = field(default_factory=list)
    #: exit statuses that count as a clear refusal.
    codes: tuple[int, ...] = (2,)
    env: dict[str, str] = field(default_factory=dict)
    #: with ``--json``: the last stdout line must be strict JSON (no NaN/Infinity).
    strict_json: bool = False


# ------------------------------------------------------------------------------------ set-ups


def _file(name: str, data: bytes = b"x") -> Callable[[Path], None]:
    def make(tmp: Path) -> None:
        (tmp / name).parent.mkdir(parents=True, exist_ok=True)
        (tmp / name).write_bytes(data)

    return make


def _dir(name: str) -> Callable[[Path], None]:
    def make(tmp: Path) -> None:
        (tmp / name).mkdir(parents=True, exist_ok=True)

    return make


def _checkpoint(kind: str) -> Callable[[Path], None]:
    """A damaged policy checkpoint at ``{tmp}/bad.pt``."""

    def make(tmp: Path) -> None:
        import torch  # only the checkpoint cases need it

        path = tmp / "bad.pt"
        if kind == "empty":
            path.write_bytes(b"")
        elif kind == "truncated":
            path.write_bytes(POLICY.read_bytes()[:2000])
        elif kind == "text":
            path.write_text("not a checkpoint\n")
        else:
            ck = torch.load(POLICY, map_location="cpu", weights_only=True)
            if kind == "no_net_config":
                del ck["net_config"]
            elif kind == "nan":
                name = next(iter(ck["model"]))
                ck["model"][name] = torch.full_like(ck["model"][name], float("nan"))
            elif kind == "inf":
                name = next(iter(ck["model"]))
                ck["model"][name] = torch.full_like(ck["model"][name], float("inf"))
            elif kind == "bad_format":
                ck["format"] = "something-else"
            elif kind == "no_model":
                del ck["model"]
            elif kind == "list":
                ck = [1, 2, 3]  # type: ignore[assignment]
            torch.save(ck, path)

    return make


def _scenario_named(name: str) -> Callable[[Path], None]:
    def make(tmp: Path) -> None:
        text = SCENARIO.read_text()
        lines = [
            f'name = "{name}"' if ln.strip().startswith("name") and "=" in ln else ln
            for ln in text.splitlines()
        ]
        (tmp / "evil.toml").write_text("\n".join(lines) + "\n")
        shutil.copy(FIELD, tmp / "evil.npz")

    return make


def _pair(tmp: Path) -> None:
    """A scenario TOML with its field beside it."""
    shutil.copy(SCENARIO, tmp / "test_00.toml")
    shutil.copy(FIELD, tmp / "test_00.npz")


def _train_run(tmp: Path) -> None:
    """A finished small training run in ``{tmp}/run``."""
    subprocess.run(
        [sys.executable, "-m", "quadgsl", "train", *TRAIN_SMALL, "--out", str(tmp / "run")],
        check=True,
        capture_output=True,
        env=_env({}),
    )


def _campaign_done(tmp: Path) -> None:
    subprocess.run(
        [sys.executable, "-m", "quadgsl", "campaign", *CAMPAIGN_SMALL, "--out", str(tmp / "c")],
        check=True,
        capture_output=True,
        env=_env({}),
    )


TRAIN_SMALL = [
    "--scenarios", "synthetic:empty", "--steps", "256", "--envs", "4",
    "--learning-starts", "64", "--buffer", "256", "--eval-every", "0",
    "--checkpoint-every", "128", "--no-progress",
]  # fmt: skip
CAMPAIGN_SMALL = [
    "--scenarios", "test_00", "--policy", "random", "--mode", "grid", "--starts", "random:3",
    "--executor", "serial", "--no-progress",
]  # fmt: skip
EVAL = ["eval", "--policy", "random", "--scenarios", "test_00", "--trials", "2"]
RUN = ["run", "--scenario", "test_00", "--policy", "random", "--max-steps", "2"]
RUN_START = ["--start", "1,1"]
CAMP = ["campaign", "--mode", "grid", "--policy", "random", "--executor", "serial"]
CAMP += ["--out", "{tmp}/c"]


def _output_under_file() -> list[Case]:
    """Output path under a regular file (an unwritable place), before any work."""
    c: list[Case] = []
    blk = _file("blocker")
    under = "{tmp}/blocker/x"
    for argv in (
        ["walk", "--seconds", "0.1", "--log", under + ".npz"],
        ["walk", "--seconds", "0.1", "--video", under + ".mp4"],
        ["posture", "--seconds", "0.1", "--out", under],
        [*RUN, *RUN_START, "--out", under],
        [*RUN, *RUN_START, "--video", under + ".mp4"],
        ["demo", "--no-video", "--out", under],
        ["fields", "build", "test_00", "--uniform-wind", "--out", under + ".npz"],
        ["fields", "show", "test_00", "--out", under + ".png"],
        ["fields", "generate", "--seed", "0", "--n", "1", "--out", under],
        ["import", "gaden", "{tmp}", "--simulation", "s", "--out", under],
        ["train", *TRAIN_SMALL, "--out", under],
        [*EVAL, "--out", under],
        ["export", "onnx", "--out", under + ".onnx"],
        ["sweep", "--seconds", "0.1", "--seeds", "0", "--out", under],
        ["campaign", *CAMPAIGN_SMALL, "--out", under],
    ):
        c.append(Case("output under a regular file", argv, blk))
    return c


def _output_kind() -> list[Case]:
    """Wrong kind of output path."""
    c: list[Case] = []
    for argv, setup in (
        ([*EVAL, "--out", "{tmp}/f"], _file("f")),
        (["train", *TRAIN_SMALL, "--out", "{tmp}/f"], _file("f")),
        (["fields", "build", "test_00", "--uniform-wind", "--out", "{tmp}/d.npz"], _dir("d.npz")),
        (["walk", "--seconds", "0.1", "--log", "{tmp}/d"], _dir("d")),
        (["export", "onnx", "--out", "{tmp}/d.onnx"], _dir("d.onnx")),
        (["campaign", *CAMPAIGN_SMALL, "--out", "{tmp}/f"], _file("f")),
        (["sweep", "--seconds", "0.1", "--seeds", "0", "--out", "{tmp}/f"], _file("f")),
        (["posture", "--seconds", "0.1", "--out", "{tmp}/f"], _file("f")),
    ):
        c.append(Case("output of the wrong kind", argv, setup, keep=["{tmp}/f"]))
    return c


def _video() -> list[Case]:
    """Video suffix."""
    c: list[Case] = []
    for argv in (
        ["walk", "--seconds", "0.1", "--video", "{tmp}/v.avi"],
        [*RUN, *RUN_START, "--video", "{tmp}/v.avi"],
        ["walk", "--seconds", "0.1", "--video", "{tmp}/v"],
    ):
        c.append(Case("video not .mp4", argv, absent=["{tmp}/v.avi", "{tmp}/v"]))
    return c


def _full_disk(full_disk: Path | None) -> list[Case]:
    """Full disk (a 64 KiB tmpfs)."""
    c: list[Case] = []
    if full_disk is not None:
        d = str(full_disk)
        for argv in (
            ["fields", "build", "test_00", "--uniform-wind", "--out", d + "/f.npz"],
            [*EVAL, "--out", d + "/e"],
            ["walk", "--seconds", "0.1", "--log", d + "/w.npz"],
            ["train", *TRAIN_SMALL, "--out", d + "/t"],
            ["campaign", *CAMPAIGN_SMALL, "--out", d + "/c"],
            ["export", "onnx", "--out", d + "/p.onnx"],
        ):
            c.append(Case("full disk", argv, absent=[d + "/f.npz", d + "/p.onnx"]))
    return c


def _seeds() -> list[Case]:
    """Negative and huge seeds."""
    c: list[Case] = []
    for argv in (
        [*EVAL, "--seed", "-1"],
        ["train", *TRAIN_SMALL, "--seed", "-1", "--out", "{tmp}/t"],
        [*RUN, *RUN_START, "--seed", "-1"],
        ["train", *TRAIN_SMALL, "--seed", str(2**70), "--out", "{tmp}/t"],
        [*EVAL, "--seed", str(2**64)],
        ["walk", "--seconds", "0.1", "--seed", str(2**70)],
        ["campaign", *CAMPAIGN_SMALL, "--seeds", "-3", "--out", "{tmp}/c"],
        ["campaign", *CAMPAIGN_SMALL, "--seeds", f"0-{2**70}", "--out", "{tmp}/c"],
    ):
        c.append(Case("bad seed", argv, absent=["{tmp}/t", "{tmp}/c"]))
    return c


def _numeric() -> list[Case]:
    """Numeric options out of range."""
    c: list[Case] = []
    for argv in (
        ["train", *TRAIN_SMALL, "--envs", "0", "--out", "{tmp}/t"],
        ["train", *TRAIN_SMALL, "--buffer", "0", "--out", "{tmp}/t"],
        ["train", *TRAIN_SMALL, "--stop-after", "-1", "--out", "{tmp}/t"],
        ["train", *TRAIN_SMALL, "--eval-trials", "0", "--out", "{tmp}/t"],
        ["train", *TRAIN_SMALL, "--eval-every", "-5", "--out", "{tmp}/t"],
        ["train", *TRAIN_SMALL, "--checkpoint-every", "0", "--out", "{tmp}/t"],
        ["train", *TRAIN_SMALL, "--learning-starts", "-1", "--out", "{tmp}/t"],
        ["train", *TRAIN_SMALL, "--dilate", "nan", "--out", "{tmp}/t"],
        [*EVAL, "--dilate", "-1"],
        [*EVAL, "--dilate", "nan"],
        [*EVAL, "--dilate", "inf"],
        [*EVAL, "--trials", "0"],
        [*EVAL, "--trials", "1e9"],
        ["fields", "sample", "test_00", "--at", "1,1,0.1", "--time", "nan"],
        ["fields", "show", "test_00", "--time", "inf", "--out", "{tmp}/s.png"],
        ["import", "gaden", "{tmp}", "--simulation", "s", "--out", "{tmp}/g", "--wind-speed", "-1"],
        ["walk", "--seconds", "nan"],
        ["walk", "--command", "nan,0,0"],
    ):
        c.append(Case("numeric option out of range", argv, absent=["{tmp}/t", "{tmp}/s.png"]))
    return c


def _resources() -> list[Case]:
    """Resource limits."""
    c: list[Case] = []
    for argv in (
        [*EVAL, "--trials", "1000000000"],
        ["sweep", "--set", "gait.period=0.25:0.4:1000000", "--seeds", "0", "--out", "{tmp}/s"],
        ["train", *TRAIN_SMALL, "--buffer", str(10**12), "--out", "{tmp}/t"],
        ["train", *TRAIN_SMALL, "--envs", str(10**7), "--out", "{tmp}/t"],
        ["campaign", *CAMPAIGN_SMALL, "--seeds", "0-10000000", "--out", "{tmp}/c"],
    ):
        c.append(Case("resource limit", argv, absent=["{tmp}/s", "{tmp}/t", "{tmp}/c"]))
    return c


def _checkpoints() -> list[Case]:
    """Damaged checkpoints."""
    c: list[Case] = []
    for kind in (
        "empty",
        "truncated",
        "text",
        "no_net_config",
        "nan",
        "inf",
        "bad_format",
        "no_model",
        "list",
    ):
        c.append(
            Case(
                "damaged checkpoint",
                ["eval", "--policy", "dqn:{tmp}/bad.pt", "--scenarios", "test_00", "--trials", "2"],
                _checkpoint(kind),
            )
        )
    for kind in ("empty", "truncated", "nan"):
        c.append(
            Case(
                "damaged checkpoint",
                ["export", "onnx", "{tmp}/bad.pt", "--out", "{tmp}/p.onnx"],
                _checkpoint(kind),
                absent=["{tmp}/p.onnx"],
            )
        )
    c.append(
        Case(
            "damaged checkpoint",
            [*RUN, *RUN_START, "--policy", "dqn:{tmp}/bad.pt"],
            _checkpoint("truncated"),
        )
    )
    return c


def _overwrite() -> list[Case]:
    """No silent overwrite; resume refuses changed arguments and corrupt checkpoints."""
    c: list[Case] = []
    run_files = ["{tmp}/run/checkpoint.pt", "{tmp}/run/policy.pt", "{tmp}/run/config.json"]
    for extra in (
        [],
        ["--resume", "--steps", "512"],
        ["--resume", "--seed", "3"],
        ["--resume", "--scenarios", "synthetic:boxes"],
    ):
        argv = ["train", *TRAIN_SMALL, "--out", "{tmp}/run", *extra]
        if "--scenarios" in extra:
            argv = [a for i, a in enumerate(argv) if a != "synthetic:empty" or i < 2]
            argv[argv.index("--scenarios") + 1] = "synthetic:empty"
        c.append(Case("finished run kept", argv, _train_run, keep=run_files))
    for kind in ("empty", "truncated"):

        def damaged(tmp: Path, kind: str = kind) -> None:
            _train_run(tmp)
            _checkpoint(kind)(tmp)
            shutil.copy(tmp / "bad.pt", tmp / "run" / "checkpoint.pt")

        c.append(
            Case(
                "finished run kept",
                ["train", *TRAIN_SMALL, "--out", "{tmp}/run", "--resume"],
                damaged,
                keep=run_files,
            )
        )
    c.append(
        Case(
            "finished run kept",
            ["campaign", *CAMPAIGN_SMALL, "--out", "{tmp}/c"],
            _campaign_done,
            keep=["{tmp}/c/results.csv"],
            env={"QUADGSL_TEST_INTERRUPT_AFTER": "1"},
            codes=(2, 130),
        )
    )
    return c


def _names() -> list[Case]:
    """Paths and names."""
    c: list[Case] = []
    c.append(
        Case(
            "scenario name with a path",
            [*EVAL[:3], "--scenarios", "{tmp}/evil.toml", "--trials", "2", "--out", "{tmp}/o"],
            _scenario_named("../../../x"),
            absent=["{tmp}/../../x", "{tmp}/x"],
            codes=(0, 2),
        )
    )
    return c


def _kinds() -> list[Case]:
    """Scenario / field kind by content and suffix."""
    return [
        Case("scenario or field of the wrong kind", argv, setup, absent=["{tmp}/c"])
        for argv, setup in (
            ([*RUN, "--scenario", str(FIELD), "--start", "zzz"], None),
            ([*CAMP, "--scenarios", str(FIELD), "--starts", "zzz"], None),
            ([*RUN, "--scenario", "{tmp}/a.toml", *RUN_START], _file("a.toml", b"this = [x")),
            ([*RUN, "--scenario", "{tmp}/a.npz", *RUN_START], _file("a.npz", b"name='x'\n")),
            (["fields", "info", str(SCENARIO)], None),
            ([*EVAL, "--scenarios", "{tmp}/x.txt"], _file("x.txt")),
        )
    ]


def _gaden() -> list[Case]:
    """GADEN folders and CFD wind series with a bad value (:mod:`bad_inputs_gaden`)."""
    return [
        Case("GADEN or CFD input out of range", argv, setup, absent=absent)
        for argv, setup, absent in gaden_entries()
    ]


def _valid() -> list[Case]:
    """Inputs that must work (they used to fail or give a wrong result)."""
    pair = [*RUN, "--scenario", "{tmp}/test_00.toml", "--start", "s0"]
    return [
        Case("valid input that used to fail", pair, _pair, codes=(0,)),
        Case("scenario or field of the wrong kind", [*RUN, "--scenario", str(SCENARIO)]),
    ] + [
        Case("valid input that used to fail", argv, codes=(0,), strict_json=True)
        for argv in (
            [*CAMP, "--scenarios", str(FIELD), "--starts", "all"],
            [*EVAL, "--seed", "7", "--json"],
            [*EVAL, "--seed", str(2**63 - 1), "--json"],
        )
    ]


def _stdout() -> list[Case]:
    """Closed stdout: handled by the boundary, exit 0 and nothing on stderr."""
    return [Case("closed stdout", ["fields", "info", "test_00"], codes=(0,), env={"_PIPE": "1"})]


def _physics() -> list[Case]:
    """A physics fault: an impossible start velocity (the ``QUADGSL_TEST_INITIAL_VELOCITY`` hook of
    :mod:`quadgsl.sim.faults`): MuJoCo's own reset (1e12 m/s) or a trunk faster than any robot
    (1e3, 1e6 m/s; no MuJoCo warning) is one error, and no video, log or run folder is written."""
    out = ["--video", "{tmp}/v.mp4"]
    absent = ["{tmp}/v.mp4", "{tmp}/log.npz", "{tmp}/run"]
    c: list[Case] = []
    for v in ("0,0,1e12", "1e6,0,0", "0,0,1e3"):
        env = {"QUADGSL_TEST_INITIAL_VELOCITY": v}
        walk = ["walk", "--seconds", "2", "--no-progress", *out, "--log", "{tmp}/log.npz"]
        run = [*RUN, *RUN_START, "--no-progress", *out, "--out", "{tmp}/run"]
        for argv in (walk, run):
            c.append(Case("impossible initial velocity", argv, absent=absent, env=env))
    return c


def cases(full_disk: Path | None) -> list[Case]:
    """The inputs of every class (``{tmp}`` is replaced by the case's folder; ``full_disk``: a
    full device to write to, or None to skip that class)."""
    return [
        *_output_under_file(),
        *_output_kind(),
        *_video(),
        *_full_disk(full_disk),
        *_seeds(),
        *_numeric(),
        *_resources(),
        *_checkpoints(),
        *_overwrite(),
        *_names(),
        *_kinds(),
        *_gaden(),
        *_valid(),
        *_stdout(),
        *_physics(),
    ]


def _env(extra: dict[str, str]) -> dict[str, str]:
    """The subprocess environment: this checkout first on the path, headless rendering."""
    env = dict(os.environ, PYTHONPATH=str(REPO), MUJOCO_GL="egl")
    env.update({k: v for k, v in extra.items() if not k.startswith("_")})
    return env
