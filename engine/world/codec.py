"""Compact block encoding: quantized heights, octahedral normals, delta filters, zlib.

Two codecs, chosen per store (header `codec`):

* ``"q16"`` (default): height as uint16 quantized per block with offset `hmin` and step
  `hstep = (hmax - hmin) / 65535`, so the height error is at most `hstep / 2` (plus float32
  rounding); normals octahedral-encoded into 2 x uint8 (angular error under 1 degree).
* ``"f32"``: height as float32, bit exact; normals octahedral 2 x uint16 (error ~0.005 degree).

Material is uint8 in both. Each plane goes through a 2-D delta filter (integer wraparound, so
it is exactly invertible), wide planes are split into byte planes, and the lot is deflated with
zlib. A blob starts with a fixed header that repeats the block id, so a blob stored under the
wrong id is caught too. The checksum (crc32 of the whole blob) is kept by the store beside it.
"""

from __future__ import annotations

import math
import struct
import zlib

import numpy as np

from .block import BlockData, value_problem

__all__ = [
    "CODECS",
    "DEFAULT_CODEC",
    "BlobError",
    "encode_block",
    "decode_block",
    "oct_encode",
    "oct_decode",
    "checksum",
]

CODECS = {"q16": 1, "f32": 2}
DEFAULT_CODEC = "q16"
_MAGIC = b"TBK1"
_HEAD = struct.Struct("<4sBBHiidd")  # magic, codec id, zlib level, n, bx, bz, hmin, hstep
_ZLIB_LEVEL = 4  # measured: level 6 is 3.7x slower for 9% smaller blobs


class BlobError(ValueError):
    """A blob could not be decoded (bad magic, size, id or payload)."""


def checksum(blob: bytes) -> int:
    """crc32 of a blob, as the store keeps it."""
    return zlib.crc32(blob)


def _delta2(a: np.ndarray) -> np.ndarray:
    """Mixed second difference along both axes (wraps: exact for unsigned ints)."""
    d = np.diff(a, axis=0, prepend=np.zeros((1, a.shape[1]), a.dtype))
    return np.diff(d, axis=1, prepend=np.zeros((a.shape[0], 1), a.dtype))


def _undelta2(d: np.ndarray) -> np.ndarray:
    """Inverse of `_delta2` (cumulative sums in the same unsigned type)."""
    return np.cumsum(np.cumsum(d, axis=0, dtype=d.dtype), axis=1, dtype=d.dtype)


def _planes(a: np.ndarray) -> bytes:
    """Split a 2-D unsigned array into byte planes (high-entropy bytes kept apart)."""
    n = a.dtype.itemsize
    if n == 1:
        return a.tobytes()
    return np.ascontiguousarray(a.view(np.uint8).reshape(*a.shape, n).transpose(2, 0, 1)).tobytes()


def _unplanes(buf: memoryview, shape: tuple[int, int], dtype: type) -> np.ndarray:
    """Inverse of `_planes`."""
    n = np.dtype(dtype).itemsize
    raw = np.frombuffer(buf, np.uint8, count=n * shape[0] * shape[1])
    if n == 1:
        return raw.reshape(shape).copy()
    return np.ascontiguousarray(raw.reshape(n, *shape).transpose(1, 2, 0)).view(dtype)[..., 0]


def oct_encode(normal: np.ndarray, bits: int) -> tuple[np.ndarray, np.ndarray]:
    """Octahedral encoding of unit normals (y up) into two unsigned `bits`-bit planes."""
    x, y, z = normal[..., 0], normal[..., 1], normal[..., 2]
    s = np.abs(x) + np.abs(y) + np.abs(z)
    s = np.where(s > 0, s, 1.0)
    px, pz = x / s, z / s
    low = y < 0
    if np.any(low):
        fx = (1.0 - np.abs(pz)) * np.where(px >= 0, 1.0, -1.0)
        fz = (1.0 - np.abs(px)) * np.where(pz >= 0, 1.0, -1.0)
        px, pz = np.where(low, fx, px), np.where(low, fz, pz)
    top = (1 << bits) - 1
    dt = np.uint8 if bits == 8 else np.uint16
    u = np.rint((np.clip(px, -1, 1) * 0.5 + 0.5) * top).astype(dt)
    v = np.rint((np.clip(pz, -1, 1) * 0.5 + 0.5) * top).astype(dt)
    return u, v


def oct_decode(u: np.ndarray, v: np.ndarray, bits: int) -> np.ndarray:
    """Inverse of `oct_encode`: float32 unit normals `[..., 3]`."""
    top = np.float32((1 << bits) - 1)
    x = u.astype(np.float32) * (2 / top) - 1
    z = v.astype(np.float32) * (2 / top) - 1
    y = 1 - np.abs(x) - np.abs(z)
    low = y < 0
    if np.any(low):
        fx = (1 - np.abs(z)) * np.where(x >= 0, 1, -1)
        fz = (1 - np.abs(x)) * np.where(z >= 0, 1, -1)
        x, z = np.where(low, fx, x).astype(np.float32), np.where(low, fz, z).astype(np.float32)
    inv = 1 / np.sqrt(x * x + y * y + z * z)  # norm over a length-3 last axis is 5x slower
    out = np.empty((*x.shape, 3), np.float32)
    np.multiply(x, inv, out=out[..., 0])
    np.multiply(y, inv, out=out[..., 1])
    np.multiply(z, inv, out=out[..., 2])
    return out


