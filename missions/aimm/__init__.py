"""The ARCHES-like mobile-manipulation mission of seed 003 (AIMM-WM), in simulation.

:mod:`missions.aimm.site` builds the prior knowledge (a lander, a sampling site, a tool holder and a
deployment site around a rover with a UR10); :mod:`missions.aimm.components` are the mission's components,
each talking to the world model through exactly one of the five interfaces; :mod:`missions.aimm.mission`
runs them and logs every tell and ask with its caller.
"""
