"""Neural networks: natural frequencies and drill depth → drilling-condition probabilities.

Paper Sec. III.D.3: "Each individual neural network is then trained using the natural
frequencies and drill depth as the input values and the probability of the drilling condition
as the output", the probability being the fault's severity (jamming: κz, βz from 0 to ∞ map to
0–100 %). Feed-forward networks trained by back-propagation, one per condition
(:class:`NetworkBank`), plus, beyond the paper, one calibrated softmax classifier over all
seven conditions (:class:`JointClassifier`).

Design choices (documented in the manifest, measured by
:func:`augerviz.diagnostics.evaluation.evaluate`):

- Inputs ``(f1, f2, depth, L)`` become six features: ``log α1²``, ``log α2²`` (nondimensional
  frequencies, ``α² = 2π f L² sqrt(m/EI)``, Eq. 4), embedded fraction ``ε = depth/L``,
  ``log L``, and ``log(α_i² / α_i,ref²)`` against the nominal model at the *calibrated* κD,
  interpolated from a table shipped with the weights. The true κD of the medium is unknown at
  run time, so no feature uses it; the networks marginalise over the κD range they were
  trained on (±40 % around 1333 kN/m²) — the main source of their error.
- Targets: the fault-k network is trained on fault-k rows (target = severity s) plus nominal
  rows (target 0), the paper's own-model database with nominal negatives; the nominal network
  on all rows with target ``1 − s`` (nominal rows: 1). Rows of *other* faults are not
  negatives of a fault network: overlapping frequencies of different faults are what the
  paper's heuristic telemetry filter and the joint classifier resolve.
- Outputs are linear and clipped to ``[0, 1]``, so severity 0 and 1 are reachable exactly.

Inference is numpy only (a stacked MLP of three matmuls): importing this module does not import
torch. Training (back-propagation in torch) is :mod:`augerviz.diagnostics.training`.
"""

from __future__ import annotations

import hashlib
import json
import math
import os
import sys
import tempfile
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from augerviz._types import FloatArray
from augerviz.diagnostics.database import model_constants
from augerviz.errors import InputError
from augerviz.models.faults import CONDITIONS
from augerviz.models.tube import DEFAULT_TUBE

__all__ = [
    "FEATURES",
    "MANIFEST_FILE",
    "WEIGHTS_FILE",
    "FeatureMap",
    "JointClassifier",
    "JointPrediction",
    "NetworkBank",
    "StackedMLP",
    "check_manifest",
    "default_assets_dir",
    "load_manifest",
    "load_networks",
    "save_networks",
    "softmax",
]

FEATURES = (
    "log_alpha1_sq",
    "log_alpha2_sq",
    "embedded_fraction",
    "log_length",
    "log_ratio1",
    "log_ratio2",
)
FORMAT = "augerviz-networks-1"
WEIGHTS_FILE = "networks.npz"
MANIFEST_FILE = "networks_manifest.json"
_ALPHA_SCALE = (
    2.0
    * math.pi
    * math.sqrt(DEFAULT_TUBE.mass_per_length_kg_per_m / DEFAULT_TUBE.flexural_rigidity_nm2)
)


def default_assets_dir() -> Path:
    """``$AUGERVIZ_ASSETS``; else the repository's ``assets/`` (a source checkout, an editable
    install); else ``<prefix>/share/augerviz/assets``, where a wheel installs the networks."""
    env = os.environ.get("AUGERVIZ_ASSETS")
    if env:
        return Path(env)
    checkout = Path(__file__).resolve().parents[3] / "assets"
    installed = Path(sys.prefix) / "share" / "augerviz" / "assets"
    if not (checkout / WEIGHTS_FILE).is_file() and (installed / WEIGHTS_FILE).is_file():
        return installed
    return checkout


def _interp_grid(grid: FloatArray, x: FloatArray) -> tuple[NDArray[np.intp], FloatArray]:
    x = np.clip(x, grid[0], grid[-1])
    i = np.clip(np.searchsorted(grid, x, side="right") - 1, 0, grid.size - 2)
    return i, (x - grid[i]) / (grid[i + 1] - grid[i])


