"""Low-level C3D layout: the 512-byte header and the parameter section.

ezc3d trusts what a file says about itself: on garbage it can crash or hang,
and on a truncated file it silently returns fewer frames.  This module reads
the header and the parameter section with plain :mod:`struct` calls, checks
them against the file's real size, and raises
:class:`~app.io.errors.MotionFileError` before ezc3d ever sees a bad file.
It is also cheap: it never touches the frame data, so ``xmodal info`` can use
it on large files.

Layout (C3D manual, "The C3D file format"): the file is made of 512-byte
blocks numbered from 1.  Header byte 0 is the first parameter block, byte 1 is
the key ``0x50``; the parameter section starts with four bytes (reserved,
reserved, number of blocks, processor type 83 + {1 Intel, 2 DEC, 3 MIPS}).
"""

from __future__ import annotations

import struct
from dataclasses import dataclass, field, replace
from pathlib import Path

from app.io.c3d.params import ezc3d_frame_layout, parse_parameters
from app.io.c3d.limits import check_c3d_rates
from app.io.errors import MotionFileError, check_regular_file

BLOCK = 512
C3D_KEY = 0x50
PROCESSORS = {84: "intel", 85: "dec", 86: "mips"}

@dataclass(frozen=True)
class C3dLayout:
    """What a C3D file says about itself, checked against its size.

    Attributes
    ----------
    path : Path
    processor : str
        ``"intel"``, ``"dec"`` or ``"mips"``.
    n_points : int
        3D points per frame (header word 2).
    analog_per_frame : int
        Analog samples per 3D frame, all channels together (header word 3).
    first_frame : int
        Zero-based number of the first frame in the original take (the header
        stores it one-based; ezc3d reports the same zero-based value).
    n_frames : int
        Frames present: those the file declares (POINT:FRAMES, else the
        header range), or fewer when the data stops early on a frame boundary.
    declared_frames : int
        Frames the file declares.
    header_rate : float
        Frame rate in the header, Hz.
    scale : float
        POINT:SCALE (header words 7-8 as fallback); negative means float data.
    data_offset : int
        Byte offset of the first frame.
    file_size : int
        Bytes on disk.
    parameters : dict
        ``{"GROUP": {"NAME": value}}``; char values are lists of stripped
        strings, numbers are lists of int or float (flattened).
    """

    path: Path
    processor: str
    n_points: int
    analog_per_frame: int
    first_frame: int
    n_frames: int
    declared_frames: int
    header_rate: float
    scale: float
    data_offset: int
    file_size: int
    parameters: dict = field(repr=False)

    @property
    def bytes_per_frame(self) -> int:
        word = 4 if self.scale < 0 else 2
        return (4 * self.n_points + self.analog_per_frame) * word

    @property
    def frames_on_disk(self) -> int:
        """Whole frames that fit between the data start and the end of the file."""
        if self.bytes_per_frame == 0:
            return self.n_frames
        return max(self.file_size - self.data_offset, 0) // self.bytes_per_frame

    def param(self, group: str, name: str, default=None):
        """A parameter's value list, or ``default`` when the file lacks it."""
        return self.parameters.get(group, {}).get(name, default)


def _float_reader(processor: str):
    """A function decoding 4 bytes into a float for this processor type."""
    if processor == "mips":
        return lambda raw: struct.unpack(">f", raw)[0]
    if processor == "dec":
        def dec(raw: bytes) -> float:
            # VAX F-float: 16-bit words swapped and an exponent bias 2 higher
            # than IEEE (hence the -1 on the high byte, i.e. divide by 4).
            p = bytearray((raw[2], raw[3], raw[0], raw[1]))
            if any(p):
                p[3] = (p[3] - 1) & 0xFF
            return struct.unpack("<f", bytes(p))[0]
        return dec
    return lambda raw: struct.unpack("<f", raw)[0]


def _read_prefix(path: Path) -> tuple[bytes, int]:
    """The header block and the file size, or a MotionFileError saying why not."""
    if not path.exists():
        raise MotionFileError(path, "the file does not exist")
    if path.is_dir():
        raise MotionFileError(path, "this is a folder, not a C3D file")
    check_regular_file(path, "a C3D file")
    try:
        size = path.stat().st_size
        with path.open("rb") as fh:
            header = fh.read(BLOCK)
    except OSError as exc:
        raise MotionFileError(path, f"the file cannot be read ({exc.strerror or exc})") from exc
    if size == 0:
        raise MotionFileError(path, "the file is empty")
    if len(header) < BLOCK:
        raise MotionFileError(path, f"not a C3D file: only {size} bytes, shorter than a C3D header (512 bytes)")
    if header[1] != C3D_KEY:
        raise MotionFileError(path, "not a C3D file (the header lacks the C3D signature byte 0x50)")
    return header, size


