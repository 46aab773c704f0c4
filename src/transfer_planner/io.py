"""Safe output: atomic file writes, strict JSON, and an output set that is swapped in whole or not at all.

``write_text_atomic`` / ``write_bytes_atomic`` / ``write_json_atomic`` write to a temporary file in
the target's folder and ``os.replace`` it into place, so a reader never sees a half-written file;
the result gets the normal mode for a new file (``0o666`` less the umask), not ``mkstemp``'s
``0o600``. ``json_text`` is the one JSON encoder of outputs (files and ``--json`` on stdout): NaN
and infinity are refused, so every output parses with a strict JSON parser; producers write a
limit state as a named status with ``null`` values.

``OutputDir.check(path, files=...)`` validates an ``--out`` folder *before* any expensive work:
the nearest existing ancestor must be a folder in which a file can really be created (tried, not
asked with ``os.access``, which says yes to root on a read-only mount), and none of the command's
``files`` may exist there as a folder (or anything else a file cannot replace). It creates
nothing. Later, ``with out.staged() as tmp:`` gives a hidden staging folder beside the target; the
command writes its files there, and only when the block ends without an exception is the set
swapped in: a missing target folder appears whole, by one rename; in an existing folder every
target is checked again first, then each old file of the set (also the ones of ``files`` this run
did not write: a previous run's figures would not match) is moved aside and the new one moved in;
if any step fails, the new files are taken out and the old ones put back. On an exception
everything the block created is removed, including missing parent folders, the old outputs are
left as they were, and the exception propagates.
"""

from __future__ import annotations

import contextlib
import json
import os
import shutil
import tempfile
from collections.abc import Iterable, Iterator
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from transfer_planner.errors import InputError

__all__ = ["OutputDir", "default_file_mode", "json_text", "write_bytes_atomic", "write_json_atomic", "write_text_atomic"]


def default_file_mode(directory: bool = False) -> int:
    """Mode a newly created file (``0o666``) or folder (``0o777``) gets under the current umask."""
    umask = os.umask(0)
    os.umask(umask)
    return (0o777 if directory else 0o666) & ~umask


def write_bytes_atomic(path: str | os.PathLike[str], data: bytes) -> Path:
    """Write ``data`` to ``path`` atomically (temp file in the same folder + ``os.replace``).

    The folder must exist. Returns the path.
    """
    target = Path(path)
    fd, tmp = tempfile.mkstemp(dir=target.parent, prefix=f".{target.name}.", suffix=".tmp")
    try:
        with os.fdopen(fd, "wb") as fh:
            fh.write(data)
            fh.flush()
            os.fsync(fh.fileno())
        os.chmod(tmp, default_file_mode())
        os.replace(tmp, target)
    except BaseException:
        Path(tmp).unlink(missing_ok=True)
        raise
    return target


def write_text_atomic(path: str | os.PathLike[str], text: str, *, encoding: str = "utf-8") -> Path:
    """Write ``text`` atomically (see ``write_bytes_atomic``)."""
    return write_bytes_atomic(path, text.encode(encoding))


def json_text(payload: Any, *, indent: int | None = 2) -> str:
    """``payload`` as strict JSON text. NaN and infinity are refused (``ValueError``): not JSON."""
    return json.dumps(payload, indent=indent, allow_nan=False)


def write_json_atomic(path: str | os.PathLike[str], payload: Any, *, indent: int = 2) -> Path:
    """Write ``payload`` as strict JSON (``json_text``) atomically."""
    return write_text_atomic(path, json_text(payload, indent=indent) + "\n")


