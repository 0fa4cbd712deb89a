"""Training of the networks of :mod:`augerviz.diagnostics.networks` (Sec. III.D.3):
back-propagation in
torch on the model database, the held-out report and the manifest. torch is imported inside
the functions that need it; inference never does.
"""

from __future__ import annotations

import itertools
import math
from dataclasses import asdict, dataclass, field
from typing import Any

import numpy as np
from numpy.typing import NDArray

from augerviz._types import FloatArray
from augerviz.diagnostics.database import Database, DatabaseSpec, bank_targets, joint_labels
from augerviz.diagnostics.evaluation import evaluate
from augerviz.diagnostics.networks import (
    FEATURES,
    FeatureMap,
    JointClassifier,
    NetworkBank,
    StackedMLP,
)
from augerviz.models.faults import CONDITIONS

__all__ = [
    "TrainedNetworks",
    "TrainingConfig",
    "presets",
    "train_networks",
    "training_manifest",
]


@dataclass(frozen=True)
class TrainingConfig:
    """Back-propagation settings (Adam, cosine learning rate, best-validation snapshot)."""

    hidden: int = 64
    joint_hidden: int = 128
    steps: int = 8000
    joint_steps: int = 8000
    batch: int = 256
    learning_rate: float = 3e-3
    eval_every: int = 250
    seed: int = 0
    validation: float = 0.1
    test: float = 0.1


@dataclass(frozen=True, eq=False)
class TrainedNetworks:
    """Result of :func:`train_networks`: the numpy networks, the split labels of the database
    rows (0 train, 1 validation, 2 test), the held-out report and the torch parameters."""

    bank: NetworkBank
    joint: JointClassifier
    split: NDArray[np.int8]
    report: dict[str, Any]
    torch_params: tuple[list[Any], list[Any]] = field(repr=False)

    def torch_outputs(self, features: FloatArray) -> tuple[FloatArray, FloatArray]:
        """The torch networks on standardised features: bank ``(7, N)``, joint ``(N, 14)``."""
        import torch

        x = torch.as_tensor(features, dtype=torch.float32)
        with torch.no_grad():
            bank = _forward(self.torch_params[0], x.expand(len(CONDITIONS), -1, -1))
            joint = _forward(self.torch_params[1], x[None])
        return bank[:, :, 0].double().numpy(), joint[0].double().numpy()


def _init(k: int, sizes: list[int], gen: Any) -> list[Any]:
    import torch

    params = []
    for n_in, n_out in itertools.pairwise(sizes):
        bound = 1.0 / math.sqrt(n_in)  # torch.nn.Linear's default
        for shape in ((k, n_in, n_out), (k, 1, n_out)):
            params.append((torch.rand(shape, generator=gen) * 2 - 1).mul_(bound).requires_grad_())
    return params


def _forward(params: list[Any], x: Any) -> Any:
    import torch

    h = x
    for i in range(0, len(params), 2):
        h = torch.baddbmm(params[i + 1], h, params[i])
        if i < len(params) - 2:
            h = torch.tanh(h)
    return h


def _fit(
    params: list[Any],
    loss: Any,
    val: Any,
    *,
    steps: int,
    config: TrainingConfig,
    desc: str,
    progress: bool,
) -> list[Any]:
    """Adam on ``loss() -> (K,)``; per network ``k``, keep the parameters of its best
    validation loss ``val() -> (K,)`` (checked every ``eval_every`` steps)."""
    import torch
    from tqdm.auto import trange

    opt = torch.optim.Adam(params, lr=config.learning_rate)
    sched = torch.optim.lr_scheduler.LambdaLR(
        opt, lambda i: 0.02 + 0.98 * 0.5 * (1 + math.cos(math.pi * min(i / steps, 1.0)))
    )
    best = torch.full((params[0].shape[0],), math.inf)
    snap = [p.detach().clone() for p in params]
    for step in trange(steps, desc=desc, unit="step", disable=not progress):
        opt.zero_grad()
        loss().sum().backward()
        opt.step()
        sched.step()
        if (step + 1) % config.eval_every == 0 or step + 1 == steps:
            with torch.no_grad():
                v = val()
                better = v < best
                best = torch.where(better, v, best)
                for p, s in zip(params, snap, strict=True):
                    s[better] = p[better]
    return snap


def _to_mlp(params: list[Any]) -> StackedMLP:
    arrays = [p.detach().double().numpy() for p in params]
    return StackedMLP(tuple(arrays[0::2]), tuple(b[:, 0, :] for b in arrays[1::2]))


def _temperature(logits: FloatArray, labels: NDArray[np.int64]) -> float:
    from scipy.optimize import minimize_scalar

    def nll(log_t: float) -> float:
        z = logits / math.exp(log_t)
        z = z - z.max(axis=1, keepdims=True)
        return float(np.mean(np.log(np.exp(z).sum(axis=1)) - z[np.arange(z.shape[0]), labels]))

    return math.exp(minimize_scalar(nll, bounds=(-3.0, 3.0), method="bounded").x)


