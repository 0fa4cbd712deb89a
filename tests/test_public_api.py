"""Each stage names its public API in ``__all__``; every name resolves, lazily."""

from __future__ import annotations

import importlib
import pkgutil
import subprocess
import sys
import types

import pytest

STAGES = ["models", "recording", "simulation", "signals", "diagnostics", "explorer"]

# The documented entry points (README, docs/, examples/, benchmarks/): removing one breaks users.
DOCUMENTED = {
    "models": [
        "DEFAULT_TUBE",
        "AugerTube",
        "Condition",
        "DrillState",
        "CONDITIONS",
        "natural_frequencies_hz",
        "batch_frequencies_hz",
        "beam_batch",
        "state_batch",
        "mode_set",
        "observed_modes",
        "base_frequencies_hz",
        "calibrate",
        "TABLE1",
        "scan_roots",
        "mode_count",
        "natural_alphas",
        "BeamBatch",
    ],
    "recording": [
        "Recording",
        "RecordingWriter",
        "Telemetry",
        "TelemetrySample",
        "Truth",
        "write_recording",
        "validate_recording",
        "import_csv",
        "import_uff58",
        "Chunk",
        "Source",
        "RecordingSource",
        "FollowSource",
    ],
    "simulation": [
        "LIBRARY",
        "Scenario",
        "FaultEpisode",
        "load_scenario",
        "simulate",
        "SignalSynthesizer",
        "SyntheticSource",
    ],
    "signals": [
        "analyse_window",
        "filter_window",
        "averaged_spectrum",
        "pick_natural_frequencies",
        "rotation_runs",
        "search_ranges_hz",
    ],
    "diagnostics": [
        "load_networks",
        "Pipeline",
        "TelemetryMonitor",
        "TelemetryLimits",
        "load_limits",
        "invert",
        "apply_heuristics",
        "fuse",
        "score_timeline",
        "train_networks",
        "TrainingConfig",
    ],
    "explorer": [
        "ExplorerApp",
        "ReplayDriver",
        "SyntheticDriver",
        "TrainingDriver",
        "auger_mesh",
        "segment_colours",
    ],
}


@pytest.mark.parametrize("stage", STAGES)
def test_every_public_name_resolves(stage: str) -> None:
    package = importlib.import_module(f"augerviz.{stage}")
    assert len(package.__all__) == len(set(package.__all__))
    assert set(DOCUMENTED[stage]) <= set(package.__all__)
    assert dir(package) == sorted(package.__all__)
    for name in package.__all__:
        assert getattr(package, name) is not None, name
    with pytest.raises(AttributeError, match="no attribute"):
        package.no_such_name  # noqa: B018


def test_a_stage_loads_its_modules_only_on_use() -> None:
    code = (
        "import sys, augerviz.diagnostics as d\n"
        "assert 'augerviz.diagnostics.networks' not in sys.modules\n"
        "d.load_networks\n"
        "assert 'augerviz.diagnostics.networks' in sys.modules\n"
        "sys.exit(1 if 'torch' in sys.modules else 0)\n"
    )
    proc = subprocess.run([sys.executable, "-c", code], check=False, capture_output=True, text=True)
    assert proc.returncode == 0, proc.stdout + proc.stderr


def _import_every_module() -> None:
    import augerviz

    for info in pkgutil.walk_packages(augerviz.__path__, prefix="augerviz."):
        importlib.import_module(info.name)


@pytest.mark.parametrize("stage", [*STAGES, "cli"])
def test_public_names_survive_importing_every_module(stage: str) -> None:
    """Importing a submodule sets it as an attribute of its package; a submodule named like
    one of the stage's public names would then replace that name (``from augerviz.signals
    import x`` would give the module). Every name must still be the object its defining
    module holds (what the stage's lazy loader resolves) once every module is imported."""
    _import_every_module()
    package = importlib.import_module(f"augerviz.{stage}")
    resolve = getattr(package, "__getattr__", None)
    for name in package.__all__:
        obj = getattr(package, name)
        assert not isinstance(obj, types.ModuleType), f"augerviz.{stage}.{name} is a module"
        if resolve is not None:
            assert obj is resolve(name), f"augerviz.{stage}.{name}"