@dataclass(frozen=True, slots=True)
class OutputDir:
    """A checked output folder (see the module docstring). Build it with ``OutputDir.check``."""

    path: Path
    anchor: Path
    """Nearest existing ancestor (or the folder itself if it exists)."""
    field: str = "--out"
    files: tuple[str, ...] = ()
    """Every file name the command may write into ``path`` (the set swapped in by ``staged``)."""

    @classmethod
    def check(cls, path: str | os.PathLike[str], field: str = "--out", files: Iterable[str] = ()) -> "OutputDir":
        """Fail now, with one line, if ``path`` cannot become a folder the command can write
        ``files`` into (none of them may exist there as a folder).

        Creates nothing that survives: writability is tested by creating and removing a temporary
        file in the nearest existing ancestor.
        """
        text = os.fspath(path)
        if not text.strip():
            raise InputError(field, text, "must be a folder path (not empty)")
        out = Path(text).expanduser()
        anchor = out
        while not anchor.exists() and not anchor.is_symlink():
            if anchor.parent == anchor:
                break
            anchor = anchor.parent
        if anchor.is_symlink() and not anchor.exists():
            raise InputError(field, text, f"{anchor} is a broken symbolic link")
        if not anchor.is_dir():
            raise InputError(field, text, f"cannot write there: {anchor} exists and is not a folder")
        try:
            fd, probe = tempfile.mkstemp(dir=anchor, prefix=".write-test-")
            os.close(fd)
            os.unlink(probe)
        except OSError as exc:
            raise InputError(field, text, f"cannot write in {anchor} ({exc.strerror or exc.__class__.__name__})") from None
        checked = cls(path=out, anchor=anchor, field=field, files=tuple(files))
        checked.check_targets(checked.files)
        return checked

    def check_targets(self, names: Iterable[str]) -> None:
        """Raise ``InputError`` if ``path / name`` exists as something a file cannot replace (a folder)."""
        for name in names:
            target = self.path / name
            if target.is_symlink() or not target.exists():
                continue  # a symbolic link is replaced itself, never followed
            if target.is_dir():
                raise InputError(self.field, str(self.path), f"{target} is an existing folder, where a file is to be written; "
                                                             f"remove it or choose another {self.field}")
            if not target.is_file():
                raise InputError(self.field, str(self.path), f"{target} exists and is not a regular file; remove it or choose "
                                                             f"another {self.field}")

    @contextlib.contextmanager
    def staged(self) -> Iterator[Path]:
        """Staging folder for the command's files; swapped into ``path`` only if the block succeeds."""
        try:
            stage = Path(tempfile.mkdtemp(dir=self.anchor, prefix=f".{self.path.name or 'out'}.staging-"))
        except OSError as exc:
            raise InputError(self.field, str(self.path), f"cannot write in {self.anchor} ({exc.strerror})") from None
        created: list[Path] = []
        try:
            yield stage
            if self.path.is_dir():
                self._swap_in(stage)
            else:
                missing = [p for p in self.path.parents if not p.exists()]
                for parent in reversed(missing):
                    parent.mkdir()
                    created.append(parent)
                os.chmod(stage, default_file_mode(directory=True))
                os.replace(stage, self.path)
        except BaseException:
            for parent in reversed(created):
                with contextlib.suppress(OSError):
                    parent.rmdir()
            raise
        finally:
            shutil.rmtree(stage, ignore_errors=True)

    def _swap_in(self, stage: Path) -> None:
        """Replace the set (``files`` and whatever ``stage`` holds) in the existing folder as a whole."""
        new = sorted(item.name for item in stage.iterdir())
        for name in new:
            if not (stage / name).is_file() or (stage / name).is_symlink():
                raise ValueError(f"staged output {name!r} is not a regular file")
        names = sorted(set(new) | set(self.files))
        self.check_targets(names)  # every target before any is replaced
        previous = Path(tempfile.mkdtemp(dir=stage, prefix=".previous-"))
        moved_aside: list[str] = []
        moved_in: list[str] = []
        try:
            for name in names:
                target = self.path / name
                if target.is_symlink() or target.exists():
                    os.replace(target, previous / name)
                    moved_aside.append(name)
                if name in new:
                    os.replace(stage / name, target)
                    moved_in.append(name)
        except BaseException:
            for name in reversed(moved_in):
                with contextlib.suppress(OSError):
                    (self.path / name).unlink()
            for name in reversed(moved_aside):
                with contextlib.suppress(OSError):
                    os.replace(previous / name, self.path / name)
            raise


def pyplot():
    """``matplotlib.pyplot`` on the non-interactive Agg backend (matplotlib is imported on first use)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt


def write_png_atomic(fig, path, *, dpi: float | None = None) -> Path:
    """Render the matplotlib figure ``fig`` as PNG (``dpi``: matplotlib's default when ``None``),
    close it and write the file atomically (``write_bytes_atomic``)."""
    import io

    buf = io.BytesIO()
    fig.savefig(buf, format="png", **({} if dpi is None else {"dpi": dpi}))
    pyplot().close(fig)
    return write_bytes_atomic(Path(path), buf.getvalue())
