"""``quadgsl bench search``: suites, the paired plan, derived budgets, statistics and the CLI."""

from __future__ import annotations

import csv
import dataclasses
import json
from pathlib import Path

import numpy as np
import pytest

from quadgsl import QuadgslError
from quadgsl.cli import main
from quadgsl.experiments.bench_search import (
    BUILTIN_SUITES,
    MAX_BUDGET,
    BenchSuite,
    as_bench_suite,
    plan_bench,
    resolve_suite,
    run_bench,
)
from quadgsl.experiments.bench_search_stats import (
    bootstrap,
    paired,
    success_within,
    summarize_bench,
)
from quadgsl.search.env import EnvConfig
from quadgsl.search.evaluate import plan_trials, run_trials
from quadgsl.search.maps import load_maps
from quadgsl.search.policies import make_batch_policy

SYNTH = ("synthetic:empty", "synthetic:boxes")


def test_builtin_and_file_suites(tmp_path: Path) -> None:
    classic = resolve_suite("classic")  # the committed suites/classic.toml comes first
    assert classic.scenarios == ("test_00", "test_01", "test_02", "test_03")
    assert (classic.starts_of("test_00"), classic.seeds, classic.trials) == (
        "random",
        (0, 1, 2, 3, 4),
        45,
    )
    lab = resolve_suite("lab")
    assert lab.starts_of("lab") == ("exp1", "exp2", "exp3", "exp4") and lab.trials == 4
    assert set(BUILTIN_SUITES) == {"classic", "lab"}  # the runner's own, when no file exists
    assert resolve_suite(None, ["a", "b"]).scenarios == ("a", "b")
    f = tmp_path / "mine.toml"
    f.write_text(
        'scenarios = ["synthetic:empty", "lab"]\nseeds = [3, 4]\ntrials = 7\n'
        '[starts]\nlab = ["s0", "s1"]\n"synthetic:empty" = "random:5"\n'
    )
    s = resolve_suite(str(f))
    assert (s.name, s.seeds, s.trials) == ("mine", (3, 4), 7)
    assert s.starts_of("lab") == ("s0", "s1") and s.starts_of("synthetic:empty") == "random:5"
    for text, match in (
        ('scenarios = ["a"]\nfoo = 1\n', "unknown keys"),
        ("scenarios = []\n", "scenarios"),
        ('scenarios = ["a"]\ntrials = 0\n', "trials"),
        ('scenarios = ["a"]\nstarts = "sometimes"\n', "starts"),
        ('scenarios = ["a"]\n[starts]\nb = "random"\n', "not in the suite"),
    ):
        f.write_text(text)
        with pytest.raises(QuadgslError, match=match):
            resolve_suite(str(f))
    with pytest.raises(QuadgslError, match="unknown suite"):
        resolve_suite("nosuch")
    with pytest.raises(QuadgslError, match="does not exist"):
        resolve_suite(str(tmp_path / "missing.toml"))


def test_a_suite_like_object_is_accepted() -> None:
    @dataclasses.dataclass
    class Other:
        scenarios: list[str]
        starts: str
        seeds: list[int]
        trials: int

    s = as_bench_suite(Other(["x", "y"], "random:3", [1], 2), "other")
    assert s == BenchSuite("other", ("x", "y"), {"x": "random:3", "y": "random:3"}, (1,), 2)


def test_random_starts_plan_the_trials_of_quadgsl_eval() -> None:
    maps = [load_maps(s) for s in SYNTH]
    suite = BenchSuite("s", SYNTH, seeds=(4, 5), trials=6)
    plan = plan_bench(suite, maps)
    assert [p.trial for p in plan] == plan_trials(maps, 6, 4) + plan_trials(maps, 6, 5)
    assert [p.seed for p in plan] == [4] * 12 + [5] * 12
    fixed = plan_bench(BenchSuite("s", SYNTH[:1], {SYNTH[0]: "random:2"}, trials=5), maps[:1])
    assert len({p.trial.start for p in fixed}) <= 2
    assert [p.start_label for p in fixed] == ["random0", "random1"] * 2 + ["random0"]


def test_named_starts(tiny_scenario: Path, tiny_field: Path) -> None:
    spec = str(tiny_scenario)
    suite = BenchSuite("tiny", (spec,), {spec: "named"}, trials=3)
    run = run_bench(suite, ["coverage"], load=lambda _s, **_kw: load_maps(str(tiny_field)))
    assert [p.start_label for p in run.plan] == ["a", "a", "a"]
    assert run.plan[0].trial.start == (4, 2)  # (1.25, 2.25) m on the 0.5 m grid
    bad = BenchSuite("tiny", (spec,), {spec: ("nosuch",)}, trials=1)
    with pytest.raises(QuadgslError, match="no start named"):
        run_bench(bad, ["coverage"], load=lambda _s, **_kw: load_maps(str(tiny_field)))


