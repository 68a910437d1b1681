# Copyright 2026 The mctraj_planner authors.
# SPDX-License-Identifier: Apache-2.0
"""
An independent decoder of ``ros2msg`` schemas and CDR messages, for the tests only.

Written from the rules, sharing no code with rclpy or mcap_ros2, so a log that
it reads is readable without this package's (or ROS's) own decoders:

- Schema text (rosbag2's ``ros2msg`` encoding): the root type's ``.msg``
  definition, then each dependency after a line of ``=`` and a line
  ``MSG: pkg/Type``. A line is ``TYPE NAME [DEFAULT]`` or a constant
  ``TYPE NAME=VALUE`` (skipped); ``#`` starts a comment. A type is a
  primitive, ``pkg/Type``, ``pkg/msg/Type`` or ``Type`` (same package as the
  definition it appears in), with an optional string bound ``<=N`` and an
  optional array suffix ``[]``, ``[<=N]`` or ``[N]``.
- CDR (OMG XCDR version 1, plain, as Fast-DDS writes it for ROS 2): a 4-byte
  encapsulation header, ``00 01`` (little endian) plus two option bytes;
  every primitive is aligned to its own size (1, 2, 4 or 8), counted from the
  end of the header; bool, byte, char, int8 and uint8 take one byte; a string
  is a uint32 length that counts its terminating NUL, then the bytes and the
  NUL; a sequence is a uint32 element count, then the elements; a fixed array
  is its elements alone; a nested message is its fields inline (no alignment
  of its own); a message without fields is one uint8. Padding bytes may hold
  anything. Strict: the message ends with its last field; :func:`decode`
  rejects any byte after it (rclpy's own buffers, sized by Fast-CDR's
  estimate, carry such bytes; the log writes the exact encoding).

Decoded messages are dicts of field name -> value (lists for arrays, ints for
bool/byte/char as 0/1 or numbers except bool, which is a Python bool).
"""

import re
import struct

PRIMITIVES = {
    'bool': ('?', 1), 'byte': ('B', 1), 'char': ('B', 1), 'int8': ('b', 1),
    'uint8': ('B', 1), 'int16': ('h', 2), 'uint16': ('H', 2), 'int32': ('i', 4),
    'uint32': ('I', 4), 'int64': ('q', 8), 'uint64': ('Q', 8), 'float32': ('f', 4),
    'float64': ('d', 8),
}
_SEPARATOR = re.compile(r'^=+\s*$')
_TYPE = re.compile(r'^(?P<base>[A-Za-z][A-Za-z0-9_/]*)(?:<=(?P<strbound>\d+))?'
                   r'(?:\[(?P<bounded><=)?(?P<size>\d*)\])?$')


class CdrError(ValueError):
    """The schema or the bytes do not follow the rules."""


def _short(name):
    """``pkg/msg/Type`` or ``pkg/Type`` -> ``pkg/Type``."""
    parts = name.split('/')
    if len(parts) == 3 and parts[1] == 'msg':
        return f'{parts[0]}/{parts[2]}'
    if len(parts) != 2:
        raise CdrError(f'bad type name {name!r}')
    return name


class Field:
    """One field: ``base`` type, ``name``, array ``kind`` (None, 'seq', 'fixed') and ``size``."""

    def __init__(self, base, name, kind, size):
        self.base = base
        self.name = name
        self.kind = kind
        self.size = size


