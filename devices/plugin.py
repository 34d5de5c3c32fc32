"""Entry point of the ``devices`` plugin library.

No ``skiros_devices`` hook is implemented yet, on purpose: a world model has no statement
that asks for simulation (the lab scene describes the robot, not whether it is simulated),
and a simulation is more than devices — its :class:`devices.sim.PhysicsClock` must drive the
skill manager's ticks, which a device list cannot hand over. Until the task layer has that
rule (e.g. a ``--sim`` switch of ``skiros run``), callers build the simulation explicitly::

    from devices.sim import build_sim

    sim = build_sim(wm)  # sim.devices: the DeviceManager, sim.clock: the PhysicsClock
"""
