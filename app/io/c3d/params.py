"""The C3D parameter section, decoded and checked the way ezc3d will read it.

ezc3d (C++) believes what a file says: a character parameter without
dimensions, a negative dimension or description count, a group id of 0, or an
``ANALOG:SCALE`` shorter than ``ANALOG:USED`` makes it index past the end of a
vector and the process dies (SIGSEGV), which no ``try`` can catch.  This module
walks every group and parameter record with the rules ezc3d applies
(``src/Parameters.cpp``, ``Group.cpp``, ``Parameter.cpp`` of ezc3d 1.5-1.7)
and raises :class:`ValueError` for anything that would make it read out of
bounds, so :func:`app.io.c3d.binary.inspect_c3d` refuses the file first.  Written
here because ezc3d offers no validating mode (``ignore_bad_formatting`` only
relaxes the record-chaining check).

Record layout (C3D manual): name length (int8, negative = locked, 0 = end),
group id (int8, negative = group, positive = parameter of that group), name,
offset to the next record (uint16, counted from the offset field, 0 = last),
then for a parameter: type (int8: -1 char, 1 byte, 2 int16, 4 float32),
dimension count (int8, 0-7), dimensions (uint8 each), data, description length
(int8) and description; for a group just the description.
"""

from __future__ import annotations

import struct

TYPE_SIZES = {-1: 1, 1: 1, 2: 2, 4: 4}
MAX_DIMENSIONS = 7
# Parameters ezc3d indexes with [0] (so at least one value), and the types its accessors accept.
_INT, _FLOAT, _NUMBER = (1, 2), (4,), (1, 2, 4)
FIRST_VALUE_NEEDED = {("POINT", "USED"): _INT, ("POINT", "SCALE"): _FLOAT, ("POINT", "RATE"): _FLOAT,
                      ("POINT", "FRAMES"): _NUMBER, ("ANALOG", "USED"): _INT, ("ANALOG", "RATE"): _FLOAT,
                      ("ANALOG", "GEN_SCALE"): _FLOAT, ("ROTATION", "DATA_START"): _INT,
                      ("ROTATION", "USED"): _INT, ("ROTATION", "RATIO"): _INT, ("ROTATION", "RATE"): _FLOAT}
# Text parameters ezc3d reads as strings, and numbers it reads as numbers: another type is damage.
TEXT = {("POINT", "LABELS"), ("POINT", "DESCRIPTIONS"), ("POINT", "UNITS"), ("ANALOG", "LABELS"),
        ("ANALOG", "DESCRIPTIONS"), ("ANALOG", "UNITS"), ("ROTATION", "LABELS"), ("ROTATION", "DESCRIPTIONS")}
NUMERIC = {("ANALOG", "SCALE"), ("ANALOG", "OFFSET"), ("ANALOG", "BITS"), ("EVENT", "USED"), ("EVENT", "TIMES"),
           ("FORCE_PLATFORM", "USED"), ("FORCE_PLATFORM", "TYPE"), ("FORCE_PLATFORM", "CORNERS"),
           ("FORCE_PLATFORM", "ORIGIN"), ("FORCE_PLATFORM", "CHANNEL"), ("FORCE_PLATFORM", "ZERO"),
           ("FORCE_PLATFORM", "CAL_MATRIX"), *FIRST_VALUE_NEEDED}


def _text(raw: bytes) -> str:
    # Some writers pad with NUL instead of spaces; C3D text is 8-bit, Latin-1 is the usual guess.
    return raw.decode("latin-1").split("\x00")[0].strip()


def _decode_value(kind: int, dims: tuple[int, ...], raw: bytes, endian: str, read_float):
    if kind == -1:
        if len(dims) == 1:
            return [_text(raw)]
        width = dims[0]
        if width == 0:  # an empty string array, e.g. DESCRIPTIONS with dims (0, n)
            return []
        return [_text(raw[i:i + width]) for i in range(0, len(raw), width)]
    if kind == 1:
        return list(raw)
    if kind == 2:
        return list(struct.unpack(f"{endian}{len(raw) // 2}h", raw))
    return [read_float(raw[i:i + 4]) for i in range(0, len(raw), 4)]


def _printable(raw: bytes) -> bool:
    return all(0x20 <= c <= 0x7E or c >= 0xA0 for c in raw)


