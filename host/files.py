"""Files written whole or not at all.

Every file polyshade writes (images, arrays, reports, cache entries) goes
through :func:`publish`: the bytes go to a temporary file in the target's
own folder, are flushed to disk, and only then take the target's name. A
reader never sees half a file, a failed write leaves nothing behind, and
the check that a file does not exist yet is made at the moment the name is
taken (a hard link, which fails if the name exists), so a file that
appeared while polyshade was rendering is not overwritten either.

:func:`publish_all` writes several files as one (an image and its raw
array): every temporary first, then the names, and on any failure none of
them is left and a file replaced with ``force`` is put back.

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
    return publish_all([(path, content, flag)], force=force, mode=mode)[0]


def publish_all(items, *, force: bool = False, mode: int = 0o644) -> list[Path]:
    """Write several files as one: every temporary is written first, then each takes its name.

    ``items``: ``(path, content, flag)`` triples as for :func:`publish`. A
    failure at any point (writing a temporary, or a name taken meanwhile)
    removes the temporaries and the names this call already took, and puts
    back any file ``force`` had replaced, so the folder is as it was.
    """
    staged = []  # (tmp, target, label)
    try:
        for path, content, flag in items:
            target = Path(path)
            label = f"{flag} {target}" if flag else str(target)
            if any(target == t for _, t, _ in staged):
                raise OutputError(f"{label}: named twice among the outputs")
            staged.append((_stage(target, content, label, force, mode), target, label))
    except BaseException:
        for tmp, _, _ in staged:
            _remove(tmp)
        raise
    done = []  # (target, backup or None: the file force replaced, kept until every name is taken)
    try:
        for i, (tmp, target, label) in enumerate(staged):
            done.append((target, _take_name(tmp, target, force, label)))
            staged[i] = (None, target, label)
    except BaseException as exc:
        for tmp, _, _ in staged:
            if tmp is not None:
                _remove(tmp)
        for target, backup in reversed(done):
            if backup is not None:
                os.replace(backup, target)
            else:
                _remove(str(target))
        if isinstance(exc, OSError):
            raise OutputError(f"{staged[len(done)][2]}: cannot write: {cause(exc)}") from None
        raise
    for _, backup in done:
        if backup is not None:
            _remove(backup)
    return [t for t, _ in done]


def check_target(target: Path, label: str, force: bool) -> Path:
    """The folder ``target`` would be written in, unless writing it is refused (OutputError).

    The same checks a write makes before it starts; commands also call this
    before their work, as a fast first answer.
    """
    folder = target.parent if str(target.parent) else Path(".")
    if target.is_dir():
        raise OutputError(f"{label}: is a directory")
    if not folder.is_dir():
        raise OutputError(f"{label}: folder {folder} does not exist")
    if not force and os.path.lexists(target):
        raise OutputExists(f"{label}: file exists; pass --force to overwrite it")
    if target.exists() and not target.is_file():
        raise OutputError(f"{label}: not a regular file (a device or pipe); name a file")
    return folder


def _stage(target: Path, content: Content, label: str, force: bool, mode: int) -> str:
    """Checks, then ``content`` written and flushed to a temporary beside ``target``; its path."""
    folder = check_target(target, label, force)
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
    except OSError as exc:
        _remove(tmp)
        raise OutputError(f"{label}: cannot write: {cause(exc)}") from None
    except BaseException:
        _remove(tmp)
        raise
    return tmp


def _take_name(tmp: str, target: Path, force: bool, label: str):
    """Give ``tmp`` the name ``target``; returns the path of a backup of the file ``force`` replaced, or None."""
    exists = OutputExists(f"{label}: file exists (it appeared while polyshade worked); pass --force to overwrite it")
    if force:
        backup = None
        if os.path.lexists(target):
            backup = f"{tmp[:-len('.part')]}.old"
            try:
                os.link(target, backup)
            except OSError:
                backup = None  # no hard links here: the replaced file cannot be put back
        os.replace(tmp, target)
        return backup
    try:
        os.link(tmp, target)  # fails if the name exists: the existence check is made here
    except FileExistsError:
        raise exists from None
    except OSError as exc:
        if exc.errno not in (errno.EPERM, errno.ENOTSUP, errno.EOPNOTSUPP, errno.EXDEV, errno.EMLINK):
            raise
        # a filesystem without hard links: reserve the name exclusively, then replace it
        try:
            os.close(os.open(target, os.O_WRONLY | os.O_CREAT | os.O_EXCL, 0o600))
        except FileExistsError:
            raise exists from None
        os.replace(tmp, target)
        return None
    _remove(tmp)
    return None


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
