"""The on-disk format of a plume field: a ``.npz`` of named arrays plus a JSON ``meta`` document.

File: ``.npz`` (zip, deflate), read with ``allow_pickle=False``. ``meta`` is a UTF-8 JSON
document stored as a ``uint8`` array: the format name and version, the scenario TOML text and its
:meth:`~quadgsl.scenario.Scenario.content_hash` (``scenario_hash``), units, grids, seed, build
parameters and a SHA-256 checksum over every other array. The arrays are described in
:mod:`quadgsl.plume.field`.

Reading checks the zip, the checksum and then the schema of :mod:`quadgsl.plume.fieldschema`
(shapes, dtypes, finite values, ranges, meta keys); any failure raises
:class:`quadgsl.QuadgslError` naming the file. Version 3 (:data:`FORMAT_VERSION`) stores the wind
and the concentration on levels in z with their coordinate vectors; files of versions 1 and 2 (a
2-D wind) are refused with one error naming the file, its version and the rebuild command.

Writing validates the file's content first, then writes a temporary file next to the target
named ``.NAME.tmp-PID`` and renames it into place. A process killed meanwhile leaves that file
behind; the next write to the same target removes every such file whose process is gone
(:func:`remove_stale_temps`).
"""

from __future__ import annotations

import contextlib
import hashlib
import json
import os
import time
import zipfile
from collections.abc import Mapping
from pathlib import Path
from typing import Any

import numpy as np
import numpy.typing as npt

from quadgsl import FIELDS, QuadgslError
from quadgsl.plume.fieldschema import validate_field
from quadgsl.scenario import Scenario, parse_scenario, resolve_named_file

#: A field's arrays by name.
Arrays = Mapping[str, npt.NDArray[Any]]

FORMAT = "quadgsl-field"
FORMAT_VERSION = 3
#: Versions this quadgsl reads.
READABLE_VERSIONS = (3,)
#: Test hook: when set to a path, :func:`save_field` creates that file once the temporary file is
#: written and then sleeps, so a test can kill the process at a known point.
PAUSE_ENV = "QUADGSL_TEST_PAUSE_FIELD_WRITE"
_TMP_MARK = ".tmp-"
ARRAY_NAMES = (
    "conc", "conc_times", "conc_x", "conc_y", "conc_z",
    "wind_u", "wind_v", "wind_w", "wind_times", "wind_x", "wind_y", "wind_z",
    "fil", "fil_offsets", "fil_times",
)  # fmt: skip


def checksum(arrays: Arrays) -> str:
    """SHA-256 (hex) over the arrays' names, dtypes, shapes and bytes, in name order."""
    h = hashlib.sha256()
    for name in sorted(arrays):
        a = np.ascontiguousarray(arrays[name])
        h.update(name.encode())
        h.update(str(a.dtype).encode())
        h.update(repr(a.shape).encode())
        h.update(a.tobytes())
    return h.hexdigest()


def resolve_field_path(name_or_path: str | Path) -> Path:
    """A path to an existing file, or ``fields/NAME.npz`` for a shipped scenario name."""
    return resolve_named_file(name_or_path, FIELDS, ".npz", "field")


def field_scenario_hash(meta: Mapping[str, Any]) -> str:
    """The content hash of the scenario a field was built from: ``meta["scenario_hash"]``, or
    (without it) the hash of its embedded scenario TOML."""
    h = meta.get("scenario_hash")
    if isinstance(h, str):
        return h
    return parse_scenario(str(meta.get("scenario_toml", "")), "<field scenario>").content_hash()


def check_scenario_match(scenario: Scenario, meta: Mapping[str, Any], field_where: str) -> None:
    """Refuse a field (``meta`` of the file ``field_where``) that was not built from ``scenario``
    (their content hashes differ): a QuadgslError naming both."""
    have = field_scenario_hash(meta)
    want = scenario.content_hash()
    if have != want:
        raise QuadgslError(
            f"field {field_where} was built from scenario {meta.get('scenario_name')!r} "
            f"(hash {have[:12]}), not from scenario {scenario.name!r} "
            f"({scenario.path or 'in memory'}, hash {want[:12]}); rebuild it with "
            f"`quadgsl fields build {scenario.name}`"
        )


def _pid_alive(pid: int) -> bool:
    """True when process ``pid`` exists (ours included)."""
    if pid == os.getpid():
        return True
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except (PermissionError, OverflowError):
        return True
    return True


def remove_stale_temps(target: Path) -> list[Path]:
    """Remove the temporary files ``.NAME.tmp-PID`` of ``target`` left by processes that are gone;
    returns the removed paths."""
    prefix = f".{target.name}{_TMP_MARK}"
    removed = []
    with contextlib.suppress(OSError):
        for p in target.parent.iterdir():
            pid = p.name[len(prefix) :]
            if p.name.startswith(prefix) and pid.isdigit() and not _pid_alive(int(pid)):
                with contextlib.suppress(OSError):
                    p.unlink()
                    removed.append(p)
    return removed


def _pause_for_tests() -> None:
    """The :data:`PAUSE_ENV` hook (a no-op unless the variable is set)."""
    marker = os.environ.get(PAUSE_ENV)
    if marker:
        Path(marker).write_text(str(os.getpid()))
        time.sleep(600.0)


