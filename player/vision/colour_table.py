"""The colour look-up table (report Sec. 3.1): (Y, U, V, radius) -> Colour, one byte a cell.

Cells: 16 Y levels (the top 4 bits of Y) x 64 U levels (top 6 bits) x 64 V levels (top 6 bits)
x 8 radius levels = 512 KiB (erratum 12: without the radius, 16 x 64 x 64 = 64 KiB). A table with
one radius level is the report's radius-free table, kept for comparison.

Radius: the distance of a pixel's centre from the image centre, normalised by the half-diagonal,
so 0 at the centre and 1 at the corner pixels' centres:

    r = hypot(col - (W - 1) / 2, row - (H - 1) / 2) / hypot((W - 1) / 2, (H - 1) / 2)
    level = min(floor(r * levels), levels - 1)

(the simulated camera's colour distortion grows with the same normalised radius, sim/camera.py).
Level l covers r in [l / levels, (l + 1) / levels); its cell centre is (l + 0.5) / levels. At 208 x 160
the middle of the long border is at r = 0.79 and of the short border at r = 0.61, so level 7 holds
the corners only.

File format (little-endian): a 32-byte header, then the cells in C order of (radius, Y, U, V).

    offset  size  field
    0       8     magic b"CERBCTAB"
    8       2     format version (1)
    10      2     header size in bytes (32)
    12      2     Y levels (16)
    14      2     U levels (64)
    16      2     V levels (64)
    18      2     radius levels (8, or 1 for a table without the radius input)
    20      2     colour classes (len(Colour); a file of fewer, written before classes were appended, loads)
    22      2     reserved (0)
    24      4     payload size in bytes
    28      4     CRC-32 (zlib) of the payload

`load` and `from_bytes` check every field and the checksum and raise ColourTableError naming the
file and what is wrong.
"""

from __future__ import annotations

import struct
import threading
import zlib
from collections.abc import Callable
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numba
import numpy as np

from player.vision.colours import NUM_COLOURS, Colour

if TYPE_CHECKING:
    from player.commands import CommandTable

Y_BITS, U_BITS, V_BITS = 4, 6, 6  # bits of each channel the table keeps
Y_LEVELS, U_LEVELS, V_LEVELS = 1 << Y_BITS, 1 << U_BITS, 1 << V_BITS
RADIUS_LEVELS = 8  # the report's three bits of radius
Y_STEP, U_STEP, V_STEP = 256 // Y_LEVELS, 256 // U_LEVELS, 256 // V_LEVELS  # channel levels per cell
RING_CELLS = Y_LEVELS * U_LEVELS * V_LEVELS  # cells of one radius level (64 Ki)

MAGIC = b"CERBCTAB"
VERSION = 1
_HEADER = struct.Struct("<8sHHHHHHHHII")
HEADER_SIZE = _HEADER.size  # 32 bytes

#: The table the player loads at start: trained from the simulator (`cerberus colour-table train`).
DEFAULT_TABLE_PATH = Path(__file__).resolve().parent.parent / "config" / "colour_table.ctab"


class ColourTableError(ValueError):
    """A colour table file or blob is malformed; the message names the source and the fault."""


def pixel_radius(width: int, height: int) -> np.ndarray:
    """Normalised radius (float32, height x width) of every pixel: 0 at the image centre, 1 at the corners."""
    if width < 1 or height < 1:
        raise ValueError(f"image size must be positive, got {width} x {height}")
    cx, cy = (width - 1) / 2, (height - 1) / 2
    rows, cols = np.mgrid[0:height, 0:width].astype(np.float64)
    half_diagonal = max(np.hypot(cx, cy), 0.5)  # a 1 x 1 image has radius 0 everywhere
    return (np.hypot(cols - cx, rows - cy) / half_diagonal).astype(np.float32)


def radius_level(radius: np.ndarray, levels: int) -> np.ndarray:
    """The radius level (int32, same shape) of normalised radii: min(floor(r * levels), levels - 1)."""
    return np.minimum((np.asarray(radius, dtype=np.float64) * levels).astype(np.int32), levels - 1)


def cell_centres(radius_levels: int) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """Input values at the centre of each cell, per axis: Y, U, V (channel levels) and radius (0..1)."""
    y = np.arange(Y_LEVELS) * Y_STEP + (Y_STEP - 1) / 2
    u = np.arange(U_LEVELS) * U_STEP + (U_STEP - 1) / 2
    v = np.arange(V_LEVELS) * V_STEP + (V_STEP - 1) / 2
    r = (np.arange(radius_levels) + 0.5) / radius_levels
    return y, u, v, r


