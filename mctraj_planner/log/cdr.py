# Copyright 2026 The mctraj_planner authors.
# SPDX-License-Identifier: Apache-2.0
"""
Exact CDR bytes of any ROS 2 message: rclpy's serialisation cut to its true length.

``rclpy.serialization.serialize_message`` (Jazzy wheels, rmw_fastrtps)
returns a buffer as long as Fast-CDR's size *estimate*, which can exceed the
encoded message: a 101-point ``trajectory_msgs/JointTrajectory`` carries
808 trailing bytes, a ``std_msgs/Bool`` 3. Strict readers (``rosbags``)
reject such a payload. :func:`serialize` keeps rclpy's bytes (so the encoding
is the middleware's own) and cuts them at the length (:func:`cdr_layout`) of the
encoding computed by walking the message with its type introspection
(``SLOT_TYPES``, ``rosidl_parser.definition``), for any generated type, no
per-type constant.

The rules walked (plain CDR, XCDR version 1, as Fast-DDS writes ROS 2
messages): a 4-byte encapsulation header, then every primitive aligned to
its own size (1, 2, 4 or 8 bytes, counted from the end of the header); a
string is a uint32 length counting its NUL, the bytes and the NUL; a sequence
is a uint32 count, then its elements; a fixed array its elements alone; a
nested message its fields inline; a structure without fields one uint8.
Wide strings, ``wchar`` and ``long double`` (no ROS 2 message this package
uses has them) raise ``TypeError`` instead of guessing.
"""

import functools

ENCAPSULATION_SIZE = 4

# rosidl BasicType name -> size (= alignment) in plain CDR.
_PRIMITIVE_SIZES = {
    'boolean': 1, 'octet': 1, 'char': 1, 'int8': 1, 'uint8': 1,
    'int16': 2, 'uint16': 2, 'int32': 4, 'uint32': 4, 'float': 4,
    'int64': 8, 'uint64': 8, 'double': 8,
}


def _align(offset, size, pads):
    """Return ``offset`` aligned to ``size``; record the padding bytes skipped in ``pads``."""
    pad = -offset % size
    if pad:
        pads.append((offset, offset + pad))
    return offset + pad


def _string(offset, value, pads):
    offset = _align(offset, 4, pads) + 4
    return offset + len(value.encode('utf-8')) + 1


def _element_walker(slot_type, owner):
    """Return ``walk(offset, value, pads) -> offset`` for one element of a slot type."""
    from rosidl_parser import definition

    if isinstance(slot_type, definition.BasicType):
        size = _PRIMITIVE_SIZES.get(slot_type.typename)
        if size is None:
            raise TypeError(f'{owner}: no CDR length rule for {slot_type.typename!r}')
        return lambda offset, value, pads: _align(offset, size, pads) + size
    if isinstance(slot_type, definition.AbstractWString):
        raise TypeError(f'{owner}: no CDR length rule for wide strings')
    if isinstance(slot_type, definition.AbstractString):
        return _string
    if isinstance(slot_type, definition.NamespacedType):
        return lambda offset, value, pads: _message_walker(type(value))(offset, value, pads)
    raise TypeError(f'{owner}: no CDR length rule for {type(slot_type).__name__}')


def _slot_walker(slot_type, owner):
    """Return ``walk(offset, value, pads) -> offset`` for one field, arrays included."""
    from rosidl_parser import definition

    if isinstance(slot_type, definition.AbstractNestedType):
        item = slot_type.value_type
        counted = isinstance(slot_type, definition.AbstractSequence)
        size, stride = _uniform_layout(item)
        walk = _element_walker(item, owner)

        def walk_array(offset, value, pads):
            if counted:
                offset = _align(offset, 4, pads) + 4
            count = len(value)
            if not count:
                return offset
            if size is not None:
                return _align(offset, size, pads) + stride * count
            for element in value:
                offset = walk(offset, element, pads)
            return offset

        return walk_array
    return _element_walker(slot_type, owner)


def _uniform_layout(slot_type):
    """
    Return (alignment, size) of a type made of primitives of one size only, else (None, None).

    Such an element (a ``double``; ``geometry_msgs/Point``, three doubles) starts
    aligned and leaves the next one aligned, so an array of them is one aligned
    block of ``count * size`` bytes with no padding inside.
    """
    from rosidl_parser import definition

    if isinstance(slot_type, definition.BasicType):
        size = _PRIMITIVE_SIZES.get(slot_type.typename)
        return size, size
    if isinstance(slot_type, definition.Array):
        size, stride = _uniform_layout(slot_type.value_type)
        return (size, stride * slot_type.size) if size is not None else (None, None)
    if not isinstance(slot_type, definition.NamespacedType):
        return None, None
    import importlib

    module = importlib.import_module('.'.join(slot_type.namespaces))
    slots = list(getattr(module, slot_type.name).SLOT_TYPES)
    layouts = [_uniform_layout(slot) for slot in slots]
    sizes = {size for size, _ in layouts}
    if not slots or len(sizes) != 1 or None in sizes:
        return None, None
    return sizes.pop(), sum(stride for _, stride in layouts)