@dataclass(frozen=True, eq=False)
class FeatureMap:
    """``(f1, f2, depth, L)`` → the standardised feature matrix ``(N, 6)`` (see module doc)."""

    log_length_grid: FloatArray
    fraction_grid: FloatArray
    reference: FloatArray  # (n_length, n_fraction, 2): log α_i² of the nominal model
    mean: FloatArray = field(default_factory=lambda: np.zeros(len(FEATURES)))
    std: FloatArray = field(default_factory=lambda: np.ones(len(FEATURES)))
    length_range_m: tuple[float, float] = (1.0, 4.0)

    def raw(
        self, f1: FloatArray, f2: FloatArray, depth: FloatArray, length: FloatArray
    ) -> FloatArray:
        """Unstandardised features of validated 1-D arrays."""
        log_length = np.log(length)
        eps = depth / length
        a = np.log(np.stack([f1, f2], axis=1) * (length**2 * _ALPHA_SCALE)[:, None])
        i, u = _interp_grid(self.log_length_grid, log_length)
        j, v = _interp_grid(self.fraction_grid, eps)
        t = self.reference
        ref = ((1 - u) * (1 - v))[:, None] * t[i, j] + ((1 - u) * v)[:, None] * t[i, j + 1]
        ref += (u * (1 - v))[:, None] * t[i + 1, j] + (u * v)[:, None] * t[i + 1, j + 1]
        return np.column_stack([a, eps, log_length, a - ref])

    def __call__(
        self, f1_hz: ArrayLike, f2_hz: ArrayLike, depth_m: ArrayLike, length_m: ArrayLike
    ) -> FloatArray:
        """Validated, standardised features; ``nan`` frequencies give ``nan`` rows."""
        f1, f2, depth, length = (
            np.asarray(a, dtype=float).reshape(-1)
            for a in np.broadcast_arrays(f1_hz, f2_hz, depth_m, length_m)
        )
        lo, hi = self.length_range_m
        if not (np.isfinite(length).all() and np.isfinite(depth).all()):
            raise InputError("length and depth must be finite")
        if ((length < lo * (1 - 1e-6)) | (length > hi * (1 + 1e-6))).any():
            bad = length[(length < lo * (1 - 1e-6)) | (length > hi * (1 + 1e-6))][0]
            raise InputError(
                f"length = {bad:g} m is outside the {lo:g}–{hi:g} m the networks were trained on"
            )
        if ((depth < 0) | (depth > length * (1 + 1e-9))).any():
            raise InputError("depth must be between 0 and the auger length")
        if ((f1 <= 0) | (f2 <= 0)).any():
            raise InputError("natural frequencies must be > 0 Hz")
        return (self.raw(f1, f2, np.minimum(depth, length), length) - self.mean) / self.std


@dataclass(frozen=True, eq=False)
class StackedMLP:
    """``K`` feed-forward networks of the same shape (Fig. 17): tanh hidden layers, linear
    output. ``weights[l]`` is ``(K, n_in, n_out)``, ``biases[l]`` is ``(K, n_out)``."""

    weights: tuple[FloatArray, ...]
    biases: tuple[FloatArray, ...]

    def __call__(self, x: FloatArray) -> FloatArray:
        """Outputs ``(K, N, n_out)`` for features ``(N, F)``."""
        h: FloatArray = x[None]
        last = len(self.weights) - 1
        for i, (w, b) in enumerate(zip(self.weights, self.biases, strict=True)):
            h = h @ w + b[:, None, :]
            if i < last:
                h = np.tanh(h)
        return h

    def arrays(self, prefix: str) -> dict[str, FloatArray]:
        out = {f"{prefix}_w{i}": w for i, w in enumerate(self.weights)}
        out.update({f"{prefix}_b{i}": b for i, b in enumerate(self.biases)})
        return out

    @classmethod
    def from_arrays(cls, arrays: Any, prefix: str) -> StackedMLP:
        n = sum(1 for k in arrays if k.startswith(f"{prefix}_w"))
        return cls(
            tuple(np.asarray(arrays[f"{prefix}_w{i}"], dtype=float) for i in range(n)),
            tuple(np.asarray(arrays[f"{prefix}_b{i}"], dtype=float) for i in range(n)),
        )