@numba.njit(cache=True, nogil=True)
def _classify_kernel(yuv: np.ndarray, ring: np.ndarray, cells: np.ndarray, out: np.ndarray) -> None:  # pragma: no cover
    """out[i, j] = cells[ring[i, j] + (Y >> 4, U >> 2, V >> 2) as one index]; all arrays C-contiguous."""
    height, width = out.shape
    for i in range(height):
        for j in range(width):
            y, u, v = yuv[i, j, 0], yuv[i, j, 1], yuv[i, j, 2]
            index = ring[i, j] + ((y >> 4) << 12) + ((u >> 2) << 6) + (v >> 2)
            out[i, j] = cells[index]


class ColourTable:
    """A look-up table from (Y, U, V, radius level) to a Colour value; `classify(yuv)` labels a whole image.

    `cells` has shape (radius_levels, 16, 64, 64), uint8 Colour values. The table is immutable:
    a new table replaces it (set_colour_table), so a frame is always classified by one table.
    """

    def __init__(self, cells: np.ndarray) -> None:
        cells = np.asarray(cells)
        if cells.ndim != 4 or cells.shape[1:] != (Y_LEVELS, U_LEVELS, V_LEVELS) or cells.shape[0] < 1:
            raise ColourTableError(
                f"colour table cells must have shape (radius levels, {Y_LEVELS}, {U_LEVELS}, {V_LEVELS}), "
                f"got {cells.shape}"
            )
        if cells.dtype != np.uint8:
            raise ColourTableError(f"colour table cells must be uint8, got {cells.dtype}")
        if cells.size and int(cells.max()) >= NUM_COLOURS:
            raise ColourTableError(f"colour table cell value {int(cells.max())} is not a Colour (0..{NUM_COLOURS - 1})")
        self._cells = np.ascontiguousarray(cells).copy()
        self._cells.setflags(write=False)
        self._flat = self._cells.reshape(-1)
        self._rings: dict[tuple[int, int], np.ndarray] = {}
        self._rings_lock = threading.Lock()

    @classmethod
    def uniform(cls, colour: Colour = Colour.UNKNOWN, radius_levels: int = RADIUS_LEVELS) -> ColourTable:
        """A table that gives `colour` everywhere (a placeholder before training)."""
        return cls(np.full((radius_levels, Y_LEVELS, U_LEVELS, V_LEVELS), int(colour), np.uint8))

    # --- properties --------------------------------------------------------------

    @property
    def cells(self) -> np.ndarray:
        """The cells, read-only, shape (radius_levels, 16, 64, 64)."""
        return self._cells

    @property
    def radius_levels(self) -> int:
        """Radius levels (8; 1 for a table without the radius input)."""
        return int(self._cells.shape[0])

    @property
    def nbytes(self) -> int:
        """Bytes of the cells (512 KiB with 8 radius levels, 64 KiB with 1)."""
        return int(self._cells.nbytes)

    @property
    def checksum(self) -> int:
        """CRC-32 of the cells (as in the file header), to tell tables apart."""
        return zlib.crc32(self._flat.data) & 0xFFFFFFFF

    def describe(self) -> str:
        """One line for people: size, radius levels, checksum."""
        return f"{self.nbytes // 1024} KiB, {self.radius_levels} radius levels, crc32 {self.checksum:08x}"

    def __eq__(self, other: object) -> bool:
        return isinstance(other, ColourTable) and np.array_equal(self._cells, other._cells)

    __hash__ = None  # type: ignore[assignment]  # mutable-free but array-valued: not hashable

    # --- classification ----------------------------------------------------------

    def ring_offsets(self, width: int, height: int) -> np.ndarray:
        """Per pixel, the index of its radius level's first cell (int32, height x width); cached per size."""
        key = (width, height)
        ring = self._rings.get(key)
        if ring is None:
            levels = radius_level(pixel_radius(width, height), self.radius_levels)
            ring = np.ascontiguousarray(levels * RING_CELLS, dtype=np.int32)
            ring.setflags(write=False)
            with self._rings_lock:
                self._rings[key] = ring
        return ring

    def classify(self, yuv: np.ndarray, out: np.ndarray | None = None) -> np.ndarray:
        """The Colour value (uint8, H x W) of every pixel of an H x W x 3 uint8 YUV image."""
        if not isinstance(yuv, np.ndarray) or yuv.ndim != 3 or yuv.shape[2] != 3 or yuv.dtype != np.uint8:
            got = f"{getattr(yuv, 'shape', None)} {getattr(yuv, 'dtype', type(yuv).__name__)}"
            raise ValueError(f"classify: expected an H x W x 3 uint8 YUV image, got {got}")
        height, width = yuv.shape[:2]
        if out is None:
            out = np.empty((height, width), np.uint8)
        elif out.shape != (height, width) or out.dtype != np.uint8 or not out.flags.c_contiguous:
            raise ValueError(f"classify: out must be a C-contiguous uint8 array of shape {(height, width)}")
        _classify_kernel(np.ascontiguousarray(yuv), self.ring_offsets(width, height), self._flat, out)
        return out

    # --- files -------------------------------------------------------------------

    def to_bytes(self) -> bytes:
        """The table in the file format (header + cells)."""
        payload = self._flat.tobytes()
        header = _HEADER.pack(
            MAGIC, VERSION, HEADER_SIZE, Y_LEVELS, U_LEVELS, V_LEVELS, self.radius_levels, NUM_COLOURS, 0,
            len(payload), zlib.crc32(payload) & 0xFFFFFFFF,
        )
        return header + payload

    @classmethod
    def from_bytes(cls, data: bytes, source: str = "colour table data") -> ColourTable:
        """A table from the file format; ColourTableError naming `source` and the fault if malformed."""
        if not isinstance(data, (bytes, bytearray, memoryview)):
            raise ColourTableError(f"{source}: expected bytes, got {type(data).__name__}")
        data = bytes(data)
        if len(data) < HEADER_SIZE:
            raise ColourTableError(f"{source}: truncated: {len(data)} bytes, less than the {HEADER_SIZE}-byte header")
        magic, version, header_size, y, u, v, radius, classes, _reserved, size, crc = _HEADER.unpack_from(data)
        if magic != MAGIC:
            raise ColourTableError(f"{source}: not a colour table (magic {magic!r}, expected {MAGIC!r})")
        if version != VERSION:
            raise ColourTableError(f"{source}: format version {version} is not supported (this code reads {VERSION})")
        if header_size != HEADER_SIZE:
            raise ColourTableError(f"{source}: header size {header_size}, expected {HEADER_SIZE}")
        if (y, u, v) != (Y_LEVELS, U_LEVELS, V_LEVELS):
            raise ColourTableError(
                f"{source}: wrong dimensions Y x U x V = {y} x {u} x {v}, expected {Y_LEVELS} x {U_LEVELS} x {V_LEVELS}"
            )
        if radius not in (1, RADIUS_LEVELS):
            raise ColourTableError(f"{source}: {radius} radius levels, expected {RADIUS_LEVELS} (or 1)")
        if not 1 <= classes <= NUM_COLOURS:  # a table of fewer classes (before the uniforms) still means the same
            raise ColourTableError(f"{source}: {classes} colour classes, this player has {NUM_COLOURS}")
        expected = radius * RING_CELLS
        if size != expected:
            raise ColourTableError(f"{source}: header payload size {size}, but {radius} radius levels take {expected}")
        payload = data[HEADER_SIZE:]
        if len(payload) < expected:
            raise ColourTableError(f"{source}: truncated: {len(payload)} of {expected} payload bytes")
        if len(payload) > expected:
            raise ColourTableError(f"{source}: {len(payload) - expected} bytes of trailing data after the table")
        actual = zlib.crc32(payload) & 0xFFFFFFFF
        if actual != crc:
            raise ColourTableError(f"{source}: checksum mismatch (header {crc:08x}, data {actual:08x}): corrupt file")
        cells = np.frombuffer(payload, np.uint8).reshape(radius, Y_LEVELS, U_LEVELS, V_LEVELS)
        if cells.size and int(cells.max()) >= classes:
            raise ColourTableError(
                f"{source}: cell value {int(cells.max())} is not a Colour of the file's {classes} classes"
            )
        try:
            return cls(cells)
        except ColourTableError as exc:
            raise ColourTableError(f"{source}: {exc}") from None

    def save(self, path: str | Path) -> None:
        """Write the table to `path` (via a temporary file, so a reader never sees half a table)."""
        path = Path(path)
        tmp = path.with_name(path.name + ".tmp")
        tmp.write_bytes(self.to_bytes())
        tmp.replace(path)

    @classmethod
    def load(cls, path: str | Path) -> ColourTable:
        """Read a table file; ColourTableError naming the file if it is missing or malformed."""
        path = Path(path)
        try:
            data = path.read_bytes()
        except OSError as exc:
            raise ColourTableError(f"colour table {path}: cannot read: {exc.strerror or exc}") from None
        return cls.from_bytes(data, source=f"colour table {path}")


def load_colour_table(path: str | Path | None = None) -> ColourTable:
    """The table at `path`, or the shipped default (DEFAULT_TABLE_PATH) when None."""
    return ColourTable.load(DEFAULT_TABLE_PATH if path is None else path)


def add_colour_table_command(commands: CommandTable, install: Callable[[ColourTable], None]) -> None:
    """Register `set_colour_table {data: bytes}`: validate a table in the file format and `install` it.

    A malformed table is refused (a failed CommandResult naming the fault) and the old one stays.
    """

    def set_colour_table(data: bytes) -> tuple[str, Any]:
        """Replace the colour table with `data` (the table file's bytes)."""
        table = ColourTable.from_bytes(data, source="set_colour_table data")
        install(table)
        return f"colour table installed ({table.describe()})", {
            "radius_levels": table.radius_levels,
            "checksum": table.checksum,
        }

    commands.add("set_colour_table", set_colour_table)
