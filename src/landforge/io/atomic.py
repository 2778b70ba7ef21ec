"""Atomic file writes.

Every landforge exporter writes through :func:`atomic_open` (or
:func:`atomic_write`): the bytes go to a temporary file ``.NAME.tmp-XXXXXXXX``
in the destination folder, are flushed and ``fsync``-ed, and the temporary is
then renamed onto the final name with :func:`os.replace`. A reader therefore
sees either the old file or the complete new one, never a half-written file;
if the writer fails, the temporary is removed and the error propagates.
"""

from __future__ import annotations

import contextlib
import os
import tempfile
from collections.abc import Callable, Iterator
from pathlib import Path
from typing import BinaryIO

from landforge.core.errors import InputFileError

__all__ = ["atomic_open", "atomic_write"]


def _read_umask() -> int:
    # os.umask can only be read by setting it; do it once, at import.
    old = os.umask(0o022)
    os.umask(old)
    return old


_FILE_MODE = 0o666 & ~_read_umask()


def _os_reason(exc: OSError) -> str:
    return exc.strerror or type(exc).__name__


@contextlib.contextmanager
def atomic_open(path: str | os.PathLike[str]) -> Iterator[BinaryIO]:
    """Open a binary file for writing that appears at ``path`` only when complete.

    The file is created as a temporary ``.NAME.tmp-XXXXXXXX`` next to ``path``;
    on a clean exit of the ``with`` block it is flushed, synced and renamed onto
    ``path`` (replacing any existing file). If the block raises, the temporary
    is removed and the exception propagates unchanged, except that an
    :class:`OSError` from the file system is turned into an
    :class:`~landforge.core.errors.InputFileError`.

    Parameters
    ----------
    path : str or path-like
        The final file name. Its folder must exist.

    Yields
    ------
    BinaryIO
        The open temporary file.

    Raises
    ------
    InputFileError
        If the folder does not exist or is not writable, or ``path`` is a folder;
        the one-line message names the path.

    Examples
    --------
    >>> import tempfile, pathlib
    >>> folder = pathlib.Path(tempfile.mkdtemp())
    >>> with atomic_open(folder / "hello.txt") as fh:
    ...     _ = fh.write(b"hello")
    >>> (folder / "hello.txt").read_bytes()
    b'hello'
    >>> sorted(p.name for p in folder.iterdir())
    ['hello.txt']
    """
    final = Path(path)
    parent = final.parent
    if final.is_dir():
        raise InputFileError(f"cannot write '{final}': it is a folder")
    try:
        fd, tmp_name = tempfile.mkstemp(prefix=f".{final.name}.tmp-", dir=parent)
    except OSError as exc:
        raise InputFileError(
            f"cannot write '{final}': folder '{parent}' is not writable ({_os_reason(exc)})"
        ) from None
    tmp = Path(tmp_name)
    try:
        os.close(fd)  # reopen by name, so that fh.name is a path (tifffile needs it)
        with open(tmp, "wb") as fh:
            yield fh  # type: ignore[misc]
            fh.flush()
            os.fsync(fh.fileno())
        os.chmod(tmp, _FILE_MODE)
        os.replace(tmp, final)
    except BaseException as exc:
        with contextlib.suppress(OSError):
            tmp.unlink()
        if isinstance(exc, OSError):
            raise InputFileError(f"cannot write '{final}': {_os_reason(exc)}") from exc
        raise
    _sync_folder(parent)


def _sync_folder(folder: Path) -> None:
    # Make the rename durable where the platform allows opening a folder.
    try:
        fd = os.open(folder, os.O_RDONLY)
    except OSError:
        return
    try:
        os.fsync(fd)
    except OSError:
        pass
    finally:
        os.close(fd)


def atomic_write(path: str | os.PathLike[str], writer: Callable[[BinaryIO], object]) -> Path:
    """Call ``writer(fh)`` on a temporary file and move it onto ``path`` atomically.

    Parameters
    ----------
    path : str or path-like
        The final file name. Its folder must exist.
    writer : callable
        Called once with the open binary temporary file; it writes the content.

    Returns
    -------
    Path
        ``path`` as a :class:`~pathlib.Path`.

    Raises
    ------
    InputFileError
        If the folder is not writable (see :func:`atomic_open`).

    Examples
    --------
    >>> import tempfile, pathlib
    >>> folder = pathlib.Path(tempfile.mkdtemp())
    >>> atomic_write(folder / "a.bin", lambda fh: fh.write(b"abc")).read_bytes()
    b'abc'
    """
    final = Path(path)
    with atomic_open(final) as fh:
        writer(fh)
    return final