@pytest.mark.slow  # three runs of two policies
def test_lower_budgets_follow_from_the_decision_count() -> None:
    maps = [load_maps(SYNTH[1])]
    run = run_bench(BenchSuite("s", SYNTH[1:], trials=10), ["coverage", "gradient"])
    plan = [p.trial for p in run.plan]
    for spec in ("coverage", "gradient"):
        for budget in (50, 150):
            short = run_trials(make_batch_policy(spec), maps, plan, EnvConfig(max_steps=budget))
            expect = np.array([t.success for t in short])
            np.testing.assert_array_equal(success_within(run.trials[spec], budget), expect)
    assert all(t.steps <= MAX_BUDGET for t in run.trials["coverage"])


def test_statistics_are_paired_and_reproducible() -> None:
    run = run_bench(BenchSuite("s", SYNTH, trials=8), ["coverage", "random"])
    a, b = run.trials["coverage"], run.trials["random"]
    p = paired(a, b, resamples=200)
    for budget, q in p.items():
        n_a = int(success_within(a, int(budget)).sum())
        assert q["both"] + q["only_a"] == n_a
        assert q["both"] + q["only_a"] + q["only_b"] + q["neither"] == len(a)
        assert q["diff_ci"][0] <= q["diff"] <= q["diff_ci"][1]
    s1 = summarize_bench(run, resamples=200, seed=1)
    assert s1 == summarize_bench(run, resamples=200, seed=1)
    cov = s1["policies"]["coverage"]
    rates = [cov["success"][str(b)]["rate"] for b in s1["budgets"]]
    assert rates == sorted(rates)
    strata = cov["strata"]
    assert strata["near"]["trials"] + strata["mid"]["trials"] + strata["far"]["trials"] == 16
    assert strata["upwind"]["trials"] + strata["downwind"]["trials"] == 16
    assert [x["a"] + "/" + x["b"] for x in s1["pairs"]] == ["coverage/random"]
    lo, hi = bootstrap(np.array([0.0, 1.0, 1.0, 0.0]), lambda r: r.mean(axis=-1), 500, 0)
    assert 0.0 <= lo <= 0.5 <= hi <= 1.0


def test_cli_writes_the_report(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    out = tmp_path / "bench"
    argv = ["bench", "search", "--scenarios", *SYNTH, "--policy", "coverage", "random"]
    rc = main([*argv, "--trials", "4", "--resamples", "100", "--out", str(out), "--json"])
    assert rc == 0
    summary = json.loads(capsys.readouterr().out.strip().splitlines()[-1])
    assert summary["trials"] == 8 and set(summary["policies"]) == {"coverage", "random"}
    assert summary["bootstrap"]["resamples"] == 100
    for name in ("results.json", "results.md", "trials.csv", "success_vs_budget.png"):
        assert (out / name).is_file()
    rows = list(csv.DictReader((out / "trials.csv").open()))
    assert len(rows) == 16 and {r["stratum"] for r in rows} <= {"near", "mid", "far"}
    assert "| coverage |" in (out / "results.md").read_text()


@pytest.mark.parametrize(
    ("extra", "message"),
    [
        (["--suite", "nosuch"], "unknown suite"),
        (["--scenarios", "nosuch_scenario"], "nosuch_scenario"),
        (["--scenarios", "synthetic:empty", "--policy", "levy"], "unknown policy"),
        (["--scenarios", "synthetic:empty", "--policy", "dqn-blind:/no/such.pt"], "does not exist"),
        (["--scenarios", "synthetic:empty", "--sensing", "noisy"], "sensing"),
    ],
)
def test_bad_input_fails_before_any_work(
    tmp_path: Path, capsys: pytest.CaptureFixture[str], extra: list[str], message: str
) -> None:
    out = tmp_path / "bench"
    assert main(["bench", "search", *extra, "--out", str(out)]) == 2
    assert message in capsys.readouterr().err
    assert not out.exists()


def test_cli_suite_names_match_the_committed_and_builtin_suites() -> None:
    from quadgsl.cli.bench import SUITE_NAMES
    from quadgsl.experiments.bench_search import BUILTIN_SUITES, SUITES

    known = {p.stem for p in SUITES.glob("*.toml")} | set(BUILTIN_SUITES)
    assert set(SUITE_NAMES) == known and len(SUITE_NAMES) == len(known)