def _normal_problem(normal: np.ndarray) -> str | None:
    """What the octahedral encoding cannot store faithfully: a normal that is not finite
    (its bits would depend on the CPU) or has no direction. Whatever it stores decodes as a
    unit normal, so a stored block's normals are never out of range."""
    n = normal.reshape(-1, 3)
    length = np.sqrt(np.einsum("ij,ij->i", n, n))
    bad = ~(np.isfinite(n).all(axis=1) & (length > 1e-6))
    if not bad.any():
        return None
    i = int(np.argmax(bad))
    return f"normal {i} ({', '.join(f'{v:.3g}' for v in n[i])}) has no direction"


def encode_block(block: BlockData, codec: str = DEFAULT_CODEC, level: int = _ZLIB_LEVEL) -> bytes:
    """Encode one block into a self-describing compressed blob."""
    n = block.size
    h = block.height
    why = value_problem(block, normals=False) or _normal_problem(block.normal)
    if why is not None:
        raise BlobError(f"block {block.id}: {why}; refusing to store it")
    if codec == "q16":
        hmin = float(h.min())
        span = float(h.max()) - hmin
        hstep = span / 65535.0 if span > 0 else 1.0
        q = np.rint((h.astype(np.float64) - hmin) / hstep).astype(np.uint16)
        bits = 8
    elif codec == "f32":
        hmin, hstep = 0.0, 0.0
        q = np.ascontiguousarray(h, np.float32).view(np.uint32)
        bits = 16
    else:
        raise ValueError(f"unknown codec {codec!r}; known: {sorted(CODECS)}")
    u, v = oct_encode(block.normal, bits)
    mat = np.ascontiguousarray(block.material, np.uint8)
    mat_d = np.diff(mat, axis=1, prepend=np.zeros((n, 1), np.uint8))
    payload = b"".join(
        [_planes(_delta2(q)), _planes(_delta2(u)), _planes(_delta2(v)), mat_d.tobytes()]
    )
    head = _HEAD.pack(_MAGIC, CODECS[codec], level, n, block.bx, block.bz, hmin, hstep)
    return head + zlib.compress(payload, level)


def _inflate(data: bytes, limit: int) -> bytes:
    """zlib-inflate at most `limit` bytes: a blob that inflates further is refused, not expanded."""
    d = zlib.decompressobj()
    try:
        out = d.decompress(data, limit)
    except zlib.error as exc:
        raise BlobError(f"payload does not inflate ({exc})") from exc
    if d.unconsumed_tail:
        raise BlobError(f"payload inflates past the {limit} bytes a block holds")
    if not d.eof:
        raise BlobError("payload is truncated (incomplete zlib stream)")
    return out


def decode_block(blob: bytes, expect: tuple[int, int] | None = None,
                 expect_size: int | None = None) -> BlockData:
    """Decode a blob from `encode_block`; raise `BlobError` when anything does not fit.

    `expect_size` (the store's block size) is checked before inflating, so the
    inflated size is bounded by what one block can hold.
    """
    if len(blob) < _HEAD.size:
        raise BlobError(f"blob of {len(blob)} bytes is shorter than its header")
    magic, cid, _level, n, bx, bz, hmin, hstep = _HEAD.unpack_from(blob)
    if magic != _MAGIC:
        raise BlobError(f"bad magic {magic!r}")
    if expect is not None and (bx, bz) != tuple(expect):
        raise BlobError(f"blob says it is block {(bx, bz)}")
    if expect_size is not None and n != expect_size:
        raise BlobError(f"blob says it is {n}x{n} vertices, the store's blocks are "
                        f"{expect_size}x{expect_size}")
    if n < 1:
        raise BlobError("blob says it holds 0 vertices")
    if not (math.isfinite(hmin) and math.isfinite(hstep)):
        raise BlobError(f"non-finite quantization (hmin {hmin}, hstep {hstep})")
    nn = n * n
    hdt: type[np.unsignedinteger]
    ndt: type[np.unsignedinteger]
    if cid == CODECS["q16"]:
        hdt, ndt, bits = np.uint16, np.uint8, 8
    elif cid == CODECS["f32"]:
        hdt, ndt, bits = np.uint32, np.uint16, 16
    else:
        raise BlobError(f"unknown codec id {cid}")
    hs, ns = np.dtype(hdt).itemsize * nn, np.dtype(ndt).itemsize * nn
    raw = memoryview(_inflate(blob[_HEAD.size :], hs + 2 * ns + nn))
    if len(raw) != hs + 2 * ns + nn:
        raise BlobError(f"payload has {len(raw)} bytes, expected {hs + 2 * ns + nn}")
    q = _undelta2(_unplanes(raw[:hs], (n, n), hdt))
    u = _undelta2(_unplanes(raw[hs : hs + ns], (n, n), ndt))
    v = _undelta2(_unplanes(raw[hs + ns : hs + 2 * ns], (n, n), ndt))
    mat = np.cumsum(
        np.frombuffer(raw[hs + 2 * ns :], np.uint8).reshape(n, n), axis=1, dtype=np.uint8
    )
    if cid == CODECS["q16"]:
        with np.errstate(over="ignore"):  # a damaged hstep overflows; caught just below
            height = (hmin + q.astype(np.float64) * hstep).astype(np.float32)
    else:
        height = q.view(np.float32)
    if not np.isfinite(height).all():
        raise BlobError("heights are not finite")
    return BlockData(bx, bz, height, oct_decode(u, v, bits), mat)
