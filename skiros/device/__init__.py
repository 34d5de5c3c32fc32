"""Device layer: device interfaces and the device manager (concrete devices are plugins)."""

from skiros.device.manager import Device, DeviceError, DeviceManager

__all__ = ["Device", "DeviceError", "DeviceManager"]
