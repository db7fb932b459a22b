"""The simulated workcell: the scene (:mod:`~hair.sim.scene`, :mod:`~hair.sim.layout`), the worker's rig and
scripted motion (:mod:`~hair.sim.script`, :mod:`~hair.sim.motion`, :mod:`~hair.sim.human`), the HMD's
sensors (:mod:`~hair.sim.sensors`), the physics (:mod:`~hair.sim.workcell`, the only place that steps
MuJoCo) and the HMD's survey of the cell (:mod:`~hair.sim.survey`).

Each module is imported by name: the hand's skeleton (:mod:`~hair.human.hand`) is numpy only and serves the
live link without loading MuJoCo, which a package-level import here would."""

__all__: list[str] = []
