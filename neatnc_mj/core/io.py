"""Atomic file writes (a reader sees the old file or the new one, never half of one) and signed
pickles (a resume file is read only if this user's key signed it)."""

from __future__ import annotations

import contextlib
import fcntl
import hashlib
import hmac
import json
import os
import pickle
import secrets
import tempfile
from collections.abc import Iterator
from pathlib import Path
from typing import Any

from neatnc_mj.core import moved
from neatnc_mj.core.errors import NeatncError, UserError


def _default_mode() -> int:
    """The mode a plainly created file gets (0o666 less the umask), read without changing the
    umask (which ``os.umask`` would do for a moment, under every thread of the process)."""
    try:
        with open("/proc/self/status") as f:
            for line in f:
                if line.startswith("Umask:"):
                    return 0o666 & ~int(line.split()[1], 8)
    except OSError:
        pass
    return 0o644  # no /proc: the common umask 022


def _fsync_dir(folder: Path) -> None:
    """Make a rename in ``folder`` durable (where the platform allows it)."""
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


@contextlib.contextmanager
def atomic_path(path: str | Path, suffix: str = ".tmp") -> Iterator[Path]:
    """A temporary path beside ``path`` to write to; renamed over ``path`` if the block ends
    normally, removed if it raises (or is interrupted)."""
    p = Path(path)
    p.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(dir=p.parent, prefix=f".{p.name}.", suffix=suffix)
    os.close(fd)
    try:
        yield Path(tmp)
        os.chmod(tmp, _default_mode())
        os.replace(tmp, p)
        _fsync_dir(p.parent)
    except OSError as e:
        Path(tmp).unlink(missing_ok=True)
        if e.filename is None:  # a failed write: name the file it was for
            raise OSError(e.errno, e.strerror, str(p)) from e
        raise
    except BaseException:
        Path(tmp).unlink(missing_ok=True)
        raise


def write_atomic(path: str | Path, data: str | bytes) -> None:
    """Write ``data`` to ``path`` through a temporary file in the same folder and a rename."""
    with atomic_path(path) as tmp, open(tmp, "wb" if isinstance(data, bytes) else "w") as f:
        f.write(data)
        f.flush()
        os.fsync(f.fileno())


def write_json(path: str | Path, obj: Any) -> None:
    """Write ``obj`` as indented JSON, atomically."""
    write_atomic(path, json.dumps(obj, indent=2, sort_keys=True) + "\n")


def write_pickle(path: str | Path, obj: Any) -> None:
    """Pickle ``obj`` to ``path``, atomically."""
    write_atomic(path, pickle.dumps(obj, protocol=pickle.HIGHEST_PROTOCOL))


TMP_EXTRA = 24
"""What an atomic write adds to a name for its temporary file (``.NAME.XXXXXXXX.tmp.mp4``);
names are held to 255 bytes, the limit of Linux's file systems."""


def check_out_file(path: str | Path, suffixes: tuple[str, ...], flag: str) -> Path:
    """``path`` if a file can be written there, else a one-line ``UserError`` that says why:
    the wrong suffix, a folder, a symbolic link, under a regular file, or a name too long for
    the file system (the atomic write's temporary name included). Missing folders are fine:
    writes create them."""
    p = Path(path)
    if p.suffix.lower() not in suffixes:
        raise UserError(f"{flag} {p}: give a path ending in {' or '.join(suffixes)}")
    parts = [part for part in p.parts if part != "/"]
    if any(len(part.encode()) + TMP_EXTRA > 255 for part in parts) or len(str(p)) > 4000:
        raise UserError(f"{flag} {str(p)[:60]}...: a name too long for the file system")
    if p.is_symlink():
        raise UserError(f"{flag} {p}: is a symbolic link; give the path of a file itself")
    if p.is_dir():
        raise UserError(f"{flag} {p}: is a folder; give a file path ending in {suffixes[0]}")
    for up in p.parents:
        if up.exists() or up.is_symlink():
            if not up.is_dir():
                raise UserError(f"{flag} {p}: {up} is a file, not a folder")
            break
    return p


