# Copyright 2026 The mctraj_planner authors.
# SPDX-License-Identifier: Apache-2.0
"""
One open MCAP solve-log file: the low-level writer, its schemas and channels, its counts.

The format is the ``ros2`` MCAP profile as rosbag2's MCAP storage writes it.
:class:`LogFile` registers each channel on first use (schema encoding
``ros2msg``, name ``pkg/msg/Type``, data the complete definition,
:func:`.schema.message_definition`; message encoding ``cdr``; channel metadata
``offered_qos_profiles`` and ``topic_type_hash``), numbers each channel's
messages from 1, keeps the first and last log times and the solves open in
the file. The file is chunked (1 MiB), zstd-compressed, with chunk CRCs and
the data-section CRC, message indexes, chunk indexes, statistics, repeated
schemas and channels and summary offsets in the summary section. On
:meth:`LogFile.finish` it writes rosbag2's ``rosbag2`` metadata record
(``serialized_metadata``: the YAML of rosbag2's ``BagMetadata``, version 9:
``ros_distro``, topics with message counts and QoS, the file; as
``MCAPStorage::update_metadata`` of ros2/rosbag2 jazzy writes it on close),
then the summary section and the footer. :mod:`.writer` decides what goes in
which file and when.
"""

import os

from mcap.well_known import MessageEncoding
from mcap.well_known import Profile
from mcap.well_known import SchemaEncoding
from mcap.writer import __version__ as MCAP_VERSION
from mcap.writer import CompressionType
from mcap.writer import Writer
import mctraj_planner
from mctraj_planner.log.schema import KIND_TYPES
from mctraj_planner.log.schema import message_definition
from mctraj_planner.log.schema import qos_profile_entry
from mctraj_planner.log.schema import qos_profile_yaml
from mctraj_planner.log.schema import topic_name
from mctraj_planner.log.schema import TOPIC_QOS
from mctraj_planner.log.schema import type_hash
import yaml

CHUNK_SIZE = 2**20
LIBRARY = f'mctraj_planner/{mctraj_planner.__version__} mcap-python/{MCAP_VERSION}'
METADATA_ROSBAG2 = 'rosbag2'
ROSBAG2_METADATA_VERSION = 9


def stamp_ns(msg):
    """Return a message's header stamp in ns (the first marker's for a MarkerArray); 0 if none."""
    header = getattr(msg, 'header', None)
    if header is None:
        markers = getattr(msg, 'markers', None)
        header = markers[0].header if markers else None
    if header is None:
        return 0
    return int(header.stamp.sec) * 1_000_000_000 + int(header.stamp.nanosec)


def _ros_distro():
    return os.environ.get('ROS_DISTRO') or 'jazzy'


def fsync(stream):
    """``os.fsync`` a file stream; nothing for an in-memory stream."""
    try:
        fileno = stream.fileno()
    except (AttributeError, OSError, ValueError):
        return  # an in-memory stream (io.BytesIO) has nothing to sync
    os.fsync(fileno)


class LogFile:
    """One open MCAP file: the low-level writer, its ids, open solves and counts."""

    def __init__(self, path, stream, owns_stream, namespace):
        self.path = path
        self.stream = stream
        self.owns_stream = owns_stream
        self.namespace = namespace
        self.solves = 0
        self.open_solves = {}
        self.descriptions = set()
        self.schemas = {}
        self.channels = {}
        self.topics = {}
        self.sequences = {}
        self.first_time = None
        self.last_time = None
        self.writer = Writer(stream, chunk_size=CHUNK_SIZE, compression=CompressionType.ZSTD,
                             enable_crcs=True, enable_data_crcs=True)
        self.writer.start(profile=Profile.ROS2, library=LIBRARY)

    @property
    def size(self):
        return self.stream.tell()

    def channel(self, kind, robot):
        topic = topic_name(kind, robot, self.namespace)
        channel_id = self.channels.get(topic)
        if channel_id is None:
            type_name = KIND_TYPES[kind]
            schema_id = self.schemas.get(type_name)
            if schema_id is None:
                schema_id = self.writer.register_schema(
                    name=type_name, encoding=SchemaEncoding.ROS2,
                    data=message_definition(type_name).encode('utf-8'))
                self.schemas[type_name] = schema_id
            metadata = {'offered_qos_profiles': qos_profile_yaml(TOPIC_QOS[kind])}
            digest = type_hash(type_name)
            if digest:
                metadata['topic_type_hash'] = digest
            channel_id = self.writer.register_channel(
                topic=topic, message_encoding=MessageEncoding.CDR, schema_id=schema_id,
                metadata=metadata)
            self.channels[topic] = channel_id
            self.topics[channel_id] = (topic, kind, digest)
        return channel_id

    def add_message(self, channel_id, data, log_time, publish_time):
        sequence = self.sequences.get(channel_id, 0) + 1
        self.sequences[channel_id] = sequence
        self.writer.add_message(channel_id=channel_id, log_time=log_time, data=data,
                                publish_time=publish_time, sequence=sequence)
        self.first_time = log_time if self.first_time is None else min(self.first_time,
                                                                       log_time)
        self.last_time = log_time if self.last_time is None else max(self.last_time, log_time)

    def rosbag2_metadata(self):
        """Return rosbag2's ``serialized_metadata`` YAML of this file (BagMetadata v9)."""
        start = self.first_time or 0
        duration = (self.last_time or 0) - start
        count = sum(self.sequences.values())
        name = self.path.name if self.path is not None else ''
        topics = [{
            'topic_metadata': {
                'name': topic, 'type': KIND_TYPES[kind], 'serialization_format': 'cdr',
                'offered_qos_profiles': [qos_profile_entry(TOPIC_QOS[kind])],
                'type_description_hash': digest},
            'message_count': self.sequences.get(channel_id, 0),
        } for channel_id, (topic, kind, digest) in sorted(self.topics.items())]
        metadata = {
            'version': ROSBAG2_METADATA_VERSION, 'storage_identifier': 'mcap',
            'duration': {'nanoseconds': duration},
            'starting_time': {'nanoseconds_since_epoch': start},
            'message_count': count, 'topics_with_message_count': topics,
            'compression_format': '', 'compression_mode': '',
            'relative_file_paths': [name] if name else [],
            'files': [{'path': name, 'starting_time': {'nanoseconds_since_epoch': start},
                       'duration': {'nanoseconds': duration}, 'message_count': count}]
            if name else [],
            'custom_data': {}, 'ros_distro': _ros_distro(),
        }
        return yaml.safe_dump(metadata, sort_keys=False, default_flow_style=False)

    def flush(self, sync):
        self.writer.flush()
        if sync:
            fsync(self.stream)

    def finish(self):
        self.writer.add_metadata(METADATA_ROSBAG2,
                                 {'serialized_metadata': self.rosbag2_metadata()})
        self.writer.finish()
        self.stream.flush()
        fsync(self.stream)
        if self.owns_stream:
            self.stream.close()

    def abandon(self):
        if self.owns_stream:
            try:
                self.stream.close()
            except (OSError, ValueError):
                pass
