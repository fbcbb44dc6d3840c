"""Reading an input file: one line naming the file for a missing, unreadable or non-UTF-8 one."""

from __future__ import annotations

from pathlib import Path

from .errors import ConfigError


def read_input(path: str | Path, what: str) -> str:
    """The UTF-8 text of ``path`` (``what`` names it in the error, e.g. "job file").

    Raises
    ------
    ConfigError
        ``{path}: cannot read {what}: {reason}`` or ``{path}: {what} is not UTF-8 text (byte N)``.
    """
    p = Path(path)
    try:
        return p.read_text(encoding="utf-8")
    except OSError as exc:
        raise ConfigError(f"{p}: cannot read {what}: {exc.strerror or exc}") from None
    except UnicodeDecodeError as exc:
        raise ConfigError(f"{p}: {what} is not UTF-8 text (byte {exc.start})") from None
