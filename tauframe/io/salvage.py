"""What a killed ``--record FILE.mcap`` leaves, recovered.

A single-file recording is written as a rosbag2 folder ``FILE.mcap.partial/`` and
moved to ``FILE.mcap`` when the run ends. A SIGKILL (or a power cut) leaves the
folder with an MCAP file that has no summary and no footer, which no reader opens,
and which blocked the next ``--record FILE.mcap``. The data in it is good up to the
last whole record: the MCAP format is a sequence of ``opcode, length, content``
records, and a reader without a summary (rosbags included) scans them. So the
complete records are copied, a ``DataEnd`` and a footer saying "no summary" are
appended, and the result is an MCAP that Foxglove, ``ros2 bag`` and tauframe's
rosbag platform open.

A recording in progress holds an exclusive ``flock`` on its folder; a folder whose
lock can be taken is one whose writer is gone (the kernel drops the lock of a dead
process), so a live recording is never touched.
"""

from __future__ import annotations

import errno
import fcntl
import logging
import os
import shutil
import struct
from pathlib import Path

from tauframe.errors import UserError

log = logging.getLogger(__name__)

MAGIC = b"\x89MCAP0\r\n"
_HEADER, _FOOTER, _DATA_END = 0x01, 0x02, 0x0F


def hold_lock(folder: Path) -> int | None:
    """An open descriptor of ``folder`` holding its exclusive lock (None if the file
    system has no locks); closing it releases the lock."""
    try:
        fd = os.open(folder, os.O_RDONLY)
    except OSError:
        return None
    try:
        fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
    except OSError as exc:
        os.close(fd)
        if exc.errno in (errno.EWOULDBLOCK, errno.EAGAIN):
            raise
        return None
    return fd


def complete_records(data: bytes) -> int:
    """The length of ``data`` up to the end of its last whole record (0: not MCAP)."""
    if not data.startswith(MAGIC):
        return 0
    pos = end = len(MAGIC)
    while pos + 9 <= len(data):
        op = data[pos]
        (length,) = struct.unpack_from("<Q", data, pos + 1)
        if pos + 9 + length > len(data) or op in (_DATA_END, _FOOTER):
            break
        if pos == len(MAGIC) and op != _HEADER:
            return 0
        pos += 9 + length
        end = pos
    return end if end > len(MAGIC) else 0


def salvage_mcap(src: Path, dst: Path) -> bool:
    """Write the whole records of the unfinished MCAP ``src`` as a finished MCAP
    ``dst`` (no summary: readers scan it); False if ``src`` holds none."""
    data = src.read_bytes()
    end = complete_records(data)
    if not end:
        return False
    tail = bytes([_DATA_END]) + struct.pack("<QI", 4, 0)
    tail += bytes([_FOOTER]) + struct.pack("<QQQI", 20, 0, 0, 0) + MAGIC
    tmp = dst.with_name(dst.name + ".tmp")
    tmp.write_bytes(data[:end] + tail)
    tmp.replace(dst)
    return True


def recovered_name(path: Path) -> Path:
    """``FILE.recovered.mcap``, numbered when that exists too."""
    stem, n = path.with_suffix("").name, 0
    while True:
        name = f"{stem}.recovered{f'-{n}' if n else ''}.mcap"
        if not (path.parent / name).exists():
            return path.parent / name
        n += 1


def recover_partial(path: Path, folder: Path) -> Path | None:
    """Clear the way for ``--record path`` where a killed recording left ``folder``:
    its messages go to ``FILE.recovered.mcap`` (returned; None if it held none) and
    the folder is removed, each said in one warning line. A folder still being
    written, or one that is not a recording, is a one-line error."""
    inner = folder / f"{folder.name}.mcap"
    names = {p.name for p in folder.iterdir()} if folder.is_dir() else set()
    if not folder.is_dir() or not names <= {inner.name, "metadata.yaml"}:
        raise UserError(
            f"--record {path}: {folder} exists and is not an unfinished tauframe recording;"
            " move it away or choose a new path"
        )
    try:
        fd = hold_lock(folder)
    except OSError:
        raise UserError(
            f"--record {path}: {folder} is being written by another run; choose a new path"
        ) from None
    try:
        out = recovered_name(path) if inner.is_file() else None
        try:
            if out is not None and not salvage_mcap(inner, out):
                out = None
            shutil.rmtree(folder)
        except OSError as exc:
            raise UserError(
                f"--record {path}: cannot recover or remove {folder}, left by a killed"
                f" recording ({exc.strerror or exc}); move it away or choose a new path"
            ) from None
    finally:
        if fd is not None:
            os.close(fd)
    if out is not None:
        log.warning(
            "--record %s: %s was left by a killed recording: recovered to %s", path, folder, out
        )
    else:
        log.warning("--record %s: %s was left by a killed recording, empty: removed", path, folder)
    return out
