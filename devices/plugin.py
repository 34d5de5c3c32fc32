"""Entry point of the ``devices`` plugin library.

No ``skiros_devices`` hook is implemented: a simulation is more than devices — its
:class:`devices.sim.PhysicsClock` must drive the skill manager's ticks, which a device list
cannot hand over. A task file asks for simulation with its ``simulation:`` section, and the
task manager then builds it with :func:`devices.sim.build_sim` (``sim.devices`` is the
DeviceManager, ``sim.clock`` the PhysicsClock). Python callers do the same::

    from devices.sim import build_sim

    sim = build_sim(wm)
"""