class FolderBusy(NeatncError):
    """Another process holds a run folder's lock."""


@contextlib.contextmanager
def folder_lock(folder: str | Path, busy: str) -> Iterator[None]:
    """Hold ``folder``'s lock (an ``flock`` on the folder itself, so nothing is added to it and
    a killed holder releases it), or raise ``FolderBusy(busy)`` if another process holds it."""
    fd = os.open(folder, os.O_RDONLY)
    try:
        try:
            fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except BlockingIOError:
            raise FolderBusy(busy) from None
        yield
    finally:
        os.close(fd)


SIGNED = b"neatnc-mj signed pickle 1\n"
"""The first line of a signed pickle; the HMAC-SHA256 of the pickle (hex) is the second."""


class UntrustedFile(NeatncError):
    """A pickle that this user's key did not sign: reading it could run someone else's code."""


def key_path() -> Path:
    """This user's signing key: ``$NEATNC_CONFIG_DIR`` or ``$XDG_CONFIG_HOME/neatnc-mj`` (default
    ``~/.config/neatnc-mj``), file ``signing.key``, readable by the user only (as Jupyter's
    notebook secret)."""
    env = os.environ.get("NEATNC_CONFIG_DIR")
    if env:
        return Path(env) / "signing.key"
    base = os.environ.get("XDG_CONFIG_HOME") or Path.home() / ".config"
    return Path(base) / "neatnc-mj" / "signing.key"


def _key() -> bytes:
    """The user's key, made on first use (32 random bytes, mode 0600)."""
    path = key_path()
    try:
        key = path.read_bytes()
        if len(key) >= 32:
            return key
    except FileNotFoundError:
        pass
    path.parent.mkdir(parents=True, exist_ok=True, mode=0o700)
    fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=".signing.key.")
    try:
        os.write(fd, secrets.token_bytes(32))
        os.fsync(fd)
    finally:
        os.close(fd)
    try:
        os.link(tmp, path)  # never over a key another process made meanwhile
    except FileExistsError:
        pass
    finally:
        os.unlink(tmp)
    return path.read_bytes()


def _mac(data: bytes) -> bytes:
    return hmac.new(_key(), data, hashlib.sha256).hexdigest().encode()


def write_signed_pickle(path: str | Path, obj: Any) -> None:
    """Pickle ``obj`` to ``path`` atomically, signed with this user's key."""
    data = pickle.dumps(obj, protocol=pickle.HIGHEST_PROTOCOL)
    write_atomic(path, SIGNED + _mac(data) + b"\n" + data)


def read_signed_pickle(path: str | Path, trust: bool = False, flag: str = "--trust-checkpoint"):
    """The object a signed pickle holds; ``UntrustedFile`` (nothing unpickled) if this user's key
    did not sign it, unless ``trust`` (the user vouches for the file: ``flag`` on the command
    line). ``OSError`` if it cannot be read; anything unpickling raises if it is corrupt."""
    p = Path(path)
    raw = p.read_bytes()
    head, mac, data = (
        raw[: len(SIGNED)],
        raw[len(SIGNED) : len(SIGNED) + 64],
        raw[len(SIGNED) + 65 :],
    )
    signed = head == SIGNED and raw[len(SIGNED) + 64 : len(SIGNED) + 65] == b"\n"
    if signed and hmac.compare_digest(mac, _mac(data)):
        return moved.loads(data)
    if not trust:
        why = (
            "does not match its signature (changed, truncated, or signed by another key)"
            if signed
            else "is not signed"
        )
        raise UntrustedFile(
            f"{p} {why}: reading it could run code ({key_path()} signs your own runs); "
            f"if you trust where it came from, pass {flag}"
        )
    return moved.loads(data if signed else raw)
