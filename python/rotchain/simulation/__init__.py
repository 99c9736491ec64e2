"""Simulation: the chain driven by the robot in the time domain (``docs/simulation.md``).

- :mod:`.trajectory`: the robot's timed controls, as one checked table
- :mod:`.run`: one simulated run
- :mod:`.ensemble`: ensembles of perturbed runs, judged window by window
- :mod:`.start_and_drive`: a run's start state and the robot's drive as sample columns
- :mod:`.holds`: the spans a run holds its controls still, and what the chain did there
- :mod:`.planar_modes`: the modes of a moving chain, in its own best plane
- :mod:`.mujoco_engine`: the chain in MuJoCo, as a model file and as an engine
- :mod:`.paper`: the paper's experiment as timed controls
"""
