"""Progress bars (tqdm) on stderr: shown on a terminal, silent when stderr is not one or with --quiet."""

from __future__ import annotations

import sys

#: set by ``--quiet``
QUIET = False


def bar(total: int, desc: str):
    """A tqdm bar of ``total`` steps, disabled off a terminal and when :data:`QUIET`."""
    from tqdm import tqdm

    return tqdm(total=total, desc=desc, file=sys.stderr, disable=QUIET or not sys.stderr.isatty(), leave=False)
