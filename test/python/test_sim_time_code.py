"""Time-code stripe: Python encoder/decoder round trip, through PNG, JPEG and resizing."""
import cv2
import numpy as np
import pytest

from surgsync.sim.ground_truth import (TimeCodeError, crc16_ccitt, decode_capture_time_ns,
                                       encode_time_code)

TIMES_NS = [0, 1, -1, 1_796_000_000_123_456_789, 2**63 - 1, -2**63]


def _frame(t_ns, width=1920, height=1080, seed=0):
    rng = np.random.default_rng(seed)
    image = rng.integers(60, 230, size=(height, width, 3), dtype=np.uint8)
    encode_time_code(t_ns, image)
    return image


def _through(image, ext, params=()):
    ok, data = cv2.imencode(ext, image, list(params))
    assert ok
    return cv2.imdecode(data, cv2.IMREAD_COLOR)


@pytest.mark.parametrize("t_ns", TIMES_NS)
def test_round_trip_is_exact(t_ns):
    assert decode_capture_time_ns(_frame(t_ns)) == t_ns


@pytest.mark.parametrize("t_ns", TIMES_NS)
@pytest.mark.parametrize("ext,params", [(".png", ()), (".jpg", (cv2.IMWRITE_JPEG_QUALITY, 80)),
                                        (".jpg", (cv2.IMWRITE_JPEG_QUALITY, 50))])
def test_survives_png_and_jpeg(t_ns, ext, params):
    assert decode_capture_time_ns(_through(_frame(t_ns), ext, params)) == t_ns


@pytest.mark.parametrize("size", [(960, 540), (640, 360), (1280, 1024)])
def test_survives_resize_then_jpeg(size):
    t_ns = 1_796_000_000_987_654_321
    small = cv2.resize(_frame(t_ns), size, interpolation=cv2.INTER_AREA)
    assert decode_capture_time_ns(_through(small, ".jpg", (cv2.IMWRITE_JPEG_QUALITY, 80))) == t_ns


def test_damaged_stripe_fails_the_check_code():
    image = _frame(1_796_000_000_000_000_000)
    x0, x1 = 40 * 1920 // 88, 41 * 1920 // 88
    image[:22, x0:x1] = 255 - image[:22, x0:x1]
    with pytest.raises(TimeCodeError, match="check code"):
        decode_capture_time_ns(image)


def test_frame_without_stripe_raises_a_clear_error():
    plain = np.random.default_rng(1).integers(60, 230, size=(480, 640, 3), dtype=np.uint8)
    with pytest.raises(TimeCodeError, match="no stripe"):
        decode_capture_time_ns(plain)
    with pytest.raises(TimeCodeError, match="3-channel"):
        decode_capture_time_ns(np.zeros((480, 640), np.uint8))


def test_crc_matches_the_standard_check_value():
    assert crc16_ccitt(b"123456789") == 0x29B1
