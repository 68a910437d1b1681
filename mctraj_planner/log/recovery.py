# Copyright 2026 The mctraj_planner authors.
# SPDX-License-Identifier: Apache-2.0
"""
Scan an MCAP file record by record, closed or not, intact or not.

The records are parsed by the ``mcap`` package itself (``mcap.stream_reader``
reads one record, ``breakup_chunk`` decompresses a chunk and checks its CRC,
``mcap.records`` are the results). What the library lacks, and this module
adds, is the loop that goes on after damage:

- a record cut off by the end of the file (the writer was killed) ends the
  scan;
- a chunk that fails its CRC or does not decompress is skipped, its messages
  counted as lost;
- after bytes that are not a record, the scan resynchronises on the next
  intact, CRC-checked chunk.

:func:`scan` returns a :class:`Scan` with the schemas, channels, messages and
metadata found, in file order, and the problems met.
"""

import dataclasses
import io
import struct

from mcap.exceptions import McapError
from mcap.opcode import Opcode
from mcap.records import Channel
from mcap.records import Chunk
from mcap.records import Footer
from mcap.records import Header
from mcap.records import Message
from mcap.records import Metadata
from mcap.records import Schema
from mcap.stream_reader import breakup_chunk
from mcap.stream_reader import CRCValidationError
from mcap.stream_reader import StreamReader

MAGIC = b'\x89MCAP0\r\n'
_RECORD_HEAD = struct.Struct('<BQ')
_OPCODES = {int(op): op.name.lower().replace('_', ' ') for op in Opcode}
# The smallest chunk record body: six fixed fields and an empty compression string.
_MIN_CHUNK = 8 + 8 + 8 + 4 + 4 + 8


@dataclasses.dataclass
class Scan:
    """
    What one pass over a file found.

    Attributes
    ----------
    schemas : dict
        Schema id -> ``mcap.records.Schema``.
    channels : dict
        Channel id -> ``mcap.records.Channel``.
    messages : list of mcap.records.Message
        In file order.
    metadata : list of mcap.records.Metadata
        In file order.
    header : mcap.records.Header or None
    closed : bool
        The file ends with its footer and the closing magic.
    problems : list of str
        What could not be read, one line each.
    lost_chunks : int
        Chunks skipped for a failed CRC or bad compressed data.

    """

    schemas: dict = dataclasses.field(default_factory=dict)
    channels: dict = dataclasses.field(default_factory=dict)
    messages: list = dataclasses.field(default_factory=list)
    metadata: list = dataclasses.field(default_factory=list)
    header: object = None
    closed: bool = False
    problems: list = dataclasses.field(default_factory=list)
    lost_chunks: int = 0

    def add(self, record):
        """Keep one parsed record."""
        if isinstance(record, Message):
            self.messages.append(record)
        elif isinstance(record, Schema):
            self.schemas[record.id] = record
        elif isinstance(record, Channel):
            self.channels[record.id] = record
        elif isinstance(record, Metadata):
            self.metadata.append(record)
        elif isinstance(record, Header):
            self.header = record


def read_record(data, pos, length):
    """
    Parse the record at ``pos`` with the mcap library (chunks are returned whole).

    Parameters
    ----------
    data : bytes
        The file.
    pos : int
        Offset of the record's opcode.
    length : int
        The record's body length (already checked to lie inside ``data``).

    Returns
    -------
    mcap.records.McapRecord or None
        None for a record type the library does not know.

    Raises
    ------
    McapError, ValueError, struct.error
        If the body does not parse.

    """
    stream = io.BytesIO(memoryview(data)[pos:pos + _RECORD_HEAD.size + length])
    reader = StreamReader(stream, skip_magic=True, emit_chunks=True)
    return next(iter(reader.records), None)


def chunk_records(chunk):
    """
    Return the records inside a chunk, its CRC checked (``mcap.stream_reader.breakup_chunk``).

    Parameters
    ----------
    chunk : mcap.records.Chunk
        A chunk record as the library read it.

    Returns
    -------
    list of mcap.records.McapRecord

    Raises
    ------
    ValueError
        ``CRC mismatch`` (the library's ``CRCValidationError``), or data that
        does not decompress or parse, with the reason.

    """
    try:
        return breakup_chunk(chunk, validate_crc=True)
    except CRCValidationError as exc:
        raise ValueError(f'CRC mismatch ({exc})') from exc
    except (McapError, struct.error, EOFError) as exc:
        raise ValueError(f'{type(exc).__name__}: {exc}') from exc
    except Exception as exc:  # noqa: B902 - zstd/lz4 raise their own error types
        raise ValueError(f'does not decompress: {type(exc).__name__}: {exc}') from exc


