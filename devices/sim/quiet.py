"""Silence what PyBullet's C code prints: ``pybullet build time: …`` (on stderr) when it is
imported and ``argv[0]=`` (on stdout) when it connects. They are noise to a user of ``skiros run``.

They are written by C ``printf``, below Python's ``sys.stdout`` and ``sys.stderr``, so the
redirect is at the file-descriptor level: fds 1 and 2 point to ``/dev/null`` for the duration,
C's buffers are flushed before they are restored. Keep the block small (an import, a connect):
anything else printed inside it is lost too.
"""

from __future__ import annotations

import ctypes
import os
import sys
from collections.abc import Iterator
from contextlib import ExitStack, contextmanager
from typing import TextIO

_LIBC = ctypes.CDLL(None)


@contextmanager
def quiet_output() -> Iterator[None]:
    """Point file descriptors 1 and 2 at ``/dev/null`` while the block runs."""
    with ExitStack() as stack:
        for stream in (sys.__stdout__, sys.__stderr__):
            stack.enter_context(_silenced(stream))
        yield


@contextmanager
def _silenced(stream: TextIO | None) -> Iterator[None]:
    try:
        fd = stream.fileno()  # type: ignore[union-attr]  # None (no such stream) raises AttributeError: handled
    except (AttributeError, OSError, ValueError):  # no real file behind it (an embedding host): nothing to do
        yield
        return
    _flush(stream)
    saved = os.dup(fd)
    devnull = os.open(os.devnull, os.O_WRONLY)
    try:
        os.dup2(devnull, fd)
        yield
    finally:
        _flush(stream)
        _LIBC.fflush(None)
        os.dup2(saved, fd)
        os.close(saved)
        os.close(devnull)


def _flush(stream: TextIO | None) -> None:
    """Flush Python's buffers (``print``) so that they land where the fd points now."""
    for python_stream in (sys.stdout, sys.stderr, stream):
        if python_stream is not None:
            python_stream.flush()
