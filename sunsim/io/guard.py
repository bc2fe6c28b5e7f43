"""The output guard every command runs before any work: :func:`check_output`.

Rules (each breach is a one-line :class:`~sunsim.core.errors.SunsimError`, before anything is
computed or written):

* an output is never one of the command's inputs: compared as resolved paths (symlinks
  followed) and, where both exist, as the same file on disk (hard links); the inputs include
  the files a scene references (lens, sensor);
* an existing event file (a simulation or an export: ``kind="events"``) is replaced only with
  ``--force``; a derived output (PNG, JSON, CSV, npz frame) replaces an existing file freely only
  when that file is of the same kind (a PNG over a PNG, ...), anything else needs ``--force``;
* an output that is a directory, whose parent is a file, or whose directory cannot be written
  is refused up front rather than after a long run.
"""

from __future__ import annotations

import os
import zipfile
from collections.abc import Iterable
from pathlib import Path

from sunsim.core.errors import SunsimError

KINDS = ("events", "png", "json", "csv", "npz", "dir")


def _same(a: Path, b: Path) -> bool:
    if a.resolve() == b.resolve():
        return True
    try:
        return a.exists() and b.exists() and os.path.samefile(a, b)
    except OSError:
        return False


def _looks_like(path: Path, kind: str) -> bool:
    """True when an existing file is what a ``kind`` output writes (so replacing it loses nothing
    the command could not write again)."""
    try:
        with open(path, "rb") as fh:
            head = fh.read(512)
    except OSError:
        return False
    if kind == "png":
        return head.startswith(b"\x89PNG\r\n\x1a\n")
    if kind == "json":
        return head.lstrip()[:1] in (b"{", b"[")
    if kind == "csv":
        return head.startswith(b"# scene:") or head.startswith(b"t_s,")
    if kind == "npz":
        try:
            with zipfile.ZipFile(path) as z:
                return "irradiance.npy" in z.namelist()
        except (OSError, zipfile.BadZipFile):
            return False
    return False


def _writable_dir(path: Path) -> Path:
    """The nearest existing ancestor directory of ``path`` (a SunsimError if it is a file)."""
    parent = path.parent
    while not parent.exists():
        if parent.parent == parent:
            break
        parent = parent.parent
    if not parent.is_dir():
        raise SunsimError(f"cannot write {path}: {parent} is not a directory")
    return parent


def check_output(
    output: str | Path,
    inputs: Iterable[str | Path | None] = (),
    *,
    force: bool = False,
    kind: str = "events",
    option: str = "--output",
) -> Path:
    """Check that ``output`` may be written by a command that reads ``inputs``; returns it.

    ``kind``: one of :data:`KINDS` (``"dir"``: an output directory such as ``--report``);
    ``option``: the option's name for the messages. See the module docstring for the rules.
    """
    if kind not in KINDS:
        raise ValueError(f"kind must be one of {KINDS}, got {kind!r}")
    out = Path(output)
    for src in inputs:
        if src is not None and _same(out, Path(src)):
            raise SunsimError(f"{option} {out} is an input of this command ({src}); choose another output")
    if kind == "dir":
        if out.exists() and not out.is_dir():
            raise SunsimError(f"{option} {out} is a file, not a directory")
        for src in inputs:
            # a report writes HTML, JSON and PNG files: an input of those kinds inside is at risk
            if src is not None and Path(src).resolve().parent == out.resolve() and Path(src).suffix.lower() in (
                    ".html", ".json", ".png"):
                raise SunsimError(f"{option} {out} holds the input {src}; write the report into another directory")
        base = out if out.is_dir() else _writable_dir(out)
    else:
        if out.is_dir():
            raise SunsimError(f"{option} {out} is a directory; give a file name")
        if out.exists() and not force:
            if kind == "events" or not _looks_like(out, kind):
                what = "an existing result" if kind == "events" else f"an existing file that is not a {kind.upper()}"
                raise SunsimError(f"{option} {out} is {what}; use --force to replace it, or choose another name")
        base = _writable_dir(out)
    if not os.access(base, os.W_OK | os.X_OK):
        raise SunsimError(f"cannot write {out}: permission denied on {base}")
    return out


def check_outputs(outputs: Iterable[tuple[str | Path | None, str, str]], inputs: Iterable[str | Path | None],
                  *, force: bool = False) -> None:
    """:func:`check_output` for several ``(path, kind, option)`` outputs (None: not requested),
    which must also differ from each other."""
    ins = [p for p in inputs if p is not None]
    seen: list[tuple[Path, str]] = []
    for path, kind, option in outputs:
        if path is None:
            continue
        check_output(path, ins, force=force, kind=kind, option=option)
        for other, other_opt in seen:
            if _same(Path(path), other):
                raise SunsimError(f"{option} and {other_opt} name the same file {path}")
        seen.append((Path(path), option))
