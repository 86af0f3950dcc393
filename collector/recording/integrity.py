"""Whether the parts of a recording are as they were written: the CRCs of the summary and of
every chunk.

Opening a recording reads only its summary, which the footer's CRC covers (`read_footer`,
`summary_crc_matches`), and the message indexes, so a damaged chunk (a flipped bit, a bad
sector, a bad copy) shows only when a frame in it is read. `damaged_chunks` reads every chunk
the summary lists, decompresses it and compares it with its CRC: it reads the whole file once,
at the speed of reading the file (`Recording.check_chunks`).
"""

from __future__ import annotations

import io
import struct
import zlib
from collections.abc import Callable, Iterable
from dataclasses import dataclass
from pathlib import Path
from typing import IO, TypeVar

import zstandard
from mcap.data_stream import ReadDataStream
from mcap.exceptions import McapError
from mcap.opcode import Opcode
from mcap.records import Chunk, ChunkIndex
from mcap.stream_reader import CRCValidationError, get_chunk_data_stream
from mcap.writer import MCAP0_MAGIC

from collector.recording.frame_ranges import FrameRange, format_ranges

_Record = TypeVar("_Record")
_RECORD_PREFIX = struct.Struct("<BQ")  # opcode, length of the record's body
_FOOTER = struct.Struct("<BQQQI")  # opcode, length, summary start, summary offset start, CRC
_FOOTER_CRC_OFFSET = _FOOTER.size - 4  # the CRC covers the summary and the footer up to it
MAX_CHUNK_BYTES = 1 << 30
"""A chunk holds about `contract.CHUNK_SIZE_BYTES` of records (more when one frame's messages
are larger); a compressed chunk that says it decompresses to more is damaged, and decompressing
it could exhaust memory."""
CHUNK_READ_ERRORS = (
    McapError,
    ValueError,
    struct.error,
    OverflowError,
    EOFError,
    zstandard.ZstdError,
    RuntimeError,
)
"""What reading a damaged record raises: mcap errors (a cut-off read, an unknown compression),
CRC mismatches and undecodable strings (ValueError), short fields (struct.error), lengths past
any buffer (OverflowError), and the zstd and lz4 (RuntimeError) errors of data that does not
decompress."""


@dataclass(frozen=True)
class DamagedChunk:
    """A chunk that does not read back as written."""

    offset: int  # of the chunk record in the file, bytes
    problem: str  # one line
    message_start_time_ns: int  # the first and last log time of its messages, as its chunk
    message_end_time_ns: int  # index (in the CRC-checked summary) lists them


@dataclass(frozen=True)
class ChunkCheck:
    """The chunk CRC check of one recording."""

    path: Path
    chunk_count: int
    damaged: tuple[DamagedChunk, ...]
    damaged_frames: tuple[FrameRange, ...]  # frames with a message in a damaged chunk

    @property
    def ok(self) -> bool:
        return not self.damaged

    def describe(self) -> str:
        """One line: `every chunk's CRC matches (12 chunks)`, or what is damaged."""
        if self.ok:
            return f"every chunk's CRC matches ({self.chunk_count} chunks)"
        first = self.damaged[0]
        frames = format_ranges(self.damaged_frames) or "none"
        return (
            f"damaged: {len(self.damaged)} of {self.chunk_count} chunks unreadable "
            f"(at byte {first.offset}: {first.problem}), frames {frames}"
        )


@dataclass(frozen=True)
class FooterFields:
    """The footer record at the end of a finished MCAP file."""

    offset: int  # of the footer record
    summary_start: int  # 0 when the file has no summary section
    summary_crc: int  # of the summary section and the footer up to this field; 0 when none


