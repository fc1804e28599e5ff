"""ROS message fields to tauframe types: image encodings, stamps, frames, omega."""

from __future__ import annotations

import math

import cv2
import numpy as np
import pytest

from tauframe.ros.convert import (
    OmegaWindow,
    camera_from_base,
    compressed_format,
    grey_from_compressed,
    grey_from_raw,
    quaternion_from_yaw,
    s_to_stamp,
    stamp_to_s,
    yaw_from_quaternion,
)

RNG = np.random.default_rng(3)
BGR = RNG.integers(0, 256, (24, 32, 3), dtype=np.uint8)
GREY = cv2.cvtColor(BGR, cv2.COLOR_BGR2GRAY)


def test_convert_mono8_honours_row_padding() -> None:
    padded = np.zeros((24, 40), np.uint8)
    padded[:, :32] = GREY
    out = grey_from_raw("mono8", 24, 32, 40, padded.tobytes())
    assert out.shape == (24, 32) and np.array_equal(out, GREY)


@pytest.mark.parametrize("encoding", ["bgr8", "rgb8"])
def test_convert_colour_encodings_give_the_same_grey(encoding: str) -> None:
    pixels = BGR if encoding == "bgr8" else BGR[:, :, ::-1]
    data = np.ascontiguousarray(pixels).tobytes()
    out = grey_from_raw(encoding, 24, 32, 96, memoryview(data))
    assert np.array_equal(out, GREY)


def test_convert_unsupported_encoding_is_named() -> None:
    with pytest.raises(
        ValueError, match=r"unsupported image encoding 'bayer_rggb8' \(supported: mono8"
    ):
        grey_from_raw("bayer_rggb8", 24, 32, 32, bytes(24 * 32))


def test_convert_short_image_data_is_reported() -> None:
    with pytest.raises(ValueError, match="has 100 bytes, expected step\\*height = 768"):
        grey_from_raw("mono8", 24, 32, 32, bytes(100))


@pytest.mark.parametrize(("fmt", "ext"), [("jpeg", ".jpg"), ("rgb8; png compressed bgr8", ".png")])
def test_convert_compressed_formats_decode(fmt: str, ext: str) -> None:
    ok, enc = cv2.imencode(ext, BGR)
    assert ok
    out = grey_from_compressed(fmt, enc.tobytes())
    assert out.shape == GREY.shape
    # OpenCV's PNG reader converts to grey with its own rounding (±1 level)
    tolerance = 1 if ext == ".png" else 12
    assert np.abs(out.astype(int) - GREY.astype(int)).max() <= tolerance


def test_convert_unsupported_compressed_format_is_named() -> None:
    with pytest.raises(ValueError, match="unsupported compressed format 'theora'"):
        compressed_format("theora")
    with pytest.raises(ValueError, match="cannot decode"):
        grey_from_compressed("png", b"not a png")


def test_convert_stamps_round_trip_with_nanosec_in_range() -> None:
    assert s_to_stamp(12.5) == (12, 500_000_000)
    assert s_to_stamp(-0.25) == (-1, 750_000_000)
    sec, ns = s_to_stamp(1_700_000_000.123456789)
    assert sec == 1_700_000_000 and abs(ns - 123_456_789) < 300
    assert stamp_to_s(*s_to_stamp(3.000000001)) == pytest.approx(3.000000001, abs=1e-9)


def test_convert_yaw_quaternion_round_trip() -> None:
    for yaw in (-3.0, -0.5, 0.0, 1.2, 3.1):
        assert yaw_from_quaternion(*quaternion_from_yaw(yaw)) == pytest.approx(yaw)


def test_convert_forward_camera_maps_yaw_rate_to_minus_y() -> None:
    """The issue's convention: base z-up yaw rate wz -> omega_cam = (0, -wz, 0)."""
    R = camera_from_base((0.0, 0.0, 0.0))
    assert R @ np.array([0.0, 0.0, 0.7]) == pytest.approx([0.0, -0.7, 0.0])
    # base forward is the optical axis, base left is image left (-x)
    assert R @ np.array([1.0, 0.0, 0.0]) == pytest.approx([0.0, 0.0, 1.0])
    assert R @ np.array([0.0, 1.0, 0.0]) == pytest.approx([-1.0, 0.0, 0.0])


def test_convert_mount_rotation_is_applied() -> None:
    """A camera looking left (yaw 90 deg) sees base forward as image right, and a yaw
    rate still turns about the image's vertical axis."""
    R = camera_from_base((0.0, 0.0, 90.0))
    assert R @ np.array([1.0, 0.0, 0.0]) == pytest.approx([1.0, 0.0, 0.0], abs=1e-12)
    assert R @ np.array([0.0, 0.0, 0.4]) == pytest.approx([0.0, -0.4, 0.0], abs=1e-12)
    tilted = camera_from_base((0.0, 30.0, 0.0))  # pitched down 30 deg
    w = tilted @ np.array([0.0, 0.0, 1.0])
    # the up axis seen from a camera looking 30 deg down: mostly -y, partly -z
    assert w == pytest.approx([0.0, -math.cos(math.radians(30)), -math.sin(math.radians(30))])


def test_convert_omega_window_averages_since_last_frame() -> None:
    win = OmegaWindow()
    assert win.take() is None
    win.add(np.array([0.0, 0.0, 1.0]))
    win.add(np.array([0.0, 0.0, 3.0]))
    assert win.take() == pytest.approx([0.0, 0.0, 2.0])
    assert win.take() == pytest.approx([0.0, 0.0, 2.0])  # no new sample: repeat
    win.add(np.array([1.0, 0.0, 0.0]))
    assert win.take() == pytest.approx([1.0, 0.0, 0.0])
