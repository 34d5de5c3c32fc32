"""The device payloads: a JSON header and raw array bytes; the interfaces' dataclasses read back bit for bit."""

from __future__ import annotations

import json

import numpy as np
import pytest

from skiros.device.interfaces import (
    CameraIntrinsics,
    JointTrajectory,
    Motion,
    MotionStatus,
    OperatorReport,
    RGBDFrame,
)
from skiros.remote.device_payloads import build, decode, encode, fields_of, pose_from, read_error
from skiros.remote.errors import DeviceRequestError
from skiros.world.pose import Pose


def round_trip(obj: object) -> object:
    arrays: dict[str, np.ndarray] = {}
    attachment, payload = encode({"value": fields_of(obj, arrays, "v.")}, arrays)
    message = decode(attachment, payload, "test")
    return build(type(obj), message.header["value"], message.arrays, "value")


def test_a_camera_frame_travels_as_raw_bytes_and_comes_back_exactly() -> None:
    rng = np.random.default_rng(0)
    depth = rng.uniform(0.3, 4.0, (48, 64)).astype(np.float32)
    depth[3, 5] = np.nan
    frame = RGBDFrame(
        rgb=rng.integers(0, 256, (48, 64, 3), dtype=np.uint8),
        depth=depth,
        segmentation=rng.integers(-1, 9, (48, 64), dtype=np.int32),
        camera_pose=Pose((0.1, -0.2, 1.3), (0.0, 0.7071067811865476, 0.0, 0.7071067811865476)),
        stamp=12.345678901234567,
        info={"camera": "wrist", "render_s": 0.09},
    )
    arrays: dict[str, np.ndarray] = {}
    attachment, payload = encode({"frame": fields_of(frame, arrays, "frame.")}, arrays)
    assert len(payload) == 48 * 64 * (3 + 4 + 4)  # the images' bytes, nothing else
    assert len(attachment) < 1000  # the header names the arrays; no pixel is in it
    header = json.loads(attachment)
    assert header["frame"]["rgb"] == {"array": "frame.rgb"} and header["format"] == 1
    message = decode(attachment, payload, "t")
    back = build(RGBDFrame, message.header["frame"], message.arrays, "f")
    assert back.rgb.dtype == np.uint8 and np.array_equal(back.rgb, frame.rgb)
    assert np.array_equal(back.depth, frame.depth, equal_nan=True) and back.depth.dtype == np.float32
    assert np.array_equal(back.segmentation, frame.segmentation)
    assert back.camera_pose == frame.camera_pose and back.stamp == frame.stamp and back.info == frame.info
    back.depth[0, 0] = 1.0  # arrays read back are the caller's to change


def test_trajectories_motions_reports_and_intrinsics_round_trip() -> None:
    times = np.linspace(0.0, 1.0, 7)
    trajectory = JointTrajectory(("a", "b"), times, np.column_stack([np.sin(times), np.cos(times) / 3]))
    back = round_trip(trajectory)
    assert isinstance(back, JointTrajectory) and back.joint_names == ("a", "b") and back.velocities is None
    assert back.positions.tobytes() == trajectory.positions.tobytes() and back.times.tobytes() == times.tobytes()
    motion = Motion(MotionStatus.FAILED, "collision at t=0.1 s", 0.3333333333333333, 0.01)
    assert round_trip(motion) == motion
    report = OperatorReport("wrong_part", "a wrong part", ":part", (0.1, 0.2, 0.30000000000000004))
    assert round_trip(report) == report
    intrinsics = CameraIntrinsics(640, 480, 525.0, 525.0, 319.5, 239.5, 0.05, 6.0)
    assert round_trip(intrinsics) == intrinsics


@pytest.mark.parametrize(
    ("attachment", "payload", "message"),
    [
        (None, b"", "no header"),
        (b"\xff\xfe", b"", "not UTF-8"),
        (b"{nope", b"", "not JSON"),
        (b"[1, 2]", b"", "must be a JSON object"),
        (b'{"format": 2}', b"", "format"),
        (b'{"format": 1, "arrays": {}}', b"", "'arrays' must be a list"),
        (b'{"format": 1, "arrays": [{"name": "x", "dtype": "object", "shape": [1]}]}', b"\0" * 8, "dtype"),
        (b'{"format": 1, "arrays": [{"name": "x", "dtype": "uint8", "shape": [-1]}]}', b"", "non-negative"),
        (b'{"format": 1, "arrays": [{"name": "x", "dtype": "float64", "shape": [4]}]}', b"\0" * 8, "needs 32 bytes"),
        (b'{"format": 1, "arrays": []}', b"\0" * 3, "3 bytes more"),
        (b'{"format": 1, "arrays": [{"name": "x", "dtype": "uint8"}]}', b"", "exactly 'name', 'dtype' and 'shape'"),
    ],
)
def test_payloads_that_do_not_read_say_why(attachment: bytes | None, payload: bytes, message: str) -> None:
    with pytest.raises(DeviceRequestError, match=message):
        decode(attachment, payload, "capture")


@pytest.mark.parametrize(
    ("data", "message"),
    [
        (
            {"joint_names": ["a"], "times": [0.0], "positions": {"array": "p"}},
            r"times: must name one of the payload's arrays",
        ),
        ({"joint_names": "a", "times": {"array": "t"}, "positions": {"array": "p"}}, r"joint_names: must be a list"),
        ({"joint_names": ["a"], "times": {"array": "t"}}, r"missing field 'positions'"),
        ({"joint_names": ["a"], "times": {"array": "t"}, "positions": {"array": "p"}, "speed": 1}, "unknown field"),
        ({"joint_names": [1], "times": {"array": "t"}, "positions": {"array": "p"}}, r"joint_names\[0\]: must be str"),
    ],
)
def test_dataclass_fields_are_checked_against_their_types(data: dict, message: str) -> None:
    arrays = {"t": np.zeros(1), "p": np.zeros((1, 1))}
    with pytest.raises(DeviceRequestError, match=message):
        build(JointTrajectory, data, arrays, "trajectory")


def test_motion_status_poses_and_numbers_are_checked() -> None:
    with pytest.raises(DeviceRequestError, match="not one of running, succeeded"):
        build(Motion, {"status": "flying"}, {}, "motion")
    with pytest.raises(DeviceRequestError, match="must be a number"):
        build(Motion, {"progress": True}, {}, "motion")
    with pytest.raises(DeviceRequestError, match="list of 7 numbers"):
        pose_from([0, 0, 0, 1], "pose")
    assert pose_from([1, 2, 3, 0, 0, 0, 1], "pose") == Pose((1.0, 2.0, 3.0), (0.0, 0.0, 0.0, 1.0))


def test_error_replies_read_back_even_when_garbled() -> None:
    from skiros.remote.device_payloads import error_reply

    assert read_error(error_reply("device", "no device 'x'")) == ("device", "no device 'x'")
    kind, message = read_error(b"\x00garbage")
    assert kind == "internal" and "unreadable" in message