def save_field(path: str | Path, arrays: Arrays, meta: Mapping[str, Any]) -> Path:
    """Write a field file atomically (``meta`` gets the format, version and checksum).

    The content is validated first (a file that would not load is never written); stale temporary
    files of ``path`` are removed (see the module docstring)."""
    path = Path(path)
    full = dict(meta, format=FORMAT, version=FORMAT_VERSION, sha256=checksum(arrays))
    validate_field(str(path), arrays, full, ARRAY_NAMES, (FORMAT_VERSION,))
    blob = np.frombuffer(json.dumps(full, sort_keys=True).encode("utf-8"), dtype=np.uint8)
    named: dict[str, Any] = dict(arrays)
    path.parent.mkdir(parents=True, exist_ok=True)
    remove_stale_temps(path)
    tmp = path.parent / f".{path.name}{_TMP_MARK}{os.getpid()}"
    try:
        with open(tmp, "wb") as fh:
            np.savez_compressed(fh, meta=blob, **named)
            fh.flush()
            os.fsync(fh.fileno())
            _pause_for_tests()
        os.chmod(tmp, 0o666 & ~_umask())
        os.replace(tmp, path)
    except BaseException:
        with contextlib.suppress(FileNotFoundError):
            os.unlink(tmp)
        raise
    return path


def _umask() -> int:
    """The process umask (a new file gets ``0o666 & ~umask``, as ``open`` gives)."""
    mask = os.umask(0)
    os.umask(mask)
    return mask


def _read_npz(path: Path) -> tuple[dict[str, npt.NDArray[Any]], bytes]:
    """The arrays and the raw ``meta`` bytes of a field file; a damaged file is a QuadgslError."""
    try:
        with np.load(path, allow_pickle=False) as z:
            names = set(z.files)
            if "meta" not in names:
                raise QuadgslError(f"{path}: not a quadgsl field (no meta)")
            arrays = {n: z[n] for n in names if n != "meta"}
            meta_bytes = z["meta"].tobytes()
    except QuadgslError:
        raise
    except (
        OSError,
        ValueError,
        EOFError,
        KeyError,
        zipfile.BadZipFile,
        zipfile.LargeZipFile,
    ) as exc:
        raise QuadgslError(f"{path}: unreadable field file (truncated or corrupt): {exc}") from None
    except Exception as exc:  # zlib.error and friends on a damaged stream
        raise QuadgslError(
            f"{path}: unreadable field file (truncated or corrupt): {type(exc).__name__}: {exc}"
        ) from None
    return arrays, meta_bytes


def _parse_meta(path: Path, meta_bytes: bytes) -> dict[str, Any]:
    """The meta document: a quadgsl field of a readable version, else a QuadgslError."""
    try:
        meta = json.loads(meta_bytes.decode("utf-8"))
    except (UnicodeDecodeError, json.JSONDecodeError, RecursionError) as exc:
        raise QuadgslError(f"{path}: corrupt field metadata: {exc}") from None
    if not isinstance(meta, dict) or meta.get("format") != FORMAT:
        raise QuadgslError(f"{path}: not a quadgsl field file")
    version = meta.get("version")
    if isinstance(version, bool) or version not in READABLE_VERSIONS:
        name = meta.get("scenario_name")
        name = name if isinstance(name, str) and name else path.stem
        raise QuadgslError(
            f"{path}: field format version {version} "
            f"(this quadgsl reads {', '.join(map(str, READABLE_VERSIONS))}: wind and "
            f"concentration in 3-D); rebuild with `quadgsl fields build {name}`"
        )
    return meta


def read_field_meta(path: Path) -> dict[str, Any]:
    """The ``meta`` document of a field file, read without its arrays (not checksum-verified)."""
    try:
        with np.load(path, allow_pickle=False) as z:
            if "meta" not in z.files:
                raise QuadgslError(f"{path}: not a quadgsl field (no meta)")
            meta_bytes = z["meta"].tobytes()
    except QuadgslError:
        raise
    except Exception as exc:  # zip, zlib and format errors of a damaged file
        raise QuadgslError(f"{path}: unreadable field file: {type(exc).__name__}: {exc}") from None
    return _parse_meta(path, meta_bytes)


def read_field_file(path: Path) -> tuple[dict[str, npt.NDArray[Any]], dict[str, Any]]:
    """The checked ``(arrays, meta)`` of a field file: format, version, checksum and the schema of
    :mod:`quadgsl.plume.fieldschema` are verified, each failure a QuadgslError naming the file."""
    arrays, meta_bytes = _read_npz(path)
    meta = _parse_meta(path, meta_bytes)
    missing = [n for n in ARRAY_NAMES if n not in arrays]
    if missing:
        raise QuadgslError(f"{path}: field arrays missing: {', '.join(missing)}")
    if checksum(arrays) != meta.get("sha256"):
        raise QuadgslError(
            f"{path}: checksum mismatch: the field file was modified or damaged; rebuild it"
        )
    validate_field(str(path), arrays, meta, ARRAY_NAMES, READABLE_VERSIONS)
    return arrays, meta


__all__ = [
    "ARRAY_NAMES",
    "FORMAT",
    "FORMAT_VERSION",
    "PAUSE_ENV",
    "READABLE_VERSIONS",
    "Arrays",
    "check_scenario_match",
    "checksum",
    "field_scenario_hash",
    "read_field_file",
    "read_field_meta",
    "remove_stale_temps",
    "resolve_field_path",
    "save_field",
]