def read_footer(stream: IO[bytes]) -> FooterFields | None:
    """The footer of the file `stream` reads, or None when it does not end in a footer and
    the MCAP magic bytes."""
    offset = stream.seek(0, io.SEEK_END) - _FOOTER.size - len(MCAP0_MAGIC)
    if offset < len(MCAP0_MAGIC):
        return None
    stream.seek(offset)
    tail = stream.read(_FOOTER.size + len(MCAP0_MAGIC))
    opcode, length, summary_start, _, summary_crc = _FOOTER.unpack_from(tail)
    if (
        opcode != Opcode.FOOTER
        or length != _FOOTER.size - _RECORD_PREFIX.size
        or tail[_FOOTER.size :] != MCAP0_MAGIC
    ):
        return None
    return FooterFields(offset, summary_start, summary_crc)


def summary_crc_matches(stream: IO[bytes], footer: FooterFields) -> bool:
    """Whether the summary section and the footer match the footer's CRC (a CRC of 0 says
    the writer computed none, and matches)."""
    if footer.summary_crc == 0:
        return True
    start = footer.summary_start or footer.offset
    if not len(MCAP0_MAGIC) <= start <= footer.offset:
        return False
    stream.seek(start)
    covered = stream.read(footer.offset + _FOOTER_CRC_OFFSET - start)
    return zlib.crc32(covered) == footer.summary_crc


def damaged_chunks(
    stream: IO[bytes], chunk_indexes: Iterable[ChunkIndex]
) -> tuple[DamagedChunk, ...]:
    """Read each chunk `chunk_indexes` lists from `stream` and return those that are damaged."""
    damaged = []
    for chunk_index in chunk_indexes:
        stream.seek(chunk_index.chunk_start_offset)
        problem = chunk_problem(stream.read(chunk_index.chunk_length), chunk_index.chunk_length)
        if problem is not None:
            damaged.append(
                DamagedChunk(
                    chunk_index.chunk_start_offset,
                    problem,
                    chunk_index.message_start_time,
                    chunk_index.message_end_time,
                )
            )
    return tuple(damaged)


def chunk_problem(record: bytes, expected_length: int) -> str | None:
    """Why the bytes of one chunk record (opcode and length included) are not an intact
    chunk of `expected_length` bytes; None when they are."""
    if expected_length < _RECORD_PREFIX.size:
        return f"the chunk index gives an impossible length of {expected_length} bytes"
    if len(record) < expected_length:
        return "cut off by the end of the file"
    opcode, length = _RECORD_PREFIX.unpack_from(record)
    if opcode != Opcode.CHUNK:
        return f"no chunk at this offset (opcode {opcode:#04x})"
    if length != expected_length - _RECORD_PREFIX.size:
        return "the chunk's length disagrees with its index"
    try:
        read_chunk(record[_RECORD_PREFIX.size :])
    except CHUNK_READ_ERRORS as error:
        return read_error_text(error)
    return None


def read_chunk(body: bytes) -> Chunk:
    """The chunk whose record body is `body`, once its data decompresses and matches its CRC
    (a CRC of 0 says the writer computed none); one of CHUNK_READ_ERRORS otherwise."""
    chunk = parse_exact(Chunk.read, body)
    if chunk.compression and chunk.uncompressed_size > MAX_CHUNK_BYTES:
        raise ValueError(f"a chunk of {chunk.uncompressed_size} bytes uncompressed is implausible")
    get_chunk_data_stream(chunk, validate_crc=True)
    return chunk


def parse_exact(read: Callable[[ReadDataStream], _Record], body: bytes) -> _Record:
    """Parse a record body with the mcap record class method `read`, which must use exactly
    all of `body` (a damaged length shows as a short or long body)."""
    stream = ReadDataStream(io.BytesIO(body))
    record = read(stream)
    if stream.count != len(body):
        raise ValueError(f"{len(body) - stream.count} bytes left over in a {len(body)}-byte record")
    return record


def read_error_text(error: BaseException) -> str:
    """One line for what reading a damaged record raised."""
    if isinstance(error, CRCValidationError):
        return "CRC mismatch"
    return f"unreadable ({type(error).__name__}: {error})".replace("\n", " ")
