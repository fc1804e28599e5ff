"""Which frames of an AVI file are really there, from the file's own index.

Why: an AVI packet carries no timestamp; a frame's time is its position in the
stream. When bytes in the middle are damaged (a bad sector, a cut-and-spliced
copy), FFmpeg's demuxer resynchronises on the next intact chunk and numbers it as
if nothing were missing, and OpenCV reports the same counter through
CAP_PROP_POS_FRAMES, CAP_PROP_POS_MSEC and CAP_PROP_PTS. An MJPEG ``.avi`` with
three frames zeroed then plays frames 32.. as 29.., every later time 0.3 s off, and
the end looks like truncation. The ``idx1`` index at the end of the file lists
where each frame's chunk is; a chunk not found there was lost, and the replay maps
each decoded frame to the intact chunks in order (``readable``), so its index and
time stay right and the lost ones are named. For an MJPEG stream a chunk whose
JPEG lacks its start or end marker is damaged too (FFmpeg decodes it as grey).

Only the plain ``idx1`` index is read (what OpenCV, FFmpeg and most cameras write
for files under 1 GB); without one (OpenDML, a truncated file, another container)
:func:`read_avi_index` returns None and the replay trusts the decoder's count.
"""

from __future__ import annotations

import struct
from dataclasses import dataclass
from pathlib import Path
from typing import BinaryIO

#: only the first chunks of the file are walked looking for hdrl, movi and idx1
MAX_TOP_CHUNKS = 64


@dataclass(frozen=True)
class AviIndex:
    frames: int  # video frames the index lists
    lost: frozenset[int]  # their chunk is not where the index says: the decoder skips them
    damaged: frozenset[int]  # the chunk is there but its data is not a whole frame
    readable: tuple[int, ...]  # the frames the decoder delivers, in order (not lost)


def read_avi_index(path: Path) -> AviIndex | None:
    """The index of an AVI file's first video stream, checked against the file."""
    try:
        with path.open("rb") as f:
            head = f.read(12)
            if len(head) < 12 or head[:4] != b"RIFF" or head[8:12] != b"AVI ":
                return None
            return _index(f, path.stat().st_size)
    except (OSError, struct.error):
        return None


def _index(f: BinaryIO, file_size: int) -> AviIndex | None:
    movi: int | None = None
    idx1: tuple[int, int] | None = None
    stream, codec = 0, b""
    pos = 12
    for _ in range(MAX_TOP_CHUNKS):
        f.seek(pos)
        hdr = f.read(12)
        if len(hdr) < 8:
            break
        fcc, size = hdr[:4], struct.unpack("<I", hdr[4:8])[0]
        if fcc == b"LIST" and hdr[8:12] == b"movi":
            movi = pos + 8
        elif fcc == b"LIST" and hdr[8:12] == b"hdrl":
            stream, codec = _video_stream(f, pos + 12, pos + 8 + size)
        elif fcc == b"idx1":
            idx1 = (pos + 8, size)
        pos += 8 + size + (size & 1)
        if pos >= file_size:
            break
    if movi is None or idx1 is None:
        return None
    f.seek(idx1[0])
    raw = f.read(idx1[1] - idx1[1] % 16)
    ids = {f"{stream:02d}dc".encode(), f"{stream:02d}db".encode()}
    entries = [
        (off, size) for ckid, _flags, off, size in struct.iter_unpack("<4sIII", raw) if ckid in ids
    ]
    if not entries:
        return None
    # offsets are relative to the 'movi' fourcc, or (some writers) absolute
    base = max((movi, 0), key=lambda b: sum(_header_ok(f, b + o, s, ids) for o, s in entries[:8]))
    lost, damaged = set(), set()
    mjpeg = codec.upper() in (b"MJPG", b"AVRN", b"LJPG", b"JPGL")
    for k, (off, size) in enumerate(entries):
        if not _header_ok(f, base + off, size, ids):
            lost.add(k)
        elif mjpeg and size > 0 and not _jpeg_whole(f, base + off + 8, size):
            damaged.add(k)
    readable = tuple(k for k in range(len(entries)) if k not in lost)
    return AviIndex(len(entries), frozenset(lost), frozenset(damaged), readable)


def _video_stream(f: BinaryIO, start: int, end: int) -> tuple[int, bytes]:
    """(number, codec fourcc) of the first 'vids' stream in the hdrl list."""
    pos, n = start, 0
    while pos + 12 <= end:
        f.seek(pos)
        hdr = f.read(12)
        fcc, size = hdr[:4], struct.unpack("<I", hdr[4:8])[0]
        if fcc == b"LIST" and hdr[8:12] == b"strl":
            f.seek(pos + 12)
            strh = f.read(16)  # 'strh', size, fccType, fccHandler
            if strh[:4] == b"strh" and strh[8:12] == b"vids":
                return n, strh[12:16]
            n += 1
        pos += 8 + size + (size & 1)
    return 0, b""


def _header_ok(f: BinaryIO, at: int, size: int, ids: set[bytes]) -> bool:
    f.seek(at)
    hdr = f.read(8)
    return len(hdr) == 8 and hdr[:4] in ids and struct.unpack("<I", hdr[4:])[0] == size


def _jpeg_whole(f: BinaryIO, at: int, size: int) -> bool:
    """A JPEG starts with SOI (FF D8) and ends with EOI (FF D9), give or take padding."""
    f.seek(at)
    start = f.read(2)
    f.seek(at + max(0, size - 32))
    tail = f.read(min(size, 32))
    return start == b"\xff\xd8" and b"\xff\xd9" in tail
