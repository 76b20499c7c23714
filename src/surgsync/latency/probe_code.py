"""The on-screen code of the host clock, and its decoder for camera images.

The code carries the same 88 bits as the simulator's time-code stripe (sync ``10110010``, the time
as 64 bits, CRC-16/CCITT-FALSE; surgsync.sim.ground_truth), laid out for a camera filming a screen:

    quiet zone (white, >= 1 cell)
    +---------------------------------------------+
    | ring: black, 1 cell thick (the fiducial)    |   field: 15 x 12 cells
    |  +---------------------------------------+  |
    |  | gap: white, 1 cell                    |  |
    |  |  +---------------------------------+  |  |
    |  |  | 11 x 8 data cells, row-major:   |  |  |
    |  |  | cell i = bit i of the stripe    |  |  |
    |  |  | (white 1, black 0)              |  |  |

Decoding (``decode_display_time``) first tries the simulator's stripe at its fixed position (the top
H/48 rows; a simulator frame is "a camera filming a zero-latency display"), then looks for the
screen code: the image (at most 960 px wide) is blurred and thresholded (Otsu, then adaptive), every
convex quadrilateral contour of at least 1/64 of the image is a candidate border, largest first;
its corners are refined by fitting a line to each side. The field may lie on the border in 8 ways
(4 rotations, mirrored or not): two warps to the canonical field (its long side along either pair
of sides), the others are flips of the sampled cells. Each cell's level is the mean of its central
half; a cell is white when brighter than halfway between the ring (black) and the gap (white) -
the medians of the whole ring and gap, or, if that fails, the ring and gap cells nearest to it
(uneven lighting). Only a reading whose sync pattern and CRC match is accepted, so a frame showing
the top of one code and the bottom of the next (a screen refresh or a rolling shutter caught
mid-way) is rejected rather than misread.
"""
from __future__ import annotations

import enum
from dataclasses import dataclass
from typing import Iterator, List, Optional, Sequence, Tuple

import cv2
import numpy as np

from surgsync.sim.ground_truth import (TIME_CODE_CELLS, TIME_CODE_CRC_CELLS, TIME_CODE_DATA_CELLS,
                                       TIME_CODE_SYNC, TimeCodeError, crc16_ccitt,
                                       decode_capture_time_ns)

GRID_COLUMNS = 11
GRID_ROWS = 8
RING_CELLS = 1       # black border, the fiducial the decoder finds
GAP_CELLS = 1        # white between the border and the data cells
QUIET_CELLS = 1      # white around the border on screen (at least)
BORDER_CELLS = RING_CELLS + GAP_CELLS
FIELD_COLUMNS = GRID_COLUMNS + 2 * BORDER_CELLS  # 15
FIELD_ROWS = GRID_ROWS + 2 * BORDER_CELLS        # 12
MIN_SCREEN_CELL_PX = 4
MAX_SEARCH_WIDTH_PX = 960      # larger images are downscaled before the search
MIN_CODE_AREA_FRACTION = 1 / 64  # smallest border searched for (docs advise >= 1/4)
MAX_CANDIDATES = 6             # quadrilaterals tried per thresholding, largest first
MIN_CONTRAST = 40.0            # grey levels between the ring and the gap
SAMPLE_CELL_PX = (4, 16)       # canonical cell size range for sampling

assert GRID_COLUMNS * GRID_ROWS == TIME_CODE_CELLS


class ProbeCodeError(ValueError):
    """No readable code in an image; ``reason`` says whether none was found or its check failed."""

    def __init__(self, reason: "CodeFailure", message: str):
        super().__init__(message)
        self.reason = reason


class CodeFailure(enum.Enum):
    NOT_FOUND = "no code found"
    CHECK_FAILED = "code found but its check failed"


class CodeSource(enum.Enum):
    SCREEN = "screen"   # the probe's on-screen code, found in a camera image
    STRIPE = "stripe"   # the simulator's time-code stripe


@dataclass(frozen=True)
class Decoded:
    t_ns: int           # the host time the code shows (CLOCK_REALTIME, int ns)
    source: CodeSource


def time_code_bits(t_ns: int) -> Tuple[int, ...]:
    """The 88 bits of the code for t_ns: the simulator stripe's, cell for cell."""
    value = int(t_ns) & ((1 << 64) - 1)
    crc = crc16_ccitt(value.to_bytes(8, "big"))
    data = tuple((value >> (TIME_CODE_DATA_CELLS - 1 - i)) & 1 for i in range(TIME_CODE_DATA_CELLS))
    check = tuple((crc >> (TIME_CODE_CRC_CELLS - 1 - i)) & 1 for i in range(TIME_CODE_CRC_CELLS))
    return tuple(TIME_CODE_SYNC) + data + check


