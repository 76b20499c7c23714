"""surgsync.clip.png_codec: the native PNG encoder through ctypes.

Every case round-trips through cv2.imdecode to the exact pixels. The tests that need the library
run whenever it can be found (SURGSYNC_PNG_LIB, LD_LIBRARY_PATH, CMAKE_PREFIX_PATH); when it
cannot, they fail under SURGSYNC_REQUIRE_NATIVE=1 (the test runner sets it) and skip otherwise.
"""
import ctypes.util
import logging
import os
import struct
import threading
import zlib

import cv2
import numpy as np
import pytest

from surgsync.clip import png_codec, writer
from surgsync.clip.errors import ClipFormatError

SIZES = [(1, 1), (2, 3), (17, 5), (33, 7), (1001, 3), (5, 700), (641, 481), (640, 480), (1280, 720),
         (1920, 1080)]
PATTERNS = ["noise", "flat", "gradient", "scene"]
EFFORTS = [png_codec.EFFORT_STORED, png_codec.EFFORT_FAST, png_codec.EFFORT_BEST]


def require_native():
    """The library, else a failure (SURGSYNC_REQUIRE_NATIVE=1 or a bad SURGSYNC_PNG_LIB) or a skip."""
    reason = png_codec.unavailable_reason()
    if reason is None:
        return png_codec.library()
    if os.environ.get("SURGSYNC_REQUIRE_NATIVE") == "1":
        pytest.fail(f"SURGSYNC_REQUIRE_NATIVE=1 but the native PNG encoder is missing: {reason}")
    if os.environ.get(png_codec.LIBRARY_ENV):
        pytest.fail(f"{png_codec.LIBRARY_ENV} is set but unusable: {reason}")
    pytest.skip(reason)