@dataclass(frozen=True, eq=False)
class NetworkBank:
    """The paper's seven per-condition networks: condition → probability (= severity)."""

    features: FeatureMap
    mlp: StackedMLP
    conditions: tuple[str, ...] = CONDITIONS
    manifest: dict[str, Any] = field(default_factory=dict)

    def probabilities_array(
        self, f1_hz: ArrayLike, f2_hz: ArrayLike, depth_m: ArrayLike, length_m: ArrayLike
    ) -> FloatArray:
        """``(N, 7)`` probabilities, columns in :data:`CONDITIONS` order."""
        out = self.mlp(self.features(f1_hz, f2_hz, depth_m, length_m))[:, :, 0].T
        return np.clip(out, 0.0, 1.0)

    def probabilities(
        self, f1_hz: float, f2_hz: float, depth_m: float, length_m: float
    ) -> dict[str, float]:
        """One window: ``{condition: probability}``."""
        p = self.probabilities_array(f1_hz, f2_hz, depth_m, length_m)[0]
        return {name: float(v) for name, v in zip(self.conditions, p, strict=True)}

    @classmethod
    def load(cls, directory: str | os.PathLike[str] | None = None) -> NetworkBank:
        return load_networks(directory)[0]


@dataclass(frozen=True)
class JointPrediction:
    """The joint classifier on one window: the argmax condition, the calibrated class
    probabilities and each condition's severity estimate (nominal: ``1 − max``)."""

    condition: str
    probabilities: dict[str, float]
    severity: dict[str, float]


@dataclass(frozen=True, eq=False)
class JointClassifier:
    """One network over all seven conditions (beyond the paper): 7 logits (softmax with a
    temperature fitted on the validation split) and 7 severity outputs."""

    features: FeatureMap
    mlp: StackedMLP
    temperature: float = 1.0
    conditions: tuple[str, ...] = CONDITIONS
    manifest: dict[str, Any] = field(default_factory=dict)

    def logits_array(
        self, f1_hz: ArrayLike, f2_hz: ArrayLike, depth_m: ArrayLike, length_m: ArrayLike
    ) -> tuple[FloatArray, FloatArray]:
        """Uncalibrated logits ``(N, 7)`` and clipped severities ``(N, 7)``."""
        out = self.mlp(self.features(f1_hz, f2_hz, depth_m, length_m))[0]
        k = len(self.conditions)
        return out[:, :k], np.clip(out[:, k:], 0.0, 1.0)

    def predict_array(
        self, f1_hz: ArrayLike, f2_hz: ArrayLike, depth_m: ArrayLike, length_m: ArrayLike
    ) -> tuple[FloatArray, FloatArray]:
        """Calibrated probabilities ``(N, 7)`` and severities ``(N, 7)``."""
        logits, severity = self.logits_array(f1_hz, f2_hz, depth_m, length_m)
        return softmax(logits / self.temperature), severity

    def predict(
        self, f1_hz: float, f2_hz: float, depth_m: float, length_m: float
    ) -> JointPrediction:
        p, s = self.predict_array(f1_hz, f2_hz, depth_m, length_m)
        names = self.conditions
        sev = {n: float(v) for n, v in zip(names, s[0], strict=True)}
        sev[names[0]] = 1.0 - max(sev[n] for n in names[1:])
        probs = {n: float(v) for n, v in zip(names, p[0], strict=True)}
        return JointPrediction(names[int(np.argmax(p[0]))], probs, sev)

    @classmethod
    def load(cls, directory: str | os.PathLike[str] | None = None) -> JointClassifier:
        return load_networks(directory)[1]


def softmax(z: FloatArray) -> FloatArray:
    e = np.exp(z - z.max(axis=-1, keepdims=True))
    p: FloatArray = e / e.sum(axis=-1, keepdims=True)
    return p


def _sha256(path: Path) -> str:
    return hashlib.sha256(path.read_bytes()).hexdigest()


def _same(a: Any, b: Any) -> bool:
    if isinstance(a, (int, float)) and isinstance(b, (int, float)):
        return math.isclose(float(a), float(b), rel_tol=1e-9, abs_tol=0.0)
    return bool(a == b)