def _fixed_sizes(slot_type):
    """
    Return the primitive sizes, in order, of a type of fixed layout; None if variable.

    Primitives, fixed arrays of them and messages made only of those
    (``builtin_interfaces/Time``, ``geometry_msgs/Pose``) have a fixed layout:
    where they start modulo 8 decides all their padding.
    """
    from rosidl_parser import definition

    if isinstance(slot_type, definition.BasicType):
        size = _PRIMITIVE_SIZES.get(slot_type.typename)
        return None if size is None else [size]
    if isinstance(slot_type, definition.Array):
        item = _fixed_sizes(slot_type.value_type)
        return None if item is None else item * slot_type.size
    if not isinstance(slot_type, definition.NamespacedType):
        return None
    import importlib

    module = importlib.import_module('.'.join(slot_type.namespaces))
    slots = list(getattr(module, slot_type.name).SLOT_TYPES)
    if not slots:
        return [1]
    out = []
    for slot in slots:
        sizes = _fixed_sizes(slot)
        if sizes is None:
            return None
        out.extend(sizes)
    return out


def _run_walker(sizes):
    """
    Return ``walk(offset, value, pads) -> offset`` for consecutive fixed-layout fields.

    The advance and the padding gaps are tabulated once per start offset
    modulo 8 (the largest alignment), so walking the run costs one lookup.
    """
    table = []
    for residue in range(8):
        offset, gaps = residue, []
        for size in sizes:
            pad = -offset % size
            if pad:
                gaps.append((offset - residue, offset - residue + pad))
            offset += pad + size
        table.append((offset - residue, tuple(gaps)))

    def walk(offset, value, pads):
        advance, gaps = table[offset % 8]
        for start, stop in gaps:
            pads.append((offset + start, offset + stop))
        return offset + advance

    return walk


@functools.lru_cache(maxsize=None)
def _message_walker(cls):
    """Return ``walk(offset, msg, pads) -> offset`` for a generated message class."""
    owner = f'{cls.__module__}.{cls.__name__}'
    fields = list(cls.get_fields_and_field_types())
    slot_types = list(cls.SLOT_TYPES)
    if len(fields) != len(slot_types):
        raise TypeError(f'{owner}: {len(fields)} fields but {len(slot_types)} slot types')
    if not fields:
        return lambda offset, msg, pads: offset + 1
    # Consecutive fixed-layout fields become one tabulated run (no getattr needed).
    plan, run = [], []
    for name, slot in zip(fields, slot_types):
        sizes = _fixed_sizes(slot)
        if sizes is not None:
            run.extend(sizes)
            continue
        if run:
            plan.append((None, _run_walker(run)))
            run = []
        plan.append((name, _slot_walker(slot, owner)))
    if run:
        plan.append((None, _run_walker(run)))

    def walk(offset, msg, pads):
        for name, walk_field in plan:
            offset = walk_field(offset, None if name is None else getattr(msg, name), pads)
        return offset

    return walk


def cdr_layout(msg):
    """
    Return the length of a message's CDR encoding and where its padding lies.

    Parameters
    ----------
    msg : rclpy message
        An instance of a generated ROS 2 message class.

    Returns
    -------
    size : int
        Bytes: 4 (the encapsulation header) + the end of the last field, no
        padding after it.
    pads : list of (int, int)
        ``[start, end)`` of every alignment gap, as offsets into the bytes
        (header included).

    Raises
    ------
    TypeError
        If the type holds a field kind without a length rule (module docstring).

    """
    pads = []
    end = _message_walker(type(msg))(0, msg, pads)
    return (ENCAPSULATION_SIZE + end,
            [(ENCAPSULATION_SIZE + start, ENCAPSULATION_SIZE + stop) for start, stop in pads])


def serialize(msg):
    """
    Return exactly the CDR bytes of a message: rclpy's, cut to length, padding zeroed.

    rclpy leaves the alignment gaps as it found the memory; they are zeroed so
    that equal messages give equal bytes (``serialize(deserialize(b)) == b``).

    Parameters
    ----------
    msg : rclpy message
        An instance of a generated ROS 2 message class.

    Returns
    -------
    bytes

    Raises
    ------
    TypeError
        As :func:`cdr_layout`, or a field value of the wrong type (rclpy).
    ValueError
        If rclpy's buffer is shorter than the computed length (a rule broken).

    """
    from rclpy.serialization import serialize_message

    data = serialize_message(msg)
    size, pads = cdr_layout(msg)
    if size > len(data):
        raise ValueError(f'{type(msg).__name__}: computed CDR length {size} exceeds the '
                         f'{len(data)} bytes rclpy wrote')
    out = bytearray(memoryview(data)[:size])
    for start, stop in pads:
        out[start:stop] = bytes(stop - start)
    return bytes(out)
