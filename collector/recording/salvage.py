"""Every intact record of an MCAP file, however it is damaged: what recovery copies from.

The official readers stop at the first record they cannot read. `salvage` reads the file
record by record from its start and steps over what is damaged instead:

- a chunk that is cut off, fails its CRC, does not decompress or does not parse to exactly
  its length is skipped whole; chunks are independent, so every other chunk is kept;
- any other record must parse to exactly its length too, and a cut-off record, an unknown
  opcode or a record that does not parse means its length cannot be trusted: from the byte
  after its start the scan looks for the next offset that holds a whole chunk whose CRC
  matches, or a metadata record named by the contract, and goes on from there (after a
  damaged chunk as well, since its length may be what is damaged).

Schemas and channels come from the chunks that define them; where such a chunk is lost, the
copies that a finished file repeats in its summary fill in when the footer's CRC vouches for
them, and are kept apart as unverified when it does not. Metadata records carry no CRC: a
damaged one that still parses is taken as it reads (recovery verifies what it writes).
"""

from __future__ import annotations

import mmap
import re
import struct
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, TypeVar

from mcap.data_stream import ReadDataStream
from mcap.opcode import Opcode
from mcap.records import (
    Attachment,
    AttachmentIndex,
    Channel,
    ChunkIndex,
    DataEnd,
    Footer,
    Header,
    Message,
    MessageIndex,
    Metadata,
    MetadataIndex,
    Schema,
    Statistics,
    SummaryOffset,
)
from mcap.stream_reader import breakup_chunk
from mcap.writer import MCAP0_MAGIC

from collector.recording import contract
from collector.recording.integrity import (
    CHUNK_READ_ERRORS,
    FooterFields,
    parse_exact,
    read_chunk,
    read_error_text,
    read_footer,
    summary_crc_matches,
)
from collector.recording.types import RecordingError

_RECORD_PREFIX = struct.Struct("<BQ")  # opcode, length of the record's body
_CUT_OFF = "cut off by the end of the file"
_CHUNK_FIELDS = struct.Struct("<QQQII")  # start, end time, size, CRC, compression length
_SYNC_OPCODES = re.compile(b"[%c%c]" % (Opcode.CHUNK, Opcode.METADATA))  # either byte

_Definition = TypeVar("_Definition", Schema, Channel)
_DEFINITION_OPCODES = {Schema: Opcode.SCHEMA, Channel: Opcode.CHANNEL}

_SKIPPED_RECORDS: dict[int, Callable[[ReadDataStream], Any]] = {
    Opcode.MESSAGE_INDEX: MessageIndex.read,
    Opcode.DATA_END: DataEnd.read,
    Opcode.STATISTICS: Statistics.read,
    Opcode.CHUNK_INDEX: ChunkIndex.read,
    Opcode.METADATA_INDEX: MetadataIndex.read,
    Opcode.SUMMARY_OFFSET: SummaryOffset.read,
    Opcode.ATTACHMENT: Attachment.read,
    Opcode.ATTACHMENT_INDEX: AttachmentIndex.read,
}
"""Records recovery has no use for: each is parsed (to check its length) and passed over."""


@dataclass(frozen=True)
class DamagedRegion:
    """Bytes the scan could not use."""

    start_offset: int
    end_offset: int  # exclusive: where the scan went on, or the end of the file
    problem: str  # one line: why the record at start_offset was not used
    cut_off: bool  # the record runs past the end of the file


@dataclass
class Salvage:
    """What `salvage` found in one file."""

    file_size: int
    header: Header | None = None
    # Definitions a CRC vouches for: those of intact chunks, and of a summary whose CRC
    # matches where no chunk gives them.
    schemas: dict[int, Schema] = field(default_factory=dict)
    channels: dict[int, Channel] = field(default_factory=dict)
    # Definitions met outside chunks and not vouched for (a summary that fails its CRC).
    unverified_schemas: dict[int, Schema] = field(default_factory=dict)
    unverified_channels: dict[int, Channel] = field(default_factory=dict)
    metadata: dict[str, dict[str, str]] = field(default_factory=dict)
    chunk_messages: list[list[Message]] = field(default_factory=list)  # per intact chunk
    damaged: list[DamagedRegion] = field(default_factory=list)

    @property
    def only_cut_off(self) -> bool:
        """Whether the only damage is a record cut off by the end of the file, as a crash
        leaves it."""
        return all(
            region.cut_off and region.end_offset == self.file_size for region in self.damaged
        )


def add_definition(channels: dict[int, Channel], channel: Channel) -> bool:
    """Add `channel` unless its id or its topic is defined already; return whether it was."""
    if channel.id in channels or any(c.topic == channel.topic for c in channels.values()):
        return False
    channels[channel.id] = channel
    return True


def salvage(path: Path) -> Salvage:
    """Scan `path`; a file without the MCAP magic bytes is a RecordingError."""
    with open(path, "rb") as file:
        if file.read(len(MCAP0_MAGIC)) != MCAP0_MAGIC:
            raise RecordingError(path, "not an MCAP file (bad magic bytes)")
        footer = read_footer(file)
        if footer is not None and not (footer.summary_crc and summary_crc_matches(file, footer)):
            footer = None  # no summary to trust: its definitions are taken as the scan meets them
        with mmap.mmap(file.fileno(), 0, access=mmap.ACCESS_READ) as data:
            return _Scan(data, footer).run()


