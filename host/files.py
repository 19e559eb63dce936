"""Files written whole or not at all.

Every file polyshade writes (images, arrays, reports, cache entries) goes
through :func:`publish`: the bytes go to a temporary file in the target's
own folder, are flushed to disk, and only then take the target's name. A
reader never sees half a file, a failed write leaves nothing behind, and
the check that a file does not exist yet is made at the moment the name is
taken (a hard link, which fails if the name exists), so a file that
appeared while polyshade was rendering is not overwritten either.

A failure is an :class:`OutputError` (exit 2) naming the path and the cause.
"""

from __future__ import annotations

import errno
import os
import tempfile
from pathlib import Path
from typing import Callable, Union

from polyshade.errors import InputError

Writer = Callable[[object], None]  # called with a binary file object
Content = Union[bytes, str, Writer]


class OutputError(InputError):
    """An output could not be written: the message names the path and the cause (exit 2)."""


class OutputExists(OutputError):
    """The target exists and overwriting was not asked for."""


def cause(exc: OSError) -> str:
    """An OS error's cause in words: 'No space left on device', 'Permission denied', ..."""
    if exc.errno == errno.EFBIG:
        return "file too large (a file-size limit is set)"
    return exc.strerror or type(exc).__name__


def publish(path, content: Content, *, force: bool = False, flag: str = "", mode: int = 0o644) -> Path:
    """Write ``content`` to ``path`` atomically; return the path written.

    ``content`` is bytes, text (UTF-8) or a function that writes to the binary
    file object it is given. Without ``force`` an existing ``path`` is never
    replaced, even one created after the caller last looked. ``flag`` (the
    option that named the path, e.g. ``-o``) prefixes the error messages.
    """
    target = Path(path)
    label = f"{flag} {target}" if flag else str(target)
    folder = target.parent if str(target.parent) else Path(".")
    if target.is_dir():
        raise OutputError(f"{label}: is a directory")
    if not folder.is_dir():
        raise OutputError(f"{label}: folder {folder} does not exist")
    if not force and os.path.lexists(target):
        raise OutputExists(f"{label}: file exists; pass --force to overwrite it")
    if target.exists() and not target.is_file():
        raise OutputError(f"{label}: not a regular file (a device or pipe); name a file")
    try:
        fd, tmp = tempfile.mkstemp(prefix=f".{target.name}.", suffix=".part", dir=folder)
    except OSError as exc:
        raise OutputError(f"{label}: cannot write in {folder}: {cause(exc)}") from None
    try:
        with os.fdopen(fd, "wb") as f:
            if isinstance(content, str):
                f.write(content.encode())
            elif isinstance(content, (bytes, bytearray, memoryview)):
                f.write(content)
            else:
                content(f)
            f.flush()
            os.fsync(f.fileno())
        os.chmod(tmp, mode & ~_UMASK)
        _take_name(tmp, target, force)
    except OutputError:
        _remove(tmp)
        raise
    except OSError as exc:
        _remove(tmp)
        raise OutputError(f"{label}: cannot write: {cause(exc)}") from None
    except BaseException:
        _remove(tmp)
        raise
    return target


def _take_name(tmp: str, target: Path, force: bool) -> None:
    if force:
        os.replace(tmp, target)
        return
    try:
        os.link(tmp, target)  # fails if the name exists: the existence check is made here
    except FileExistsError:
        raise OutputExists(f"{target}: file exists (it appeared while polyshade worked); "
                           "pass --force to overwrite it") from None
    except OSError as exc:
        if exc.errno not in (errno.EPERM, errno.ENOTSUP, errno.EOPNOTSUPP, errno.EXDEV, errno.EMLINK):
            raise
        # a filesystem without hard links: reserve the name exclusively, then replace it
        try:
            os.close(os.open(target, os.O_WRONLY | os.O_CREAT | os.O_EXCL, 0o600))
        except FileExistsError:
            raise OutputExists(f"{target}: file exists (it appeared while polyshade worked); "
                               "pass --force to overwrite it") from None
        os.replace(tmp, target)
        return
    _remove(tmp)


def _remove(tmp: str) -> None:
    try:
        os.unlink(tmp)
    except OSError:
        pass


def _read_umask() -> int:
    mask = os.umask(0o022)
    os.umask(mask)
    return mask


_UMASK = _read_umask()  # read once, at import: os.umask is process-wide, not safe to toggle from threads
