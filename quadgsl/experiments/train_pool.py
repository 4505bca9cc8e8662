"""A training pool drawn on demand from the scenario families: generated scenarios (not
committed), their fields built once into the cache in parallel processes, then gridded.

``PoolSpec(families, size, seed)`` splits ``size`` scenarios over the families as evenly as the
count allows (the first families take the remainder); family ``j`` of the list draws from seed
``seed + j``, which must be none of the families' test or validation seeds
(:data:`quadgsl.scenario.family_registry.FAMILIES`), so a pool never holds a test or validation
map. ``duration_s`` shortens the simulated time of the pool's scenarios (a cheaper field build,
mainly for the ``large`` family whose 300 s filament runs cost up to ~26 min each); the test and
validation maps keep their family's duration. The scenario files are written to
``OUT/pool/NAME.toml`` (the run folder records what it trained on); the fields are content-keyed
in the cache (:func:`quadgsl.search.maps.load_maps`), so a second run with the same pool builds
nothing.
"""

from __future__ import annotations

import dataclasses
import multiprocessing
import time
from concurrent.futures import ProcessPoolExecutor, as_completed
from dataclasses import dataclass
from pathlib import Path

from tqdm import tqdm

from quadgsl import QuadgslError
from quadgsl.experiments.executor import _limit_threads, _single_thread_env
from quadgsl.scenario import save_scenario
from quadgsl.scenario.family_registry import FAMILIES, get_family
from quadgsl.search.maps import GridMaps, load_maps

#: the largest pool (scenarios) a run may draw: 1000 fields of a few MB each fit the cache.
MAX_POOL = 1000
#: the shortest simulated time (s) of a pool scenario: past the fields' 60 s transient.
MIN_DURATION_S = 90.0


def reserved_seeds() -> dict[int, str]:
    """Every family's test and validation seeds → what they are reserved for."""
    out: dict[int, str] = {}
    for name, fam in FAMILIES.items():
        out[fam.test_seed] = f"the {name} test maps"
        for s in fam.validation_seeds:
            out[s] = f"the {name} validation maps"
    return out


@dataclass(frozen=True)
class PoolSpec:
    """Which scenarios a training pool draws (module docstring)."""

    #: family names (``quadgsl.scenario.family_registry.FAMILIES``).
    families: tuple[str, ...]
    #: scenarios in the pool, 1 to MAX_POOL.
    size: int
    #: seed of the first family (family j: ``seed + j``), never a test or validation seed.
    seed: int
    #: simulated time (s) of every pool scenario (None: the family's own), ≥ MIN_DURATION_S.
    duration_s: float | None = None

    def __post_init__(self) -> None:
        if not self.families:
            raise QuadgslError("--families: give at least one scenario family")
        for name in self.families:
            get_family(name)
        if len(set(self.families)) != len(self.families):
            raise QuadgslError(f"--families: a family is named twice in {','.join(self.families)}")
        if not 1 <= self.size <= MAX_POOL:
            raise QuadgslError(f"--pool must be in [1, {MAX_POOL}] scenarios, got {self.size}")
        if self.size < len(self.families):
            raise QuadgslError(
                f"--pool {self.size} is smaller than the {len(self.families)} families asked"
            )
        reserved = reserved_seeds()
        for j in range(len(self.families)):
            if self.seed + j in reserved:
                raise QuadgslError(
                    f"--pool-seed {self.seed}: family {self.families[j]} would draw seed "
                    f"{self.seed + j}, reserved for {reserved[self.seed + j]}"
                )
        if self.duration_s is not None and self.duration_s < MIN_DURATION_S:
            raise QuadgslError(
                f"--pool-duration must be ≥ {MIN_DURATION_S} s, got {self.duration_s}"
            )

    def counts(self) -> list[int]:
        """Scenarios per family, in the order of :attr:`families`."""
        q, r = divmod(self.size, len(self.families))
        return [q + (1 if j < r else 0) for j in range(len(self.families))]


def write_pool(spec: PoolSpec, folder: str | Path) -> list[Path]:
    """Generate the pool's scenarios and write them to ``folder`` (``{prefix}_pool_NN.toml``);
    returns the files in family order."""
    folder = Path(folder)
    folder.mkdir(parents=True, exist_ok=True)
    paths = []
    for j, (name, n) in enumerate(zip(spec.families, spec.counts())):
        fam = get_family(name)
        for sc in fam.generate(spec.seed + j, n, f"{fam.prefix}_pool"):
            if spec.duration_s is not None:
                sc = dataclasses.replace(sc, duration_s=float(spec.duration_s))
            paths.append(save_scenario(sc, folder / f"{sc.name}.toml"))
    return paths


def _build_one(path: str, dilate: float, z: float | None) -> tuple[str, float]:
    """Build (or find cached) one scenario's field and grid maps; ``(path, seconds)``."""
    t0 = time.perf_counter()
    load_maps(path, dilate_radius=dilate, z=z)
    return path, time.perf_counter() - t0


def pool_executor(workers: int) -> ProcessPoolExecutor:
    """The field builders' process pool: fresh (spawned) interpreters, no torch state forked, one
    thread per numeric library in each (two builders on two cores would otherwise run four busy
    threads: each build's BLAS helper thread spins against the other's main thread). Submit the
    first tasks inside ``executor._single_thread_env()`` so the workers start with it."""
    ctx = multiprocessing.get_context("spawn")
    return ProcessPoolExecutor(workers, mp_context=ctx, initializer=_limit_threads)


def build_pool(
    paths: list[Path],
    dilate: float = 0.0,
    z: float | None = None,
    workers: int = 2,
    progress: bool = True,
) -> tuple[list[GridMaps], dict[str, float]]:
    """The grid maps of ``paths`` (sampled at height ``z``), their fields built into the cache by
    ``workers`` processes first (a progress bar per finished field); returns the maps in the
    order of ``paths`` and the seconds each build (or cache hit) took."""
    seconds: dict[str, float] = {}
    todo = [str(p) for p in paths]
    if workers > 1 and len(todo) > 1:
        with pool_executor(min(workers, len(todo))) as ex:
            with _single_thread_env():  # the workers start with one thread per library
                futs = [ex.submit(_build_one, p, dilate, z) for p in todo]
            bar = tqdm(total=len(futs), desc="pool fields", unit="map", disable=not progress)
            for fut in as_completed(futs):
                path, s = fut.result()
                seconds[Path(path).stem] = round(s, 1)
                bar.update(1)
            bar.close()
    maps = []
    for p in tqdm(todo, desc="pool maps", unit="map", disable=not progress or workers > 1):
        t0 = time.perf_counter()
        maps.append(load_maps(p, dilate_radius=dilate, z=z))
        seconds.setdefault(Path(p).stem, round(time.perf_counter() - t0, 1))
    return maps, seconds
