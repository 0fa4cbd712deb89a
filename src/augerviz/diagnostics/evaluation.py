"""Held-out evaluation of the networks (:mod:`augerviz.diagnostics.networks`): per-condition
errors, the per-condition vs joint comparison and the calibration error of the joint
classifier (the numbers ``augerviz train`` reports and the manifest records)."""

from __future__ import annotations

from typing import Any

import numpy as np
from numpy.typing import ArrayLike

from augerviz._types import FloatArray
from augerviz.diagnostics.database import Database, bank_targets, joint_labels
from augerviz.diagnostics.networks import JointClassifier, NetworkBank, softmax
from augerviz.models.faults import CONDITIONS

__all__ = ["evaluate", "expected_calibration_error"]


def expected_calibration_error(probs: FloatArray, labels: ArrayLike, bins: int = 15) -> float:
    """ECE: ``Σ_b (n_b/N) |accuracy_b − confidence_b|`` over equal-width confidence bins."""
    conf = probs.max(axis=1)
    right = probs.argmax(axis=1) == np.asarray(labels)
    which = np.minimum((conf * bins).astype(int), bins - 1)
    total = 0.0
    for b in range(bins):
        m = which == b
        if m.any():
            total += m.mean() * abs(right[m].mean() - conf[m].mean())
    return float(total)


def evaluate(
    bank: NetworkBank, joint: JointClassifier, db: Database, observable_shift: float = 0.05
) -> dict[str, Any]:
    """Held-out errors of every per-condition network (RMSE, max abs error, all rows and the
    rows where the fault moves a frequency by ≥ ``observable_shift`` in log; nominal rows
    always count) and the per-condition vs joint comparison (argmax accuracy on fault rows
    with s ≥ 0.3 — over all seven outputs and over the six fault outputs only — and on nominal
    rows; severity RMSE of the true condition's output)."""
    args = (db["f1_hz"], db["f2_hz"], db["depth_m"], db["length_m"])
    p_bank = bank.probabilities_array(*args)
    p_joint, s_joint = joint.predict_array(*args)
    logits, _ = joint.logits_array(*args)
    target, member = bank_targets(db)
    observable = (db.frequency_shift >= observable_shift) | (db.condition == 0)
    per: dict[str, Any] = {}
    for k, name in enumerate(CONDITIONS):
        e = (p_bank[:, k] - target[k])[member[k]]
        eo = (p_bank[:, k] - target[k])[member[k] & observable]
        if not e.size or not eo.size:
            continue
        per[name] = {
            "rows": int(e.size),
            "rmse": float(np.sqrt(np.mean(e**2))),
            "max_abs": float(np.abs(e).max()),
            "observable_rows": int(eo.size),
            "observable_rmse": float(np.sqrt(np.mean(eo**2))),
            "observable_max_abs": float(np.abs(eo).max()),
        }
    c, s = db.condition, db["severity"]
    strong, fault, nominal = (c > 0) & (s >= 0.3), c > 0, c == 0
    rows = np.arange(len(db))
    compare = {}
    for method, p, sev in (("per_condition", p_bank, p_bank), ("joint", p_joint, s_joint)):
        err = sev[rows, c] - s
        compare[method] = {
            "accuracy_faults_s_ge_0.3": float(np.mean(p[strong].argmax(1) == c[strong])),
            "accuracy_which_fault_s_ge_0.3": float(
                np.mean(p[strong, 1:].argmax(1) + 1 == c[strong])
            ),
            "accuracy_nominal": float(np.mean(p[nominal].argmax(1) == 0)),
            "severity_rmse": float(np.sqrt(np.mean(err[fault] ** 2))),
            "severity_rmse_s_ge_0.3": float(np.sqrt(np.mean(err[strong] ** 2))),
        }
    labels = joint_labels(db)
    compare["joint"]["ece_uncalibrated"] = expected_calibration_error(softmax(logits), labels)
    compare["joint"]["ece_calibrated"] = expected_calibration_error(p_joint, labels)
    return {"per_condition": per, "comparison": compare, "rows": len(db)}