def scene(width: int, height: int, seed: int = 5) -> np.ndarray:
    """Like the simulator's frames: soft blotches with grain, a flat shaft and disc, a stripe."""
    rng = np.random.default_rng(seed)
    coarse = rng.random((max(2, height // 24), max(2, width // 24)), dtype=np.float32)
    shade = cv2.resize(coarse, (width, height), interpolation=cv2.INTER_CUBIC)
    shade = np.clip(0.8 * shade + 0.2 * rng.random((height, width), dtype=np.float32), 0, 1)
    image = np.stack([80 + 50 * shade, 70 + 50 * shade, 160 + 70 * shade], axis=2).astype(np.uint8)
    t = max(1, width // 100)
    cv2.line(image, (0, height // 4), (width // 3, height // 2), (50, 50, 50), 2 * t)
    cv2.circle(image, (width // 3, height // 2), 3 * t, (255, 255, 0), cv2.FILLED)
    image[:max(1, height // 60), ::2] = 255
    return image


def make_image(pattern: str, width: int, height: int) -> np.ndarray:
    if pattern == "noise":
        return np.random.default_rng(width * 7919 + height).integers(0, 256, (height, width, 3), np.uint8)
    if pattern == "flat":
        return np.full((height, width, 3), (37, 180, 90), np.uint8)
    if pattern == "gradient":
        y, x = np.mgrid[0:height, 0:width]
        return np.stack([x % 256, y % 256, ((x + 2 * y) // 3) % 256], axis=2).astype(np.uint8)
    return scene(width, height)


def chunks(png: bytes):
    """(type, data) of each chunk, checking signature and CRCs."""
    assert png[:8] == b"\x89PNG\r\n\x1a\n"
    pos = 8
    while pos < len(png):
        length, kind = struct.unpack(">I4s", png[pos:pos + 8])
        data = png[pos + 8:pos + 8 + length]
        (crc,) = struct.unpack(">I", png[pos + 8 + length:pos + 12 + length])
        assert crc == zlib.crc32(kind + data), f"bad CRC of {kind}"
        yield kind, data
        pos += 12 + length


def assert_round_trip(png: bytes, image: np.ndarray) -> None:
    kinds = [kind for kind, _ in chunks(png)]
    assert kinds[0] == b"IHDR" and kinds[-1] == b"IEND"
    idat = b"".join(data for kind, data in chunks(png) if kind == b"IDAT")
    height, width = image.shape[:2]
    assert len(zlib.decompress(idat)) == height * (1 + 3 * width)  # zlib checks the Adler-32
    decoded = cv2.imdecode(np.frombuffer(png, np.uint8), cv2.IMREAD_UNCHANGED)
    assert decoded is not None, "cv2.imdecode failed"
    assert decoded.dtype == np.uint8 and decoded.shape == image.shape
    if not np.array_equal(decoded, image):
        row, col, channel = np.argwhere(decoded != image)[0]
        pytest.fail(f"first difference at row {row}, column {col}, channel {channel}")


@pytest.mark.parametrize("width,height", SIZES)
@pytest.mark.parametrize("pattern", PATTERNS)
def test_every_pattern_size_and_effort_round_trips(pattern, width, height):
    require_native()
    image = make_image(pattern, width, height)
    for effort in EFFORTS:
        assert_round_trip(png_codec.encode_png_bgr(image, effort), image)


def test_strided_and_flipped_arrays_round_trip():
    require_native()
    big = scene(800, 300)
    for view in (big[7:218, 13:530], big[:, ::2], big[::-1], big[::-1, ::-1], big.transpose(1, 0, 2)):
        for effort in EFFORTS:
            assert_round_trip(png_codec.encode_png_bgr(view, effort), np.ascontiguousarray(view))


def test_all_zero_but_one_byte():
    require_native()
    for width in (1, 3, 86, 87, 1000, 4099):
        image = np.zeros((2, width, 3), np.uint8)
        image[1, width // 2, 1] = 200
        for effort in EFFORTS:
            assert_round_trip(png_codec.encode_png_bgr(image, effort), image)


def test_fibonacci_frequencies_need_the_length_limit():
    require_native()
    counts, values = [1, 1], []
    while len(counts) < 22:
        counts.append(counts[-1] + counts[-2])
    for value, count in enumerate(counts, start=1):
        values += [value] * count
    values += [1] * (-len(values) % 3)
    image = np.array(values, np.uint8).reshape(1, -1, 3)
    for effort in (png_codec.EFFORT_FAST, png_codec.EFFORT_BEST):
        png = png_codec.encode_png_bgr(image, effort)
        assert_round_trip(png, image)
        assert len(png) < len(values) // 2


def test_smooth_image_compresses():
    require_native()
    image = scene(1920, 1080)
    raw = image.size
    ratios = {effort: raw / len(png_codec.encode_png_bgr(image, effort)) for effort in EFFORTS}
    assert ratios[png_codec.EFFORT_FAST] >= 1.6
    assert ratios[png_codec.EFFORT_BEST] >= ratios[png_codec.EFFORT_FAST]
    assert ratios[png_codec.EFFORT_STORED] == pytest.approx(1.0, abs=0.01)


def test_threads_encode_independently():
    require_native()
    images = [scene(640, 480, seed) for seed in range(4)]
    expected = [png_codec.encode_png_bgr(image) for image in images]
    results = [None] * 4

    def work(i):
        for _ in range(3):
            results[i] = png_codec.encode_png_bgr(images[i])

    threads = [threading.Thread(target=work, args=(i,)) for i in range(4)]
    for thread in threads:
        thread.start()
    for thread in threads:
        thread.join()
    assert results == expected


def test_bad_input_says_why():
    require_native()
    image = make_image("gradient", 8, 4)
    with pytest.raises(png_codec.PngEncodeError, match=r"effort must be 0\.\.2, got 3"):
        png_codec.encode_png_bgr(image, 3)
    with pytest.raises(png_codec.PngEncodeError, match="must be positive, got 0x4"):
        png_codec.encode_png_bgr(image[:, :0], 1)
    with pytest.raises(ValueError, match="8-bit 3-channel BGR"):
        png_codec.encode_png_bgr(image.astype(np.uint16))
    with pytest.raises(ValueError, match="8-bit 3-channel BGR"):
        png_codec.encode_png_bgr(image[:, :, 0])


def test_writer_uses_the_native_encoder():
    require_native()
    image = scene(320, 240)
    assert writer.encode_png(image) == png_codec.encode_png_bgr(image, png_codec.EFFORT_BEST)
    assert writer.encode_png(image, compression=0) == png_codec.encode_png_bgr(image, png_codec.EFFORT_STORED)
    assert writer.encode_png(image, effort=1) == png_codec.encode_png_bgr(image, png_codec.EFFORT_FAST)
    with pytest.raises(ClipFormatError, match="effort must be 0"):
        writer.encode_png(image, effort=7)


# Without the library (these always run).

@pytest.fixture
def no_library(monkeypatch, tmp_path):
    monkeypatch.delenv(png_codec.LIBRARY_ENV, raising=False)
    monkeypatch.setenv("LD_LIBRARY_PATH", str(tmp_path / "ld"))
    monkeypatch.setenv("CMAKE_PREFIX_PATH", str(tmp_path / "prefix"))
    monkeypatch.setattr(ctypes.util, "find_library", lambda name: None)
    return tmp_path


def test_missing_library_lists_where_it_looked(no_library):
    assert not png_codec.available()
    with pytest.raises(png_codec.PngLibraryNotFoundError) as info:
        png_codec.encode_png_bgr(np.zeros((2, 2, 3), np.uint8))
    message = str(info.value)
    assert str(no_library / "ld") in message and str(no_library / "prefix" / "lib") in message
    assert png_codec.LIBRARY_ENV in message and "\n" not in message


def test_bad_override_says_so(monkeypatch, tmp_path):
    monkeypatch.setenv(png_codec.LIBRARY_ENV, str(tmp_path / "nope.so"))
    with pytest.raises(png_codec.PngLibraryNotFoundError, match="nope.so is not a file"):
        png_codec.library()


def test_writer_falls_back_to_opencv_and_logs_once(no_library, monkeypatch, caplog):
    monkeypatch.setattr(writer, "_fallback_logged", False)
    image = scene(64, 48)
    with caplog.at_level(logging.WARNING, logger="surgsync.clip"):
        first = writer.encode_png(image)
        writer.encode_png(image)
    warnings = [r for r in caplog.records if "falling back to cv2.imencode" in r.getMessage()]
    assert len(warnings) == 1 and "libsurgsync_png.so not found" in warnings[0].getMessage()
    assert np.array_equal(cv2.imdecode(np.frombuffer(first, np.uint8), cv2.IMREAD_UNCHANGED), image)