def parse_parameters(section: bytes, endian: str, read_float) -> tuple[dict, dict]:
    """Decode and check the parameter section.

    Returns
    -------
    parameters : dict
        ``{"GROUP": {"NAME": [values]}}``; char values are lists of stripped strings, numbers
        flat lists of int or float.
    kinds : dict
        ``{("GROUP", "NAME"): type code}``.

    Raises
    ------
    ValueError, struct.error, IndexError
        The section is damaged in a way ezc3d would not survive or would misread.
    """
    group_names: dict[int, str] = {}
    params: dict[int, dict[str, list]] = {}
    kinds: dict[tuple[int, str], int] = {}
    pos = 4
    while pos + 2 <= len(section):
        name_len = abs(struct.unpack("b", section[pos:pos + 1])[0])
        group_id = struct.unpack("b", section[pos + 1:pos + 2])[0]
        if name_len == 0:
            break
        if group_id == 0:
            raise ValueError(f"a record at byte {pos} belongs to group 0, which cannot exist")
        raw_name = section[pos + 2:pos + 2 + name_len]
        if len(raw_name) < name_len or not _printable(raw_name):
            raise ValueError(f"a parameter name holds non-printable bytes ({raw_name[:16]!r})")
        name = raw_name.decode("latin-1").strip().upper()
        here = pos + 2 + name_len
        (next_offset,) = struct.unpack(f"{endian}H", section[here:here + 2])  # unsigned, as ezc3d reads it
        body = here + 2
        if group_id < 0:
            group_names[-group_id] = name
            content = body
        else:
            kind = struct.unpack("b", section[body:body + 1])[0]
            if kind not in TYPE_SIZES:
                raise ValueError(f"parameter {name} has unknown data type {kind}")
            n_dims = struct.unpack("b", section[body + 1:body + 2])[0]
            if not 0 <= n_dims <= MAX_DIMENSIONS:
                raise ValueError(f"parameter {name} has {n_dims} dimensions (C3D allows 0 to 7)")
            if kind == -1 and n_dims == 0:
                raise ValueError(f"text parameter {name} has no dimensions")
            dims = tuple(section[body + 2:body + 2 + n_dims])
            count = 1
            for d in dims:
                count *= d
            start = body + 2 + n_dims
            raw = section[start:start + count * TYPE_SIZES[kind]]
            if len(raw) != count * TYPE_SIZES[kind]:
                raise ValueError(f"parameter {name} overruns the parameter section")
            params.setdefault(group_id, {})[name] = _decode_value(kind, dims, raw, endian, read_float)
            kinds[group_id, name] = kind
            content = start + len(raw)
        desc_len = struct.unpack("b", section[content:content + 1])[0]
        if desc_len < 0:
            raise ValueError(f"{name} has a negative description length {desc_len}")
        content_end = content + 1 + desc_len
        if content_end > len(section):
            raise ValueError(f"{'group' if group_id < 0 else 'parameter'} {name} overruns the parameter section")
        if next_offset == 0:
            break
        # ezc3d demands that each record ends exactly where the next one starts.
        if here + next_offset != content_end:
            raise ValueError(f"{'group' if group_id < 0 else 'parameter'} {name} does not end where the next "
                             "record starts")
        pos = here + next_offset
    named = {(group_names.get(gid, ""), name): kind for (gid, name), kind in kinds.items()}
    for (group, name), kind in named.items():
        if (kind == -1 and (group, name) in NUMERIC) or (kind != -1 and (group, name) in TEXT):
            raise ValueError(f"parameter {group}:{name} has the wrong data type")
    out = {group_names.get(gid, f"GROUP{gid}"): values for gid, values in params.items()}
    for (group, name), allowed in FIRST_VALUE_NEEDED.items():
        if (group, name) in named and (named[group, name] not in allowed or not out[group][name]):
            raise ValueError(f"parameter {group}:{name} holds no value of the right type")
    return out, named


def _values(parameters: dict, group: str, name: str) -> list:
    """A parameter with its continuations (``SCALE``, ``SCALE2``, ...), as ezc3d joins them."""
    values, k = list(parameters.get(group, {}).get(name, [])), 2
    while f"{name}{k}" in parameters.get(group, {}):
        values += parameters[group][f"{name}{k}"]
        k += 1
    return values


def ezc3d_frame_layout(parameters: dict, header_points: int, header_analog_per_frame: int,
                       header_rate: float) -> tuple[int, int, int]:
    """``(points, analog channels, analog samples per frame)`` as ezc3d will read the frames
    (the parameters override the header, ``ezc3d::c3d::updateHeader``).

    Raises
    ------
    ValueError
        ANALOG:SCALE or ANALOG:OFFSET has fewer entries than channels (ezc3d indexes past them).
    """
    def first(group, name, default):
        values = parameters.get(group, {}).get(name)
        return values[0] if values else default

    for group in ("POINT", "ANALOG", "ROTATION"):
        if first(group, "USED", 0) < 0:  # ezc3d casts it to size_t: 2**64 - 1 points or channels
            raise ValueError(f"{group}:USED is negative")
    points = int(first("POINT", "USED", 0))
    point_rate = float(first("POINT", "RATE", 0.0))
    per_frame = header_analog_per_frame
    if point_rate == 0 or point_rate != point_rate:
        per_frame = 1
    else:
        ratio = float(first("ANALOG", "RATE", 0.0)) / point_rate
        if not -2**31 < ratio < 2**31:
            raise ValueError(f"ANALOG:RATE / POINT:RATE = {ratio:.3g} is not a sample count")
        per_frame = int(ratio)
    if per_frame < 0:
        raise ValueError("ANALOG:RATE is negative")
    channels = int(first("ANALOG", "USED", 0))
    if channels and "SHADOW" not in parameters:
        if len(_values(parameters, "ANALOG", "SCALE")) < channels:
            raise ValueError(f"ANALOG:SCALE has fewer entries than the {channels} channels of ANALOG:USED")
        if len(_values(parameters, "ANALOG", "OFFSET")) < channels:
            raise ValueError(f"ANALOG:OFFSET has fewer entries than the {channels} channels of ANALOG:USED")
    if "ROTATION" in parameters:
        rotation = parameters["ROTATION"]
        for name in ("DATA_START", "USED"):
            if name not in rotation:
                raise ValueError(f"the ROTATION group lacks {name}")
        if "RATIO" not in rotation and "RATE" not in rotation:
            raise ValueError("the ROTATION group has neither RATIO nor RATE")
        if rotation["DATA_START"][0] < 1:
            raise ValueError("ROTATION:DATA_START is not a block number")
        if not points and not channels and first("POINT", "FRAMES", 0) < 0:
            # no point or analog bytes per frame: ezc3d would loop 2**64 times over empty frames
            raise ValueError("POINT:FRAMES is negative in a file of rotations only")
    return points, channels, per_frame