def check_manifest(manifest: dict[str, Any], source: str = "networks") -> None:
    """Refuse networks trained for other model constants (InputError naming each one)."""
    if manifest.get("format") != FORMAT:
        raise InputError(f"{source}: not an {FORMAT} manifest (format {manifest.get('format')!r})")
    trained = manifest.get("model_constants", {})
    current = model_constants()
    diffs = [
        f"{k} = {trained.get(k, 'missing')} (trained) vs {v} (current)"
        for k, v in current.items()
        if not _same(trained.get(k), v)
    ]
    if diffs:
        raise InputError(
            f"{source} were trained for other model constants: "
            + "; ".join(diffs)
            + " — retrain with `augerviz train`"
        )


def load_manifest(directory: str | os.PathLike[str] | None = None) -> dict[str, Any]:
    path = Path(directory or default_assets_dir()) / MANIFEST_FILE
    if not path.is_file():
        raise InputError(f"{path}: no trained networks here — run `augerviz train`")
    try:
        return dict(json.loads(path.read_text(encoding="utf-8")))
    except json.JSONDecodeError as exc:
        raise InputError(f"{path}: not valid JSON ({exc})") from None


def load_networks(
    directory: str | os.PathLike[str] | None = None,
) -> tuple[NetworkBank, JointClassifier]:
    """Load the shipped (or given) weights after checking their manifest and checksum."""
    base = Path(directory or default_assets_dir())
    manifest = load_manifest(base)
    weights = base / WEIGHTS_FILE
    check_manifest(manifest, str(weights))
    if not weights.is_file() or _sha256(weights) != manifest.get("weights_sha256"):
        raise InputError(f"{weights}: missing or does not match its manifest's checksum")
    with np.load(weights) as z:
        arrays = {k: z[k] for k in z.files}
    features = FeatureMap(
        arrays["feature_log_length_grid"],
        arrays["feature_fraction_grid"],
        arrays["feature_reference"],
        arrays["feature_mean"],
        arrays["feature_std"],
        tuple(manifest["database"]["length_range_m"]),
    )
    conditions = tuple(manifest["model_constants"]["conditions"])
    bank = NetworkBank(features, StackedMLP.from_arrays(arrays, "bank"), conditions, manifest)
    joint = JointClassifier(
        features,
        StackedMLP.from_arrays(arrays, "joint"),
        float(arrays["joint_temperature"]),
        conditions,
        manifest,
    )
    return bank, joint


def save_networks(
    bank: NetworkBank,
    joint: JointClassifier,
    manifest: dict[str, Any],
    directory: str | os.PathLike[str],
) -> tuple[Path, Path]:
    """Write ``networks.npz`` (float32 weights, feature table) and ``networks_manifest.json``
    atomically (temporary files, then ``os.replace``; weights first, manifest last)."""
    base = Path(directory)
    base.mkdir(parents=True, exist_ok=True)
    f = bank.features
    arrays: dict[str, NDArray[Any]] = {
        "feature_log_length_grid": f.log_length_grid,
        "feature_fraction_grid": f.fraction_grid,
        "feature_reference": f.reference,
        "feature_mean": f.mean,
        "feature_std": f.std,
        "joint_temperature": np.array(joint.temperature),
    }
    arrays.update({k: v.astype(np.float32) for k, v in bank.mlp.arrays("bank").items()})
    arrays.update({k: v.astype(np.float32) for k, v in joint.mlp.arrays("joint").items()})
    targets = (base / WEIGHTS_FILE, base / MANIFEST_FILE)
    temps: list[str] = []
    try:
        fd, tmp = tempfile.mkstemp(suffix=".npz", dir=base)
        temps.append(tmp)
        os.chmod(tmp, 0o644)  # mkstemp's 0600 is not for shipped files
        with os.fdopen(fd, "wb") as fh:
            np.savez_compressed(fh, allow_pickle=False, **arrays)
        meta = {
            **manifest,
            "format": FORMAT,
            "model_constants": model_constants(),
            "weights_sha256": _sha256(Path(tmp)),
        }
        fd2, tmp2 = tempfile.mkstemp(suffix=".json", dir=base)
        temps.append(tmp2)
        os.chmod(tmp2, 0o644)
        with os.fdopen(fd2, "w", encoding="utf-8") as fh:
            json.dump(meta, fh, indent=2)
            fh.write("\n")
        os.replace(tmp, targets[0])
        os.replace(tmp2, targets[1])
    finally:
        for leftover in temps:
            Path(leftover).unlink(missing_ok=True)
    return targets