class _Scan:
    def __init__(self, data: mmap.mmap, verified_footer: FooterFields | None) -> None:
        self.data = data
        self.result = Salvage(file_size=len(data))
        self.verified_footer = verified_footer

    def run(self) -> Salvage:
        """Scan the file; then fill in the definitions no intact chunk gave from the summary
        that its footer's CRC vouches for."""
        offset = len(MCAP0_MAGIC)
        while offset < len(self.data):
            offset = self.step(offset)
        result = self.result
        for schema in self.verified_summary_records(Schema):
            result.schemas.setdefault(schema.id, schema)
        for channel in self.verified_summary_records(Channel):
            add_definition(result.channels, channel)
        return result

    def verified_summary_records(self, kind: type[_Definition]) -> list[_Definition]:
        """The records of type `kind` (Schema or Channel) of the CRC-checked summary."""
        footer = self.verified_footer
        if footer is None or footer.summary_start == 0:
            return []
        records = []
        offset = footer.summary_start
        try:
            while offset < footer.offset:
                opcode, length = _RECORD_PREFIX.unpack_from(self.data, offset)
                body_start = offset + _RECORD_PREFIX.size
                if opcode == _DEFINITION_OPCODES[kind]:
                    records.append(
                        parse_exact(kind.read, self.data[body_start : body_start + length])
                    )
                offset = body_start + length
        except CHUNK_READ_ERRORS:  # a CRC that matches records written wrongly
            return []
        return records

    def step(self, offset: int) -> int:
        """Take the record at `offset`; return the offset to go on from."""
        if offset + _RECORD_PREFIX.size > len(self.data):
            return self.damaged(offset, _CUT_OFF, cut_off=True)
        opcode, length = _RECORD_PREFIX.unpack_from(self.data, offset)
        end = offset + _RECORD_PREFIX.size + length
        if end > len(self.data):
            return self.damaged(offset, _CUT_OFF, cut_off=True)
        body = self.data[offset + _RECORD_PREFIX.size : end]
        try:
            problem = self.take(opcode, body, first=offset == len(MCAP0_MAGIC))
        except CHUNK_READ_ERRORS as error:  # `take` raises only for the opcodes it knows
            problem = f"{Opcode(opcode).name.lower()}: {read_error_text(error)}"
        if problem is not None:
            return self.damaged(offset, problem)
        return len(self.data) if opcode == Opcode.FOOTER else end

    def take(self, opcode: int, body: bytes, first: bool) -> str | None:
        """Use one record; return why it cannot be used, or raise a read error."""
        result = self.result
        if opcode == Opcode.CHUNK:
            chunk_records = breakup_chunk(read_chunk(body))
            for record in chunk_records:
                if isinstance(record, Schema):
                    result.schemas.setdefault(record.id, record)
                elif isinstance(record, Channel):
                    result.channels.setdefault(record.id, record)
            result.chunk_messages.append([r for r in chunk_records if isinstance(r, Message)])
        elif opcode == Opcode.METADATA:
            metadata = parse_exact(Metadata.read, body)
            result.metadata[metadata.name] = metadata.metadata
        elif opcode == Opcode.HEADER and first:
            result.header = parse_exact(Header.read, body)
        elif opcode == Opcode.SCHEMA:
            schema = parse_exact(Schema.read, body)
            result.unverified_schemas.setdefault(schema.id, schema)
        elif opcode == Opcode.CHANNEL:
            channel = parse_exact(Channel.read, body)
            result.unverified_channels.setdefault(channel.id, channel)
        elif opcode == Opcode.FOOTER:
            parse_exact(Footer.read, body)
        elif opcode in _SKIPPED_RECORDS:
            parse_exact(_SKIPPED_RECORDS[opcode], body)
        else:
            return f"unexpected record (opcode {opcode:#04x})"
        return None

    def damaged(self, offset: int, problem: str, cut_off: bool = False) -> int:
        """Note the damage at `offset` and return the next offset to go on from."""
        resume = self.next_sync_point(offset + 1)
        self.result.damaged.append(DamagedRegion(offset, resume, problem, cut_off))
        return resume

    def next_sync_point(self, start: int) -> int:
        for match in _SYNC_OPCODES.finditer(self.data, start):
            if self.is_sync_point(match.start()):
                return match.start()
        return len(self.data)

    def is_sync_point(self, offset: int) -> bool:
        """Whether a whole chunk with a matching (non-zero) CRC, or a contract metadata
        record, starts at `offset`; the cheap checks of lengths come first."""
        data = self.data
        if offset + _RECORD_PREFIX.size > len(data):
            return False
        opcode, length = _RECORD_PREFIX.unpack_from(data, offset)
        body_start = offset + _RECORD_PREFIX.size
        if body_start + length > len(data):
            return False
        if opcode == Opcode.CHUNK:
            if length < _CHUNK_FIELDS.size + 8:
                return False
            *_, crc, compression_length = _CHUNK_FIELDS.unpack_from(data, body_start)
            records_at = body_start + _CHUNK_FIELDS.size + compression_length
            if crc == 0 or records_at + 8 > body_start + length:
                return False
            (records_length,) = struct.unpack_from("<Q", data, records_at)
            if records_at + 8 + records_length != body_start + length:
                return False
        body = data[body_start : body_start + length]
        try:
            if opcode == Opcode.CHUNK:
                read_chunk(body)
                return True
            return parse_exact(Metadata.read, body).name in contract.METADATA_NAMES
        except CHUNK_READ_ERRORS:
            return False
