"""Missions: whole robot systems assembled from the plugin libraries (components, simulated
devices, the world model), run end to end. Like the benchmarks, they sit on top: nothing of the
framework or the plugin libraries imports them."""