def time_from_bits(bits: Sequence[int]) -> Optional[int]:
    """t_ns of 88 bits whose sync and CRC match, else None."""
    bits = tuple(int(b) for b in bits)
    if len(bits) != TIME_CODE_CELLS or bits[:len(TIME_CODE_SYNC)] != tuple(TIME_CODE_SYNC):
        return None
    value = 0
    for bit in bits[len(TIME_CODE_SYNC):len(TIME_CODE_SYNC) + TIME_CODE_DATA_CELLS]:
        value = (value << 1) | bit
    t_ns = value - (1 << 64) if value >= (1 << 63) else value
    return t_ns if time_code_bits(t_ns) == bits else None


# --- rendering ------------------------------------------------------------------------------

Rect = Tuple[int, int, int, int]  # x, y, width, height (px)


@dataclass(frozen=True)
class ScreenLayout:
    """Where the code goes on a screen of width_px x height_px: the largest whole cell size that
    keeps a quiet zone of one cell, centred."""
    width_px: int
    height_px: int
    cell_px: int
    x0_px: int  # the border's outer top-left corner
    y0_px: int

    @property
    def field_rect(self) -> Rect:
        return (self.x0_px, self.y0_px, FIELD_COLUMNS * self.cell_px, FIELD_ROWS * self.cell_px)

    def ring_rects(self) -> List[Rect]:
        x, y, w, h = self.field_rect
        t = RING_CELLS * self.cell_px
        return [(x, y, w, t), (x, y + h - t, w, t), (x, y + t, t, h - 2 * t), (x + w - t, y + t, t, h - 2 * t)]

    def cell_rect(self, index: int) -> Rect:
        row, column = divmod(index, GRID_COLUMNS)
        return (self.x0_px + (BORDER_CELLS + column) * self.cell_px,
                self.y0_px + (BORDER_CELLS + row) * self.cell_px, self.cell_px, self.cell_px)

    def black_rects(self, t_ns: int) -> List[Rect]:
        """Everything drawn black for t_ns (the rest is white): the ring and the 0 bits."""
        return self.ring_rects() + [self.cell_rect(i) for i, bit in enumerate(time_code_bits(t_ns))
                                    if not bit]

    @property
    def text_rect(self) -> Rect:
        """The larger free band outside the quiet zone (under the code, or right of it), for a
        status line; may be empty."""
        top = self.y0_px + (FIELD_ROWS + QUIET_CELLS) * self.cell_px
        left = self.x0_px + (FIELD_COLUMNS + QUIET_CELLS) * self.cell_px
        bottom_band = (0, top, self.width_px, max(0, self.height_px - top))
        right_band = (left, 0, max(0, self.width_px - left), self.height_px)
        return max(bottom_band, right_band, key=lambda r: r[2] * r[3])


