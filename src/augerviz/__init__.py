"""augerviz: the dynamics-based structural health monitoring system of a Mars drill auger tube
as a library, commands (``augerviz …``) and a browser 3D explorer.

The modules, by role (each importable on its own; nothing is imported here, so a command
pays only for what it uses):

- models — :mod:`~augerviz.tube`, :mod:`~augerviz.beam`, :mod:`~augerviz.transfer`,
  :mod:`~augerviz.characteristic`, :mod:`~augerviz.roots`, :mod:`~augerviz.faults`,
  :mod:`~augerviz.modes`, :mod:`~augerviz.closedform`, :mod:`~augerviz.calibration`;
- signals and recordings — :mod:`~augerviz.recording`, :mod:`~augerviz.importers`,
  :mod:`~augerviz.scenarios`, :mod:`~augerviz.synthesis`, :mod:`~augerviz.simulation`,
  :mod:`~augerviz.harmonics`, :mod:`~augerviz.rotation`, :mod:`~augerviz.spectrum`,
  :mod:`~augerviz.peaks`, :mod:`~augerviz.analysis`;
- diagnostics — :mod:`~augerviz.database`, :mod:`~augerviz.networks`,
  :mod:`~augerviz.training`, :mod:`~augerviz.inversion`, :mod:`~augerviz.limits`,
  :mod:`~augerviz.heuristics`, :mod:`~augerviz.diagnosis`, :mod:`~augerviz.pipeline`,
  :mod:`~augerviz.scorecard`;
- the explorer — :mod:`~augerviz.explorer` and its ``explorer_*`` parts, :mod:`~augerviz.mesh`,
  :mod:`~augerviz.rig`, :mod:`~augerviz.colours`.
"""

__version__ = "0.1.0"
