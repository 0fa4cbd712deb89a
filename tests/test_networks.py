"""The Sec. III.D.3 networks: training on a tiny database, numpy == torch, the manifest check,
and the shipped weights against fresh held-out model evaluations."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from augerviz.diagnostics.database import (
    DatabaseSpec,
    bank_targets,
    build_database,
    observed_frequencies_hz,
)
from augerviz.diagnostics.evaluation import evaluate
from augerviz.diagnostics.networks import (
    FEATURES,
    MANIFEST_FILE,
    WEIGHTS_FILE,
    StackedMLP,
    default_assets_dir,
    load_manifest,
    load_networks,
    save_networks,
)
from augerviz.diagnostics.training import TrainingConfig, train_networks, training_manifest
from augerviz.errors import InputError
from augerviz.models.faults import CONDITIONS, Condition, DrillState, state_batch
from helpers.work import peak_allocation_bytes

torch = pytest.importorskip("torch")
torch.set_num_threads(1)

TINY = TrainingConfig(hidden=32, joint_hidden=32, steps=300, joint_steps=300, eval_every=50)
#: Held-out RMSE bounds of the shipped networks on fresh model evaluations (the 6 900-row test
#: split of `augerviz train` gives nominal 0.28, binding 0.22, choking 0.14, bit inclusion
#: 0.21, jamming 0.18, hard material 0.21, corkscrewing 0.25 — on the frequencies the LDV
#: sees, which drop buried modes and are harder to learn than the models' first two; the
#: bounds add sampling margin).
SHIPPED_RMSE = {
    "nominal": 0.33,
    "binding": 0.28,
    "choking": 0.20,
    "bit_inclusion": 0.27,
    "jamming": 0.24,
    "hard_material": 0.26,
    "corkscrewing": 0.30,
}


@pytest.fixture(scope="module")
def trained():
    db = build_database(DatabaseSpec(rows_per_condition=400, seed=11), progress=False)
    return db, train_networks(db, TINY, progress=False)


def seen(state: DrillState, condition: Condition, sensor_m: float = 0.25) -> np.ndarray:
    """The first two frequencies an LDV at ``sensor_m`` measures (what the nets learn)."""
    return observed_frequencies_hz(state_batch(state, condition), np.array([sensor_m]))[0]


@pytest.fixture(scope="module")
def shipped():
    return load_networks(default_assets_dir())


def test_numpy_inference_equals_torch(trained) -> None:
    db, t = trained
    x = t.bank.features(db["f1_hz"], db["f2_hz"], db["depth_m"], db["length_m"])
    bank_torch, joint_torch = t.torch_outputs(x)
    np.testing.assert_allclose(t.bank.mlp(x)[:, :, 0], bank_torch, atol=2e-5)
    np.testing.assert_allclose(t.joint.mlp(x)[0], joint_torch, atol=2e-5)


def test_tiny_training_learns_the_targets(trained) -> None:
    db, t = trained
    test = db.take(t.split == 2)
    target, member = bank_targets(test)
    report = t.report["per_condition"]
    for k, name in enumerate(CONDITIONS):
        baseline = float(np.std(target[k][member[k]]))  # predicting the mean
        assert report[name]["rmse"] < baseline, name  # better than predicting the mean
    assert t.report["comparison"]["joint"]["accuracy_faults_s_ge_0.3"] > 1 / 7  # chance
    assert t.joint.temperature > 0


def test_training_is_reproducible(trained) -> None:
    db, t = trained
    again = train_networks(db, TINY, progress=False)
    for a, b in zip(t.bank.mlp.weights, again.bank.mlp.weights, strict=True):
        np.testing.assert_array_equal(a, b)
    np.testing.assert_array_equal(t.split, again.split)


def test_save_load_round_trip(trained, tmp_path: Path) -> None:
    db, t = trained
    save_networks(t.bank, t.joint, training_manifest(db, TINY, t.report), tmp_path)
    assert sorted(p.name for p in tmp_path.iterdir()) == [WEIGHTS_FILE, MANIFEST_FILE]
    bank, joint = load_networks(tmp_path)
    args = (db["f1_hz"][:50], db["f2_hz"][:50], db["depth_m"][:50], db["length_m"][:50])
    np.testing.assert_allclose(
        bank.probabilities_array(*args), t.bank.probabilities_array(*args), atol=1e-6
    )
    np.testing.assert_allclose(
        joint.predict_array(*args)[0], t.joint.predict_array(*args)[0], atol=1e-6
    )
    assert joint.temperature == pytest.approx(t.joint.temperature)


def test_manifest_mismatch_is_refused(trained, tmp_path: Path) -> None:
    db, t = trained
    save_networks(t.bank, t.joint, training_manifest(db, TINY, t.report), tmp_path)
    path = tmp_path / MANIFEST_FILE
    manifest = json.loads(path.read_text())
    manifest["model_constants"]["ks_n_per_m"] = 721.3e3
    manifest["model_constants"]["conditions"] = ["nominal", "jamming"]
    path.write_text(json.dumps(manifest))
    with pytest.raises(InputError, match=r"ks_n_per_m = 721300.0 \(trained\) vs 712000.0") as e:
        load_networks(tmp_path)
    assert "conditions" in str(e.value) and "augerviz train" in str(e.value)


def test_corrupt_or_missing_weights_are_refused(trained, tmp_path: Path) -> None:
    db, t = trained
    save_networks(t.bank, t.joint, training_manifest(db, TINY, t.report), tmp_path)
    with open(tmp_path / WEIGHTS_FILE, "ab") as fh:
        fh.write(b"x")
    with pytest.raises(InputError, match="checksum"):
        load_networks(tmp_path)
    with pytest.raises(InputError, match="augerviz train"):
        load_networks(tmp_path / "nowhere")


def test_bad_inputs_are_refused(trained) -> None:
    _, t = trained
    with pytest.raises(InputError, match="outside the 1–4 m"):
        t.bank.probabilities(10.0, 40.0, 0.0, 6.0)
    with pytest.raises(InputError, match="depth"):
        t.bank.probabilities(80.0, 110.0, 1.5, 1.0)
    with pytest.raises(InputError, match="> 0 Hz"):
        t.joint.predict(0.0, 110.0, 0.5, 1.0)


@pytest.mark.parametrize(
    "module",
    [
        "augerviz.diagnostics.networks",
        "augerviz.diagnostics.database",
        "augerviz.diagnostics.inversion",
        "augerviz.cli.diagnostics_train",
    ],
)
def test_module_does_not_import_torch(module: str) -> None:
    code = f"import sys, {module}\nsys.exit(1 if 'torch' in sys.modules else 0)\n"
    proc = subprocess.run([sys.executable, "-c", code], check=False, capture_output=True, text=True)
    assert proc.returncode == 0, proc.stdout + proc.stderr


def test_inference_does_not_import_torch() -> None:
    code = (
        "import sys\n"
        "from augerviz.diagnostics.networks import load_networks\n"
        "bank, joint = load_networks()\n"
        "bank.probabilities(82.6, 112.4, 0.5, 1.0); joint.predict(82.6, 112.4, 0.5, 1.0)\n"
        "sys.exit(1 if 'torch' in sys.modules else 0)\n"
    )
    proc = subprocess.run([sys.executable, "-c", code], check=False, capture_output=True, text=True)
    assert proc.returncode == 0, proc.stdout + proc.stderr


def test_shipped_assets_are_small_and_match_the_model() -> None:
    base = default_assets_dir()
    manifest = load_manifest(base)
    assert manifest["preset"] == "full"
    assert (base / WEIGHTS_FILE).stat().st_size + (base / MANIFEST_FILE).stat().st_size < 2e6
    assert manifest["database"]["length_range_m"] == [1.0, 4.0]
    assert manifest["database"]["kd_factor_range"] == [0.6, 1.4]
    for name, bound in SHIPPED_RMSE.items():
        assert manifest["held_out"]["per_condition"][name]["rmse"] <= bound - 0.04, name
    joint = manifest["held_out"]["comparison"]["joint"]
    assert joint["ece_calibrated"] <= joint["ece_uncalibrated"] + 0.005
    assert joint["ece_calibrated"] <= 0.06


def test_shipped_networks_on_fresh_held_out_rows(shipped) -> None:
    bank, joint = shipped
    fresh = build_database(DatabaseSpec(rows_per_condition=150, seed=12345), progress=False)
    report = evaluate(bank, joint, fresh)
    for name, bound in SHIPPED_RMSE.items():
        assert report["per_condition"][name]["rmse"] <= bound, name
    joint_cmp = report["comparison"]["joint"]
    assert joint_cmp["accuracy_faults_s_ge_0.3"] >= 0.6
    assert report["comparison"]["per_condition"]["accuracy_nominal"] >= 0.95


SEVERITY_ONE = [
    ("jamming", DrillState(1.0, 0.5), 0.75),
    ("binding", DrillState(1.0, 0.3), 0.85),
    ("bit_inclusion", DrillState(1.0, 0.3), None),
    ("choking", DrillState(1.0, 1.0), None),
    ("hard_material", DrillState(1.0, 0.3), None),
]


@pytest.mark.parametrize(("name", "state", "location"), SEVERITY_ONE)
def test_shipped_severity_one_endpoint(shipped, name, state, location) -> None:
    bank, _ = shipped
    f = seen(state, Condition(name, 1.0, location))
    p = bank.probabilities(f[0], f[1], state.depth_m, state.length_m)
    # Measured on the observed frequencies (sensor 0.25 m): 0.60–1.0 for the fault.
    assert p[name] >= 0.55
    assert p["nominal"] <= 0.5


@pytest.mark.parametrize("length", [1.0, 2.0, 3.5])
def test_shipped_severity_zero_endpoint(shipped, length: float) -> None:
    bank, joint = shipped
    depth = np.linspace(0.0, 1.0, 6) * length
    f = np.array([seen(DrillState(length, d), Condition()) for d in depth])
    p = bank.probabilities_array(f[:, 0], f[:, 1], depth, length)
    # Measured: nominal 0.41–0.93 (weakest at depth 0 and on a fully embedded auger).
    assert np.all(p[:, 0] >= 0.35)
    assert np.all(p[:, 1:] <= 0.6)
    assert np.all(p[:, 1:].mean(axis=1) <= 0.3)
    probs, _ = joint.predict_array(f[:, 0], f[:, 1], depth, length)
    np.testing.assert_allclose(probs.sum(axis=1), 1.0)
    # Weak (measured 2–5 of 6): the joint classifier confuses shallow nominal drilling with
    # bit inclusion, whose signature at the bit barely shows in the observed modes.
    assert np.mean(probs.argmax(axis=1) == 0) >= 1 / 3


def test_shipped_inference_is_one_small_pass(shipped, monkeypatch) -> None:
    """All seven networks on one window are one stacked pass over one feature row: ~121,000
    multiply-adds and ~23 kB allocated (measured); the ceilings are 10x those. The time it
    takes (~0.1 ms) is measured by ``benchmarks/bench_networks.py``."""
    bank, _ = shipped
    calls: list[tuple[int, ...]] = []
    forward = StackedMLP.__call__

    def counted(self: StackedMLP, x: np.ndarray) -> np.ndarray:
        calls.append(x.shape)
        return forward(self, x)

    monkeypatch.setattr(StackedMLP, "__call__", counted)
    bank.probabilities(82.6, 112.4, 0.5, 1.0)  # warm (first-use allocations)
    calls.clear()
    p, peak_bytes = peak_allocation_bytes(lambda: bank.probabilities(82.6, 112.4, 0.5, 1.0))
    assert set(p) == set(CONDITIONS)
    assert calls == [(1, len(FEATURES))]
    multiply_adds = sum(w.size for w in bank.mlp.weights)  # one feature row through each layer
    assert multiply_adds <= 10 * 121_000
    assert peak_bytes <= 10 * 23_000


def test_quick_cli_run(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    from augerviz.cli import diagnostics_train
    from augerviz.cli.parser import Parser

    parser = Parser(prog="augerviz")
    diagnostics_train.register(parser.add_subparsers(dest="command", parser_class=Parser))
    args = parser.parse_args(
        [
            "train",
            "--quick",
            "--out",
            str(tmp_path / "a"),
            "--database",
            str(tmp_path / "d.h5"),
            "--no-progress",
            "--seed",
            "3",
        ]
    )
    assert args.handler(args) == 0
    out = capsys.readouterr().out
    assert "jamming" in out and "ECE" in out
    manifest = load_manifest(tmp_path / "a")
    assert manifest["preset"] == "quick" and manifest["training"]["seed"] == 3
    sha = manifest["weights_sha256"]
    args = parser.parse_args(
        [
            "train",
            "--quick",
            "--out",
            str(tmp_path / "b"),
            "--database",
            str(tmp_path / "d.h5"),
            "--reuse-database",
            "--no-progress",
            "--seed",
            "3",
        ]
    )
    assert args.handler(args) == 0
    assert load_manifest(tmp_path / "b")["weights_sha256"] == sha  # reproducible


def test_assets_are_found_in_a_checkout_or_where_a_wheel_installs_them(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    from augerviz.diagnostics import networks

    monkeypatch.delenv("AUGERVIZ_ASSETS", raising=False)
    assert (networks.default_assets_dir() / networks.WEIGHTS_FILE).is_file()  # this checkout
    site = tmp_path / "venv" / "lib" / "python3.11" / "site-packages" / "augerviz"
    monkeypatch.setattr(networks, "__file__", str(site / "networks.py"))
    monkeypatch.setattr(sys, "prefix", str(tmp_path / "venv"))
    installed = tmp_path / "venv" / "share" / "augerviz" / "assets"
    installed.mkdir(parents=True)
    (installed / networks.WEIGHTS_FILE).write_bytes(b"")
    assert networks.default_assets_dir() == installed
    monkeypatch.setenv("AUGERVIZ_ASSETS", str(tmp_path / "mine"))
    assert networks.default_assets_dir() == tmp_path / "mine"
