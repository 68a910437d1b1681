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