def screen_layout(width_px: int, height_px: int) -> ScreenLayout:
    cell = min(int(width_px) // (FIELD_COLUMNS + 2 * QUIET_CELLS),
               int(height_px) // (FIELD_ROWS + 2 * QUIET_CELLS))
    if cell < MIN_SCREEN_CELL_PX:
        raise ValueError(f"a {width_px}x{height_px} px window is too small for the code: at least "
                         f"{(FIELD_COLUMNS + 2 * QUIET_CELLS) * MIN_SCREEN_CELL_PX}x"
                         f"{(FIELD_ROWS + 2 * QUIET_CELLS) * MIN_SCREEN_CELL_PX} px")
    return ScreenLayout(int(width_px), int(height_px), cell,
                        (int(width_px) - FIELD_COLUMNS * cell) // 2, (int(height_px) - FIELD_ROWS * cell) // 2)


def render_screen_code(t_ns: int, width_px: int, height_px: int) -> np.ndarray:
    """The window's picture for t_ns as an 8-bit grey image (what display.py paints)."""
    image = np.full((int(height_px), int(width_px)), 255, np.uint8)
    for x, y, w, h in screen_layout(width_px, height_px).black_rects(t_ns):
        image[y:y + h, x:x + w] = 0
    return image


# --- decoding -------------------------------------------------------------------------------

def decode_display_time_ns(image: np.ndarray) -> int:
    """The host time shown in a camera image (screen code or simulator stripe); ProbeCodeError."""
    return decode_display_time(image).t_ns


def decode_display_time(image: np.ndarray) -> Decoded:
    image = np.asarray(image)
    if image.dtype != np.uint8 or image.ndim not in (2, 3) or image.size == 0 or (
            image.ndim == 3 and image.shape[2] not in (1, 3, 4)):
        raise ValueError("expected a non-empty 8-bit grey, BGR or BGRA image")
    gray = _gray(image)
    stripe = _decode_stripe(gray)
    if stripe is not None:
        return Decoded(stripe, CodeSource.STRIPE)
    return Decoded(_decode_screen_code(gray), CodeSource.SCREEN)


def _gray(image: np.ndarray) -> np.ndarray:
    if image.ndim == 2:
        return image
    if image.shape[2] == 1:
        return image[:, :, 0]
    return cv2.cvtColor(image, cv2.COLOR_BGR2GRAY if image.shape[2] == 3 else cv2.COLOR_BGRA2GRAY)


def _decode_stripe(gray: np.ndarray) -> Optional[int]:
    if gray.shape[1] < 2 * TIME_CODE_CELLS:
        return None
    try:  # the simulator's decoder wants 3 channels: a read-only view, no copy
        return decode_capture_time_ns(np.broadcast_to(gray[:, :, None], gray.shape + (3,)))
    except TimeCodeError:
        return None


def _decode_screen_code(gray: np.ndarray) -> int:
    if gray.shape[1] > MAX_SEARCH_WIDTH_PX:
        scale = MAX_SEARCH_WIDTH_PX / gray.shape[1]
        gray = cv2.resize(gray, (MAX_SEARCH_WIDTH_PX, max(1, int(round(gray.shape[0] * scale)))),
                          interpolation=cv2.INTER_AREA)
    smooth = cv2.GaussianBlur(gray, (5, 5), 0)
    min_area = MIN_CODE_AREA_FRACTION * gray.shape[0] * gray.shape[1]
    found_border = False
    tried = []
    for binary in _binarizations(smooth):
        for corners in _quadrilaterals(binary, min_area)[:MAX_CANDIDATES]:
            if any(np.abs(corners - other).max() < 2.0 for other in tried):
                continue  # the same border from the other thresholding
            tried.append(corners)
            for ordered in _two_orientations(corners):
                levels = _cell_levels(smooth, ordered)
                if levels is None:
                    continue
                found_border = True
                for flipped in (levels, levels[:, ::-1], levels[::-1, :], levels[::-1, ::-1]):
                    for bits in _bit_readings(flipped):
                        t_ns = time_from_bits(bits)
                        if t_ns is not None:
                            return t_ns
    if found_border:
        raise ProbeCodeError(CodeFailure.CHECK_FAILED,
                             "code found but its check failed (blurred, or caught mid-refresh)")
    raise ProbeCodeError(CodeFailure.NOT_FOUND, "no code found: point the camera at the screen; "
                                                "the code must fill at least 1/4 of the image")


def _binarizations(smooth: np.ndarray) -> Iterator[np.ndarray]:
    """Dark = 255: the ring is foreground. Otsu first; adaptive for uneven lighting."""
    _, otsu = cv2.threshold(smooth, 0, 255, cv2.THRESH_BINARY_INV | cv2.THRESH_OTSU)
    yield otsu
    block = max(15, (min(smooth.shape) // 6) | 1)
    yield cv2.adaptiveThreshold(smooth, 255, cv2.ADAPTIVE_THRESH_MEAN_C, cv2.THRESH_BINARY_INV, block, 10)


def _quadrilaterals(binary: np.ndarray, min_area: float) -> List[np.ndarray]:
    contours, _ = cv2.findContours(binary, cv2.RETR_LIST, cv2.CHAIN_APPROX_NONE)
    quads = []
    for contour in contours:
        area = cv2.contourArea(contour)
        if area < min_area:
            continue
        approx = cv2.approxPolyDP(contour, 0.03 * cv2.arcLength(contour, True), True)
        if len(approx) != 4 or not cv2.isContourConvex(approx):
            continue
        quads.append((area, _refine_corners(contour.reshape(-1, 2), approx.reshape(4, 2))))
    quads.sort(key=lambda q: -q[0])
    return [q[1] for q in quads]


def _refine_corners(points: np.ndarray, approx: np.ndarray) -> np.ndarray:
    """Corners as the intersections of lines fitted to the middle of each side (blur rounds the
    contour's corners; the sides stay straight). Falls back to the polygon's vertices."""
    index = [int(np.argmin(((points - v) ** 2).sum(axis=1))) for v in approx]
    count = len(points)
    lines = []
    for k in range(4):
        start, end = index[k], index[(k + 1) % 4]
        length = (end - start) % count
        if length < 8:
            return approx.astype(np.float32)
        side = points[[(start + j) % count for j in range(length // 5, length - length // 5 + 1)]]
        vx, vy, x0, y0 = cv2.fitLine(side.astype(np.float32), cv2.DIST_L2, 0, 0.01, 0.01).ravel()
        lines.append((np.array([x0, y0], float), np.array([vx, vy], float)))
    corners = []
    for k in range(4):
        (p, d), (q, e) = lines[(k - 1) % 4], lines[k]
        matrix = np.array([[d[0], -e[0]], [d[1], -e[1]]])
        if abs(np.linalg.det(matrix)) < 1e-6:
            return approx.astype(np.float32)
        s = np.linalg.solve(matrix, q - p)[0]
        corners.append(p + s * d)
    corners = np.array(corners, np.float32)
    if np.abs(corners - approx).max() > 0.1 * np.sqrt(cv2.contourArea(approx.astype(np.float32))):
        return approx.astype(np.float32)
    return corners


def _two_orientations(corners: np.ndarray) -> Iterator[np.ndarray]:
    """The corners in clockwise order (y down) from corner 0, then from corner 1: the field's
    15-cell side along either pair of opposite sides. The other 6 ways the field can lie on the
    border (rotated by 180 degrees, mirrored) are flips of the sampled cells."""
    x, y = corners[:, 0], corners[:, 1]
    signed_area = 0.5 * float(np.dot(x, np.roll(y, -1)) - np.dot(y, np.roll(x, -1)))
    clockwise = corners if signed_area > 0 else corners[::-1]
    yield clockwise
    yield np.roll(clockwise, -1, axis=0)


def _cell_levels(smooth: np.ndarray, corners: np.ndarray) -> Optional[np.ndarray]:
    """FIELD_ROWS x FIELD_COLUMNS mean grey levels of each cell's central half; None when the ring
    is not darker than the gap by MIN_CONTRAST (not the border)."""
    side_px = max(np.linalg.norm(corners[1] - corners[0]) / FIELD_COLUMNS,
                  np.linalg.norm(corners[3] - corners[0]) / FIELD_ROWS)
    cell = int(min(SAMPLE_CELL_PX[1], max(SAMPLE_CELL_PX[0], round(side_px))))
    width, height = FIELD_COLUMNS * cell, FIELD_ROWS * cell
    target = np.array([[0, 0], [width, 0], [width, height], [0, height]], np.float32)
    warp = cv2.getPerspectiveTransform(corners.astype(np.float32), target)
    field = cv2.warpPerspective(smooth, warp, (width, height), flags=cv2.INTER_LINEAR).astype(np.float64)
    inner = slice(cell // 4, cell - cell // 4)
    levels = field.reshape(FIELD_ROWS, cell, FIELD_COLUMNS, cell)[:, inner, :, inner].mean(axis=(1, 3))
    if np.median(_gap(levels)) - np.median(_ring(levels)) < MIN_CONTRAST:
        return None
    return levels


def _ring(levels: np.ndarray) -> np.ndarray:
    return np.concatenate([levels[0, :], levels[-1, :], levels[1:-1, 0], levels[1:-1, -1]])


def _gap(levels: np.ndarray) -> np.ndarray:
    inner = levels[1:-1, 1:-1]
    return np.concatenate([inner[0, :], inner[-1, :], inner[1:-1, 0], inner[1:-1, -1]])


def _bit_readings(levels: np.ndarray) -> Iterator[np.ndarray]:
    grid = levels[BORDER_CELLS:-BORDER_CELLS, BORDER_CELLS:-BORDER_CELLS]
    threshold = 0.5 * (np.median(_ring(levels)) + np.median(_gap(levels)))
    yield (grid > threshold).astype(int).ravel()
    # Local references: the ring and gap cells in the same row (left, right) and column (top,
    # bottom), weighted by the inverse of their distance in cells.
    rows, columns = np.mgrid[0:GRID_ROWS, 0:GRID_COLUMNS]
    r, c = rows + BORDER_CELLS, columns + BORDER_CELLS
    last_r, last_c = FIELD_ROWS - 1, FIELD_COLUMNS - 1

    def weighted(refs):
        total = sum(w for _, w in refs)
        return sum(level * w for level, w in refs) / total

    white = weighted([(levels[r, 1], 1.0 / (c - 1)), (levels[r, last_c - 1], 1.0 / (last_c - 1 - c)),
                      (levels[1, c], 1.0 / (r - 1)), (levels[last_r - 1, c], 1.0 / (last_r - 1 - r))])
    black = weighted([(levels[r, 0], 1.0 / c), (levels[r, last_c], 1.0 / (last_c - c)),
                      (levels[0, c], 1.0 / r), (levels[last_r, c], 1.0 / (last_r - r))])
    yield (grid > 0.5 * (white + black)).astype(int).ravel()
