"""augerviz: the dynamics-based structural health monitoring system of a Mars drill auger tube
as a library, commands (``augerviz …``) and a browser 3D explorer.

One subpackage per stage of the data flow, each importing only the stages below it:

- :mod:`augerviz.models` — the structural dynamic models: frequencies and mode shapes of any
  drill state, nominal or faulty;
- :mod:`augerviz.recording` — the HDF5 v1 recording format, its reader, writer and importers;
- :mod:`augerviz.signals` — gear-mesh harmonics, spectra and the natural-frequency picks;
- :mod:`augerviz.simulation` — synthetic drilling scenarios and their LDV + telemetry;
- :mod:`augerviz.diagnostics` — networks, heuristics, the telemetry system, the fused
  decision and the SHM loop;
- :mod:`augerviz.explorer` — the viser app; :mod:`augerviz.cli` — the commands.

Nothing is imported here, and each stage loads its modules on first use, so a command pays
only for what it uses.
"""

__version__ = "0.2.0"