def _check_frame_layout(layout: C3dLayout, ezc3d_analog_per_frame: int, data_block: int) -> None:
    """Refuse frame layouts that ezc3d would read differently from the header, or without end."""
    # ezc3d reads the frames with the parameters' analog layout (``ezc3d_analog_per_frame``), which may
    # differ from the header's (Kistler.c3d): harmless, it stops at the end of the file either way.
    if layout.n_frames and (layout.bytes_per_frame or ezc3d_analog_per_frame or "ROTATION" in layout.parameters) and \
            not 2 <= data_block <= layout.file_size // BLOCK + 1:
        raise MotionFileError(layout.path, f"damaged C3D file: the frame data starts at block {data_block}, "
                                           "outside the file")
    if "ROTATION" in layout.parameters:
        # ezc3d reads every rotation of every frame (a 4x4 matrix and a reliability: 17 values, RATIO per
        # frame) from ROTATION:DATA_START without checking the end of the file: a short file aborts it.
        rotation = layout.parameters["ROTATION"]
        used = max(int(rotation["USED"][0]), 0)
        ratio = max(int((rotation.get("RATIO") or [1])[0]), 1)
        value_bytes = 4 if layout.scale < 0 else 2
        end = (int(rotation["DATA_START"][0]) - 1) * BLOCK + max(layout.declared_frames, layout.n_frames) \
            * ratio * used * 17 * value_bytes
        if end > layout.file_size:
            raise MotionFileError(layout.path, f"damaged C3D file: {layout.declared_frames} frames of {used} "
                                               f"rotations end at byte {end}, beyond its {layout.file_size} bytes")


def inspect_c3d(path: str | Path) -> C3dLayout:
    """Read and check a C3D file's header and parameters, not its frames.

    Raises
    ------
    MotionFileError
        Missing, empty, not C3D, damaged parameters, or truncated frame data.
    """
    path = Path(path)
    header, size = _read_prefix(path)
    param_block = header[0]
    if param_block < 2 or (param_block - 1) * BLOCK + 4 > size:
        raise MotionFileError(path, "damaged C3D file: the parameter section lies outside the file")
    with path.open("rb") as fh:
        fh.seek((param_block - 1) * BLOCK)
        first = fh.read(4)
        processor = PROCESSORS.get(first[3])
        if processor is None:
            raise MotionFileError(path, f"damaged C3D file: unknown processor type {first[3]}")
        n_blocks = max(first[2], 1)
        fh.seek((param_block - 1) * BLOCK)
        # A section may claim more blocks than remain; parse what is there.
        section = fh.read(n_blocks * BLOCK)
    endian = ">" if processor == "mips" else "<"
    read_float = _float_reader(processor)
    words = struct.unpack(f"{endian}5H", header[2:12])
    n_points, analog_per_frame, first_1based, last_1based = words[0], words[1], words[2], words[3]
    header_scale = read_float(header[12:16])
    (data_block,) = struct.unpack(f"{endian}H", header[16:18])
    header_rate = read_float(header[20:24])
    try:
        parameters, _ = parse_parameters(section, endian, read_float)
        ez_points, ez_channels, ez_per_frame = ezc3d_frame_layout(parameters, n_points, analog_per_frame,
                                                                  header_rate)
    except (struct.error, IndexError, KeyError, ValueError, OverflowError) as exc:
        raise MotionFileError(path, f"damaged C3D file: the parameter section cannot be decoded ({exc})") from None
    check_c3d_rates(path, parameters, header_rate)  # before ezc3d or a resampling is sized by them
    if ez_points != n_points:
        raise MotionFileError(path, f"damaged C3D file: the header counts {n_points} points, POINT:USED "
                                    f"{ez_points}")

    point = parameters.get("POINT", {})
    frames_param = point.get("FRAMES")
    if frames_param and frames_param[0] != 0:
        # int16 on disk, but files over 32767 frames store it unsigned.
        n_frames = int(frames_param[0]) & 0xFFFF if isinstance(frames_param[0], int) else int(frames_param[0])
    else:
        n_frames = max(last_1based - first_1based + 1, 0)
    scale_param = point.get("SCALE")
    scale = float(scale_param[0]) if scale_param else float(header_scale)
    layout = C3dLayout(path=path, processor=processor, n_points=n_points, analog_per_frame=analog_per_frame,
                       first_frame=max(first_1based - 1, 0), n_frames=n_frames,
                       declared_frames=n_frames, header_rate=float(header_rate),
                       scale=scale, data_offset=max(data_block - 1, 0) * BLOCK, file_size=size,
                       parameters=parameters)
    _check_frame_layout(layout, ez_channels * ez_per_frame, data_block)
    if "ROTATION" in parameters and not (ez_points or ez_channels) and not (frames_param and frames_param[0]) \
            and last_1based + 1 < first_1based:
        # ezc3d counts last - first + 1 frames as an unsigned number: a wrap-around, 2**64 empty frames
        raise MotionFileError(path, f"damaged C3D file: the header's last frame {last_1based} comes before "
                                    f"its first frame {first_1based}")
    if layout.bytes_per_frame and layout.frames_on_disk < n_frames:
        data_bytes = size - layout.data_offset
        if data_bytes > 0 and data_bytes % layout.bytes_per_frame == 0:
            # Whole frames, fewer than declared: a writer that stopped cleanly (the ezc3d sample
            # Optotrak.c3d declares 1149 frames and holds exactly 29).  A copy cut short almost
            # never ends on a frame boundary, so only that case is kept, and flagged.
            return replace(layout, n_frames=layout.frames_on_disk)
        held = f"only {layout.frames_on_disk} and part of another" if data_bytes > 0 else "no frame data"
        raise MotionFileError(path, f"the file is truncated: it declares {n_frames} frames but holds {held}; "
                                    "copy it again from the source")
    return layout
