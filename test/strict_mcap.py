# Copyright 2026 The mctraj_planner authors.
# SPDX-License-Identifier: Apache-2.0
"""
Strict checks of MCAP solve logs with readers that are not this package's.

:func:`check_log` reads a file with the ``mcap`` package's own stream reader
(CRCs checked; an unclosed or damaged file is read up to the first record it
cannot parse) and checks every message four ways:

1. ``rosbags`` (pinned in requirements.txt) deserialises it with a type store
   built from the file's own schema text (``get_types_from_msg``), and its
   serializer gives back exactly the logged bytes: no trailing byte, padding
   zero, the same encoding;
2. the independent decoder of ``cdr_decoder.py``, strict (no byte after the
   last field);
3. ``rclpy``: ``deserialize_message`` then the package's ``cdr.serialize``
   give back exactly the logged bytes (``serialize(deserialize(b)) == b``);
4. the channel's ``topic_type_hash`` and ``offered_qos_profiles`` are present.
"""

import io
import pathlib

import cdr_decoder
from mcap.exceptions import McapError
from mcap.records import Channel
from mcap.records import Message
from mcap.records import Schema
from mcap.stream_reader import StreamReader
from mctraj_planner.log import cdr
from mctraj_planner.log.reader import message_class

MAGIC = b'\x89MCAP0\r\n'


def _records(data):
    """Yield the records the mcap library reads from the start, until it cannot go on."""
    reader = StreamReader(io.BytesIO(data), validate_crcs=True)
    try:
        yield from reader.records
    except (McapError, ValueError, EOFError):
        return


def check_log(source):
    """
    Check every message of one MCAP file strictly (module docstring); return the count.

    Parameters
    ----------
    source : bytes or str or os.PathLike
        The file or its bytes. A file that does not start with the MCAP
        magic is not a log and counts 0.

    Returns
    -------
    int
        Messages checked.

    """
    from rclpy.serialization import deserialize_message
    from rosbags.typesys import get_typestore
    from rosbags.typesys import get_types_from_msg
    from rosbags.typesys import Stores

    data = source if isinstance(source, bytes) else pathlib.Path(source).read_bytes()
    if data[:len(MAGIC)] != MAGIC:
        return 0
    schemas, channels, stores = {}, {}, {}
    count = 0
    for record in _records(data):
        if isinstance(record, Schema):
            schemas[record.id] = record
            store = get_typestore(Stores.EMPTY)
            store.register(get_types_from_msg(record.data.decode(), record.name))
            stores[record.id] = store
        elif isinstance(record, Channel):
            channels[record.id] = record
            assert record.message_encoding == 'cdr', record
            assert record.metadata['topic_type_hash'].startswith('RIHS01_'), record.topic
            assert 'offered_qos_profiles' in record.metadata, record.topic
        elif isinstance(record, Message):
            channel = channels[record.channel_id]
            schema = schemas[channel.schema_id]
            where = f'{channel.topic} #{record.sequence}'
            store = stores[schema.id]
            decoded = store.deserialize_cdr(record.data, schema.name)
            assert store.serialize_cdr(decoded, schema.name) == record.data, (
                f'{where}: rosbags re-encodes {len(record.data)} logged bytes differently')
            cdr_decoder.decode(schema.name, schema.data.decode(), record.data)
            msg = deserialize_message(record.data, message_class(schema.name))
            assert cdr.serialize(msg) == record.data, f'{where}: rclpy round trip differs'
            count += 1
    return count


# --------------------------------------------------------------------------- expectations


def _decoders():
    from mcap_ros2.decoder import DecoderFactory

    factory = DecoderFactory()
    cache = {}

    def decode(schema, data):
        if schema.id not in cache:
            cache[schema.id] = factory.decoder_for('cdr', schema)
        return cache[schema.id](data)

    return decode


def readable_messages(data, skip=()):
    """
    Return (topic, decoded message) of every message mcap's own stream reader reads.

    Parameters
    ----------
    data : bytes
        A file, closed or not: read from the start until the library cannot go on.
    skip : collection of (int, int)
        (channel id, sequence) of messages to leave out (those a test damages).

    Returns
    -------
    list of (str, object)
        Decoded with mcap_ros2's decoder (not this package's).

    """
    decode = _decoders()
    schemas, channels, out = {}, {}, []
    try:
        for item in StreamReader(io.BytesIO(data)).records:
            if isinstance(item, Schema):
                schemas[item.id] = item
            elif isinstance(item, Channel):
                channels[item.id] = item
            elif isinstance(item, Message) and (item.channel_id, item.sequence) not in skip:
                channel = channels[item.channel_id]
                out.append((channel.topic, decode(schemas[channel.schema_id], item.data)))
    except (McapError, ValueError, EOFError):
        pass
    return out


def messages_in_chunks(data, start, stop):
    """
    Return (channel id, sequence) of the messages in the chunks overlapping bytes [start, stop).

    Parameters
    ----------
    data : bytes
        A closed file (its chunk indexes say where the chunks are).
    start, stop : int
        The damaged byte range.

    Returns
    -------
    set of (int, int)

    """
    from mcap.reader import make_reader

    summary = make_reader(io.BytesIO(data)).get_summary()
    keys = set()
    for index in summary.chunk_indexes:
        begin = index.chunk_start_offset
        end = begin + index.chunk_length
        if begin < stop and end > start:
            reader = StreamReader(io.BytesIO(data[begin:end]), skip_magic=True)
            try:
                for item in reader.records:
                    if isinstance(item, Message):
                        keys.add((item.channel_id, item.sequence))
            except (McapError, EOFError):
                pass
    return keys


def expected_solves(messages):
    """
    Return [(solve_id, complete, iterations)] in start order from decoded messages.

    A request opens a solve, iterations count for the open solve of their id, a
    summary completes it (or stands alone when its request was lost).
    """
    solves, open_ids = [], {}
    for topic, msg in messages:
        kind = topic.rsplit('/', 1)[-1]
        if kind == 'request':
            open_ids[msg.solve_id] = len(solves)
            solves.append([msg.solve_id, False, 0])
        elif kind == 'iterations':
            if msg.solve_id not in open_ids:
                open_ids[msg.solve_id] = len(solves)
                solves.append([msg.solve_id, False, 0])
            solves[open_ids[msg.solve_id]][2] += 1
        elif kind == 'summary':
            index = open_ids.pop(msg.solve_id, None)
            if index is None:
                index = len(solves)
                solves.append([msg.solve_id, False, 0])
            solves[index][1] = True
    return [tuple(solve) for solve in solves]