def train_networks(
    db: Database, config: TrainingConfig | None = None, *, progress: bool = True
) -> TrainedNetworks:
    """Train the seven per-condition networks (one stacked back-propagation run, the networks
    independent) and the joint classifier on the train split, select on the validation split,
    fit the joint temperature on it, and report on the test split (:func:`evaluate`)."""
    import torch

    from augerviz.diagnostics.database import nominal_reference_table, split_rows

    cfg = config or TrainingConfig()
    # One thread: a multi-threaded reduction order changes the weights from run to run.
    torch.set_num_threads(1)
    torch.manual_seed(cfg.seed)
    gen = torch.Generator().manual_seed(cfg.seed)
    split = split_rows(len(db), cfg.seed, cfg.validation, cfg.test)
    grid = nominal_reference_table(db.spec.length_range_m)
    base = FeatureMap(*grid, length_range_m=db.spec.length_range_m)
    raw = base.raw(db["f1_hz"], db["f2_hz"], db["depth_m"], db["length_m"])
    train = split == 0
    features = FeatureMap(*grid, raw[train].mean(0), raw[train].std(0), db.spec.length_range_m)
    x = torch.as_tensor((raw - features.mean) / features.std, dtype=torch.float32)
    k = len(CONDITIONS)

    target_np, member_np = bank_targets(db)
    target = torch.as_tensor(target_np, dtype=torch.float32)
    rows = [torch.as_tensor(np.flatnonzero(member_np[i] & train)) for i in range(k)]
    val_rows = torch.as_tensor(np.flatnonzero(split == 1))
    val_member = torch.as_tensor(member_np[:, split == 1])
    bank_p = _init(k, [x.shape[1], cfg.hidden, cfg.hidden, 1], gen)

    def bank_loss() -> Any:
        idx = torch.stack([r[torch.randint(r.numel(), (cfg.batch,), generator=gen)] for r in rows])
        out = _forward(bank_p, x[idx])[:, :, 0]
        return ((out - target.gather(1, idx)) ** 2).mean(1)

    def bank_val() -> Any:
        err = (_forward(bank_p, x[val_rows].expand(k, -1, -1))[:, :, 0] - target[:, val_rows]) ** 2
        return (err * val_member).sum(1) / val_member.sum(1)

    bank_snap = _fit(
        bank_p, bank_loss, bank_val, steps=cfg.steps, config=cfg, desc="networks", progress=progress
    )

    labels = torch.as_tensor(joint_labels(db))
    sev = torch.as_tensor(db["severity"], dtype=torch.float32)
    train_rows = torch.as_tensor(np.flatnonzero(train))
    joint_p = _init(1, [x.shape[1], cfg.joint_hidden, cfg.joint_hidden, 2 * k], gen)

    def joint_loss_of(idx: Any) -> Any:
        out = _forward(joint_p, x[idx][None])[0]
        ce = torch.nn.functional.cross_entropy(out[:, :k], labels[idx])
        lab = labels[idx]
        s_hat = out[:, k:].gather(1, lab[:, None])[:, 0]
        mse = ((s_hat - sev[idx]) ** 2 * (lab > 0)).sum() / (lab > 0).sum().clamp(min=1)
        return (ce + mse)[None]

    def joint_loss() -> Any:
        pick = torch.randint(train_rows.numel(), (2 * cfg.batch,), generator=gen)
        return joint_loss_of(train_rows[pick])

    joint_snap = _fit(
        joint_p,
        joint_loss,
        lambda: joint_loss_of(val_rows),
        steps=cfg.joint_steps,
        config=cfg,
        desc="joint",
        progress=progress,
    )

    bank = NetworkBank(features, _to_mlp(bank_snap))
    joint = JointClassifier(features, _to_mlp(joint_snap))
    val_db = db.take(split == 1)
    logits, _ = joint.logits_array(
        val_db["f1_hz"], val_db["f2_hz"], val_db["depth_m"], val_db["length_m"]
    )
    joint = JointClassifier(features, joint.mlp, _temperature(logits, joint_labels(val_db)))
    report = evaluate(bank, joint, db.take(split == 2))
    report["temperature"] = joint.temperature
    return TrainedNetworks(bank, joint, split, report, (bank_snap, joint_snap))


def training_manifest(
    db: Database, config: TrainingConfig, report: dict[str, Any]
) -> dict[str, Any]:
    """What the shipped weights were trained on and how well they do (held-out test split)."""
    import torch

    spec = db.spec.to_json()
    return {
        "method": "Sec. III.D.3: one feed-forward back-propagation network per condition "
        "(tanh-tanh-linear, clipped to [0, 1]) + a temperature-scaled joint softmax classifier",
        "features": list(FEATURES),
        "targets": "fault-k net: fault-k rows -> severity, nominal rows -> 0; nominal net: all "
        "rows -> 1 - severity; joint: condition (severity-0 fault rows labelled nominal)",
        "database": {**spec, "rows": len(db), "kd_range_n_per_m2": list(db.spec.kd_range_n_per_m2)},
        "training": {**asdict(config), "torch": torch.__version__},
        "held_out": report,
    }


def presets(seed: int = 0) -> dict[str, tuple[DatabaseSpec, TrainingConfig]]:
    """``augerviz train`` settings: ``full`` (the shipped assets, a few minutes on one core)
    and ``quick`` (CI and tests, well under a minute)."""
    return {
        "full": (
            DatabaseSpec(rows_per_condition=10_000, seed=seed),
            TrainingConfig(
                hidden=128, joint_hidden=128, steps=15_000, joint_steps=15_000, seed=seed
            ),
        ),
        "quick": (
            DatabaseSpec(rows_per_condition=500, seed=seed),
            TrainingConfig(
                hidden=32, joint_hidden=64, steps=400, joint_steps=400, eval_every=100, seed=seed
            ),
        ),
    }