def _intact_chunk(data, pos):
    """Tell whether an intact, CRC-checked chunk record starts at ``pos``."""
    if len(data) - pos < _RECORD_HEAD.size:
        return False
    opcode, length = _RECORD_HEAD.unpack_from(data, pos)
    if (opcode != Opcode.CHUNK or length < _MIN_CHUNK
            or pos + _RECORD_HEAD.size + length > len(data)):
        return False
    try:
        chunk = read_record(data, pos, length)
        if not isinstance(chunk, Chunk) or chunk.uncompressed_crc == 0:
            return False
        chunk_records(chunk)
    except (McapError, ValueError, struct.error, EOFError):
        return False
    return True


def resync(data, pos):
    """
    Return the offset of the next intact chunk after ``pos``, or None.

    Parameters
    ----------
    data : bytes
        The file.
    pos : int
        Where the damage starts.

    Returns
    -------
    int or None

    """
    needle = bytes([int(Opcode.CHUNK)])
    pos = data.find(needle, pos + 1)
    while pos != -1:
        if _intact_chunk(data, pos):
            return pos
        pos = data.find(needle, pos + 1)
    return None


def scan(data):
    """
    Scan every record of a file from its start, past damage (module docstring).

    Parameters
    ----------
    data : bytes
        The whole file; its first 8 bytes are the MCAP magic (checked by the caller).

    Returns
    -------
    Scan

    """
    result = Scan()
    pos = len(MAGIC)
    while pos < len(data):
        remaining = len(data) - pos
        if remaining < _RECORD_HEAD.size:
            result.problems.append(f'truncated: the last {remaining} bytes are a cut-off '
                                   'record header')
            break
        opcode, length = _RECORD_HEAD.unpack_from(data, pos)
        start = pos + _RECORD_HEAD.size
        name = _OPCODES.get(opcode)
        if name is None and opcode < 0x80:
            target = resync(data, pos)
            skipped = (target if target is not None else len(data)) - pos
            result.problems.append(
                f'corrupt: {skipped} bytes at offset {pos} are not MCAP records (opcode '
                f'0x{opcode:02x}); ' + ('resumed at the next intact chunk' if target is not None
                                        else 'nothing after them could be read'))
            if target is None:
                break
            pos = target
            continue
        if start + length > len(data):
            target = resync(data, pos)
            if target is None:
                result.problems.append(
                    f'truncated: the {name or "private"} record at offset {pos} is cut off '
                    f'({len(data) - start} of {length} bytes present)')
                break
            result.problems.append(
                f'corrupt: the {name or "private"} record at offset {pos} claims {length} '
                f'bytes; resumed at the next intact chunk at offset {target}')
            pos = target
            continue
        if name is not None:
            _read_one(result, data, pos, length, name)
        pos = start + length
        if opcode == Opcode.FOOTER:
            tail = bytes(data[pos:])
            if tail == MAGIC:
                result.closed = True
            else:
                result.problems.append(f'corrupt: {len(tail)} bytes after the footer instead '
                                       'of the closing magic')
            break
    else:
        result.problems.append('not closed: no summary section or footer (the writer '
                               'stopped without close(), e.g. killed)')
    return result


def _read_one(result, data, pos, length, name):
    """Parse and keep one record (a chunk's records too); note what fails."""
    try:
        record = read_record(data, pos, length)
        if isinstance(record, Chunk):
            records = chunk_records(record)
        else:
            records = [] if isinstance(record, Footer) or record is None else [record]
    except (McapError, ValueError, struct.error, EOFError) as exc:
        if name == 'chunk':
            result.lost_chunks += 1
            result.problems.append(f'corrupt: the chunk at offset {pos} is damaged ({exc}); '
                                   'its messages are lost')
        else:
            result.problems.append(f'corrupt: the {name} record at offset {pos} does not '
                                   f'parse ({exc})')
        return
    for item in records:
        result.add(item)