def parse_definitions(schema_name, text):
    """
    Parse a complete ``ros2msg`` schema into {``pkg/Type``: [Field, ...]}.

    Parameters
    ----------
    schema_name : str
        The root type, ``pkg/msg/Type``.
    text : str
        The schema data.

    Returns
    -------
    dict

    """
    sections = []
    current_name = _short(schema_name)
    current = []
    lines = text.split('\n')
    i = 0
    while i < len(lines):
        line = lines[i]
        if _SEPARATOR.match(line) and i + 1 < len(lines) and lines[i + 1].startswith('MSG:'):
            sections.append((current_name, current))
            current_name = _short(lines[i + 1][len('MSG:'):].strip())
            current = []
            i += 2
            continue
        current.append(line)
        i += 1
    sections.append((current_name, current))
    types = {}
    for name, body in sections:
        package = name.split('/')[0]
        fields = []
        for raw in body:
            line = raw.split('#', 1)[0].strip()
            if not line:
                continue
            head, _, rest = line.partition(' ')
            rest = rest.strip()
            if not rest:
                raise CdrError(f'{name}: field without a name: {raw!r}')
            if '=' in rest:
                continue  # a constant
            field_name = rest.split()[0]
            match = _TYPE.match(head)
            if match is None:
                raise CdrError(f'{name}: bad type {head!r}')
            base = match.group('base')
            if base not in PRIMITIVES and base not in ('string', 'wstring'):
                base = _short(base) if '/' in base else f'{package}/{base}'
            if match.group('size') is None:
                kind, size = None, None
            elif match.group('bounded') or not match.group('size'):
                kind = 'seq'
                size = int(match.group('size')) if match.group('size') else None
            else:
                kind, size = 'fixed', int(match.group('size'))
            fields.append(Field(base, field_name, kind, size))
        types[name] = fields
    return types


class _Reader:
    """Aligned little-endian reads over the bytes after the encapsulation header."""

    def __init__(self, data):
        if len(data) < 4:
            raise CdrError('shorter than the encapsulation header')
        if bytes(data[:2]) != b'\x00\x01':
            raise CdrError(f'encapsulation {bytes(data[:2]).hex()} is not CDR little endian')
        self.buf = bytes(data[4:])
        self.pos = 0

    def align(self, n):
        self.pos += (-self.pos) % n

    def take(self, n):
        if self.pos + n > len(self.buf):
            raise CdrError(f'needs {n} bytes at {self.pos}, only {len(self.buf) - self.pos} left')
        out = self.buf[self.pos:self.pos + n]
        self.pos += n
        return out

    def primitive(self, base):
        code, size = PRIMITIVES[base]
        self.align(size)
        return struct.unpack('<' + code, self.take(size))[0]

    def string(self):
        self.align(4)
        length = struct.unpack('<I', self.take(4))[0]
        if length == 0:
            return ''
        raw = self.take(length)
        if raw[-1:] != b'\0':
            raise CdrError('string is not NUL-terminated')
        return raw[:-1].decode('utf-8')


def _value(reader, types, base):
    if base in PRIMITIVES:
        return reader.primitive(base)
    if base == 'string':
        return reader.string()
    if base == 'wstring':
        raise CdrError('wstring is not supported')
    if base not in types:
        raise CdrError(f'type {base} is not defined in the schema')
    return _struct(reader, types, base)


def _struct(reader, types, name):
    fields = types[name]
    if not fields:
        reader.primitive('uint8')
        return {}
    out = {}
    for field in fields:
        if field.kind is None:
            out[field.name] = _value(reader, types, field.base)
            continue
        if field.kind == 'seq':
            count = reader.primitive('uint32')
            if field.size is not None and count > field.size:
                raise CdrError(f'{name}.{field.name} has {count} elements, bound {field.size}')
        else:
            count = field.size
        out[field.name] = [_value(reader, types, field.base) for _ in range(count)]
    return out


def decode(schema_name, schema_text, data):
    """
    Decode one CDR message of the schema's root type.

    Parameters
    ----------
    schema_name : str
        ``pkg/msg/Type``.
    schema_text : str
        The complete ``ros2msg`` schema.
    data : bytes
        The message, encapsulation header included.

    Returns
    -------
    dict

    Raises
    ------
    CdrError
        If the schema is malformed, the message overruns the bytes, or bytes
        follow its last field.

    """
    types = parse_definitions(schema_name, schema_text)
    reader = _Reader(data)
    out = _struct(reader, types, _short(schema_name))
    trailing = len(reader.buf) - reader.pos
    if trailing:
        raise CdrError(f'{schema_name}: {trailing} bytes after the last field')
    return out
