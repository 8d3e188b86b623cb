"""Compression of the stored result blobs (trajectory, pose): zlib, or zstd with a dictionary.

A blob is a few kilobytes of JSON numbers, too small for a compressor to learn its structure on its
own. A zstd dictionary trained on one model's blobs of a shipped database gives it that structure:
the reduced-order blobs shrink by about 28 % against zlib level 9, the OP3 ones by about 19 %.
Every zstd frame names its dictionary's id, and a zlib stream is told apart by its first bytes, so
blobs of both kinds can share a table, and a database written before dictionaries still reads.
"""

from __future__ import annotations

import zlib
from collections.abc import Callable, Sequence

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
