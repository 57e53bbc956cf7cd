"""Repairing a run file a killed writer left behind: :func:`clear_status_flags` (``h5clear -s``)."""

from __future__ import annotations

import os

_HDF5_SIGNATURE = b"\x89HDF\r\n\x1a\n"


def _lookup3(data: bytes, initval: int = 0) -> int:
    """Bob Jenkins' lookup3 ``hashlittle``, the checksum of HDF5 metadata."""
    m = 0xFFFFFFFF

    def rot(x, k):
        return ((x << k) | (x >> (32 - k))) & m

    length = len(data)
    a = b = c = (0xDEADBEEF + length + initval) & m
    i = 0
    while length - i > 12:
        a = (a + int.from_bytes(data[i:i + 4], "little")) & m
        b = (b + int.from_bytes(data[i + 4:i + 8], "little")) & m
        c = (c + int.from_bytes(data[i + 8:i + 12], "little")) & m
        a = (a - c) & m; a ^= rot(c, 4); c = (c + b) & m  # noqa: E702
        b = (b - a) & m; b ^= rot(a, 6); a = (a + c) & m  # noqa: E702
        c = (c - b) & m; c ^= rot(b, 8); b = (b + a) & m  # noqa: E702
        a = (a - c) & m; a ^= rot(c, 16); c = (c + b) & m  # noqa: E702
        b = (b - a) & m; b ^= rot(a, 19); a = (a + c) & m  # noqa: E702
        c = (c - b) & m; c ^= rot(b, 4); b = (b + a) & m  # noqa: E702
        i += 12
    tail = data[i:]
    if not tail:
        return c
    tail = tail + b"\0" * (12 - len(tail))
    a = (a + int.from_bytes(tail[0:4], "little")) & m
    b = (b + int.from_bytes(tail[4:8], "little")) & m
    c = (c + int.from_bytes(tail[8:12], "little")) & m
    c ^= b; c = (c - rot(b, 14)) & m  # noqa: E702
    a ^= c; a = (a - rot(c, 11)) & m  # noqa: E702
    b ^= a; b = (b - rot(a, 25)) & m  # noqa: E702
    c ^= b; c = (c - rot(b, 16)) & m  # noqa: E702
    a ^= c; a = (a - rot(c, 4)) & m  # noqa: E702
    b ^= a; b = (b - rot(a, 14)) & m  # noqa: E702
    c ^= b; c = (c - rot(b, 24)) & m  # noqa: E702
    return c


def clear_status_flags(path: str | os.PathLike) -> bool:
    """Clear the "open for (SWMR) write" flags a killed writer left in the file's superblock.

    A SWMR reader (:func:`open_run`) does not need this, but tools that open HDF5 files the
    ordinary way (ParaView via the XDMF file, ``h5ls``, HDFView) refuse a file whose writer died
    ("file is already open for write").  This does what ``h5clear -s`` does: it zeroes the
    consistency flags of the version 2/3 superblock and rewrites its checksum, after checking
    that the stored checksum is the one it computes.  Only use it on a file that no process is
    writing.  Returns True if flags were cleared, False if none were set.
    """
    with open(path, "r+b") as fh:
        size = fh.seek(0, os.SEEK_END)
        base = 0
        while base < size:  # the superblock is at 0, 512, 1024, 2048, ... (after a user block)
            fh.seek(base)
            if fh.read(8) == _HDF5_SIGNATURE:
                break
            base = 512 if base == 0 else 2 * base
        else:
            raise ValueError(f"{path}: no HDF5 superblock found")
        fh.seek(base)
        head = fh.read(12)
        version, size_of_offsets = head[8], head[9]
        if version < 2:
            return False  # version 0/1 superblocks have no status flags
        n = 12 + 4 * size_of_offsets
        fh.seek(base)
        block = bytearray(fh.read(n + 4))
        stored = int.from_bytes(block[n:n + 4], "little")
        if _lookup3(bytes(block[:n])) != stored:
            raise ValueError(f"{path}: superblock checksum mismatch; not modifying the file")
        if block[11] == 0:
            return False
        block[11] = 0
        block[n:n + 4] = _lookup3(bytes(block[:n])).to_bytes(4, "little")
        fh.seek(base)
        fh.write(block)
        fh.flush()
        os.fsync(fh.fileno())
    return True
