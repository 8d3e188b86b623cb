"""Compression of the stored result blobs (trajectory, pose): zlib, or zstd with a dictionary, and the
significant digits each model's numbers are stored with.

A blob is a few kilobytes of JSON numbers, too small for a compressor to learn its structure on its
own. A zstd dictionary trained on one model's blobs of a shipped database gives it that structure:
the reduced-order blobs shrink by about 28 % against zlib level 9, the OP3 ones by about 19 %.
Every zstd frame names its dictionary's id, and a zlib stream is told apart by its first bytes, so
blobs of both kinds can share a table, and a database written before dictionaries still reads.
"""

from __future__ import annotations

import zlib
from collections.abc import Callable, Sequence
from typing import Any

import numpy as np
import zstandard

DICTIONARY_BYTES = 32768
"""Dictionary size: 110 kB saved the reduced-order blobs 3 % more and cost the OP3 ones 1 %."""
MIN_SAMPLES = 100
"""Fewer blobs than this of a model are not worth a dictionary of their own."""
LEVEL = 19
_ZSTD_MAGIC = b"\x28\xb5\x2f\xfd"


def train(samples: Sequence[bytes]) -> zstandard.ZstdCompressionDict | None:
    """A dictionary for blobs like `samples` (uncompressed), or None for too few of them."""
    if len(samples) < MIN_SAMPLES:
        return None
    return _prepared(zstandard.train_dictionary(DICTIONARY_BYTES, list(samples)))


def load(data: bytes) -> zstandard.ZstdCompressionDict:
    """A stored dictionary, ready to encode and decode with."""
    return _prepared(zstandard.ZstdCompressionDict(data))


def _prepared(dictionary: zstandard.ZstdCompressionDict) -> zstandard.ZstdCompressionDict:
    # Digested once for the compression level: otherwise every blob's compressor digests it again,
    # which took two thirds of each encode (2.7 ms against 0.9 ms).
    dictionary.precompute_compress(level=LEVEL)
    return dictionary


def encode(payload: bytes, dictionary: zstandard.ZstdCompressionDict | None = None) -> bytes:
    """`payload` compressed: zstd with `dictionary`, or zlib without one."""
    if dictionary is None:
        return zlib.compress(payload, 9)
    return zstandard.ZstdCompressor(level=LEVEL, dict_data=dictionary).compress(payload)


def dictionary_id(blob: bytes) -> int | None:
    """The id of the dictionary a blob was compressed with (None for zlib or no dictionary)."""
    if not blob.startswith(_ZSTD_MAGIC):
        return None
    return zstandard.get_frame_parameters(blob).dict_id or None


def decode(blob: bytes, dictionary: Callable[[int], zstandard.ZstdCompressionDict]) -> bytes:
    """The payload of `blob`; `dictionary(id)` gives a dictionary by its id (keep and reuse them:
    a dictionary object holds its digested form)."""
    if not blob.startswith(_ZSTD_MAGIC):
        return zlib.decompress(blob)
    ident = dictionary_id(blob)
    return zstandard.ZstdDecompressor(dict_data=None if ident is None else dictionary(ident)).decompress(blob)


# Significant digits of the numbers in a stored trajectory (the objective, limits and momenta keep full
# precision in their columns). The ~22,000 reduced-order solves are animated, never plotted joint by
# joint: 3 digits keep the shipped file near its 50 MB budget. The few OP3 and lifting solves are
# plotted over time, where 3 digits would show as steps.
DIGITS = {"reduced": 3}
DEFAULT_DIGITS = 4


def digits(model: str) -> int:
    """The significant digits of `model`'s stored trajectories."""
    return DIGITS.get(model, DEFAULT_DIGITS)


EXACT = ("warm_start",)
"""Top-level keys of a result kept at full precision: an OP3 result's decision vector (about 100
numbers) is its motion, and rounded to 4 digits the motion it gave left its limits at the end of the
horizon (11.6 % of the hexagon, measured) and put legs out of reach near a straight knee."""


def stored_form(extra: dict, model: str) -> dict:
    """A result's blob fields as stored: rounded to `model`'s digits, except the EXACT keys."""
    return {k: v if k in EXACT else significant(v, digits(model)) for k, v in extra.items()}


def significant(obj: Any, digits: int) -> Any:
    """`obj` with every float array rounded to `digits` significant digits (as numpy arrays)."""
    if isinstance(obj, dict):
        return {k: significant(v, digits) for k, v in obj.items()}
    if isinstance(obj, (list, tuple)) and obj:
        first = obj[0][0] if isinstance(obj[0], (list, tuple)) and obj[0] else obj[0]
        if isinstance(first, float):
            try:
                a = np.asarray(obj, dtype=float)
            except ValueError:  # ragged: round its rows one by one
                return [significant(v, digits) for v in obj]
            with np.errstate(divide="ignore", invalid="ignore"):
                exponent = np.floor(np.log10(np.abs(a)))
            scale = 10.0 ** (digits - 1 - np.where(np.isfinite(exponent), exponent, 0))
            return np.round(a * scale) / scale
        return [significant(v, digits) for v in obj]
    return obj
