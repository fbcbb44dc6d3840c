"""All-or-nothing outputs: a folder or file appears complete or not at all.

Everything is written into a temporary sibling (same file system, so the
final rename is atomic), then renamed over the destination; an existing
destination is moved aside first and deleted after, so no stale file of an
earlier run survives.  When the body raises, the temporary is removed and
the destination is left as it was -- unless the caller commits a failure
report itself (see :func:`wormcam.pipeline.run_job`).
"""

from __future__ import annotations

import os
import shutil
import tempfile
from contextlib import contextmanager
from pathlib import Path

from .errors import ConfigError

PARTIAL = ".partial"


def _check_destination(final: Path, folder: bool, flag: str) -> None:
    if folder and final.exists() and not final.is_dir():
        raise ConfigError(f"{flag} {final}: exists and is not a folder")
    if not folder and final.is_dir():
        raise ConfigError(f"{flag} {final}: is a folder, expected a file name")
    parent = final.parent
    if parent.exists() and not parent.is_dir():
        raise ConfigError(f"{flag} {final}: {parent} is not a folder")


def _replace_folder(tmp: Path, final: Path) -> None:
    old = None
    if final.exists():
        old = Path(tempfile.mkdtemp(prefix=f".{final.name}.", suffix=".old", dir=final.parent))
        os.rename(final, old / final.name)
    os.rename(tmp, final)
    if old is not None:
        shutil.rmtree(old, ignore_errors=True)


@contextmanager
def atomic_folder(path: str | Path, flag: str = "-o"):
    """Yield a temporary folder that replaces ``path`` when the body returns.

    Raises
    ------
    ConfigError
        ``path`` exists and is not a folder (named with ``flag``).
    OSError
        The parent cannot be created or written (the CLI reports it in one line).
    """
    final = Path(path).absolute()
    _check_destination(final, True, flag)
    final.parent.mkdir(parents=True, exist_ok=True)
    tmp = Path(tempfile.mkdtemp(prefix=f".{final.name}.", suffix=PARTIAL, dir=final.parent))
    try:
        yield tmp
    except BaseException:
        shutil.rmtree(tmp, ignore_errors=True)
        raise
    _replace_folder(tmp, final)


@contextmanager
def atomic_file(path: str | Path, flag: str = "-o"):
    """Yield a temporary file path that replaces ``path`` when the body returns."""
    final = Path(path).absolute()
    _check_destination(final, False, flag)
    final.parent.mkdir(parents=True, exist_ok=True)
    fd, name = tempfile.mkstemp(prefix=f".{final.name}.", suffix=PARTIAL, dir=final.parent)
    os.close(fd)
    tmp = Path(name)
    try:
        yield tmp
    except BaseException:
        tmp.unlink(missing_ok=True)
        raise
    os.chmod(tmp, 0o666 & ~_umask())
    os.replace(tmp, final)


def write_text(path: str | Path, text: str, flag: str = "-o") -> Path:
    """``path.write_text(text)``, atomically."""
    with atomic_file(path, flag) as tmp:
        tmp.write_text(text)
    return Path(path)


def _umask() -> int:
    mask = os.umask(0)
    os.umask(mask)
    return mask
