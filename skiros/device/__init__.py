"""Device layer: device interfaces and the device manager (concrete devices are plugins)."""

from skiros.device.interfaces import (
    Arm,
    CameraIntrinsics,
    Gripper,
    JointTrajectory,
    MobileBase,
    Motion,
    MotionStatus,
    RGBDCamera,
    RGBDFrame,
)
from skiros.device.manager import Device, DeviceError, DeviceManager

__all__ = [
    "Arm",
    "CameraIntrinsics",
    "Device",
    "DeviceError",
    "DeviceManager",
    "Gripper",
    "JointTrajectory",
    "MobileBase",
    "Motion",
    "MotionStatus",
    "RGBDCamera",
    "RGBDFrame",
]
