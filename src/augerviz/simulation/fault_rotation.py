"""Fault-coupled rotation of the independent spectral model: stick-slip and stall.

A drill's rotation does not only wander slowly. When the flutes bind on the wall or choke on
cuttings, the auger *sticks and slips*: once per revolution a torque catch winds the tube up
and the speed droops within a fraction of a second; the tube then slips free and the speed
recovers on a 1–2 s scale. Under the extra torque the mean speed also drops by a few per cent
of the commanded one. A jam stalls the rotation: the speed falls to a fraction of the commanded
one (often zero) with a time constant of a fraction of a second to a few seconds.

:class:`FaultRotation` turns a base speed trace (the commanded speed with its slow wander,
:class:`~augerviz.simulation.spectral_models.WanderingMesh`) into the true speed under a
condition. Its shape parameters are drawn per run and scale with the condition's severity:

- mean drop ``s · U(4, 12) %`` of the base speed (a 25 rpm drill at ``s`` = 0.8: 0.8–2.4 rpm);
- one catch per shaft turn, at a turn phase drawn per run with ±10 % of a turn of jitter, of
  depth ``A = s · U(2, 5) %`` × ``U(0.6, 1.0)`` per catch (±0.4–1 rpm at 25 rpm), shaped
  ``−2A (1 − e^{−u/τ_c}) e^{−u/τ_r}`` in the time ``u`` since the catch: ``τ_c`` 0.05–0.15 s
  (the catch), ``τ_r`` = 1/3 of a 1–2 s slip (the recovery), the train's mean added back so
  the mean drop is the drop above;
- a stall to ``max(0, 1 − 1.2 s) · U(0, 1)`` of the base speed with a time constant of
  0.3–3 s; the same constant releases it when the jam clears.

The state (the shaft angle, the pending catches, the speed level) is carried from call to
call, so a stream of blocks is continuous. This is not the generator's physics
(:mod:`augerviz.simulation.synthesis` reports a jam as a lower telemetry rpm and a binding as
torque spikes, with the LDV's harmonics at the telemetry's exact speed). No I/O: numpy only.
"""

from __future__ import annotations

import math

import numpy as np

from augerviz._types import FloatArray

__all__ = ["STALL_CONDITIONS", "STICK_SLIP_CONDITIONS", "FaultRotation"]

#: Conditions whose rotation sticks and slips once per revolution.
STICK_SLIP_CONDITIONS = ("binding", "choking")
#: Conditions that stall the rotation.
STALL_CONDITIONS = ("jamming",)
#: The speed trace is built on this grid and interpolated to the samples (s).
_GRID_S = 0.005
#: A catch older than this many recovery constants no longer moves the speed.
_CATCH_MEMORY = 12.0


class FaultRotation:
    """Stick-slip and stall of one run (module doc); :meth:`speed_rpm` per window or block."""

    def __init__(self, rng: np.random.Generator) -> None:
        self.drop = float(rng.uniform(0.04, 0.12))
        self.catch = float(rng.uniform(0.02, 0.05))
        self.catch_s = float(rng.uniform(0.05, 0.15))
        self.recovery_s = float(rng.uniform(1.0, 2.0)) / 3.0
        self.catch_turn = float(rng.uniform(0.0, 1.0))
        self.stall_floor = float(rng.uniform(0.0, 1.0))
        self.stall_s = float(rng.uniform(0.3, 3.0))
        self.rng = rng
        self.level = 1.0  # the speed factor the fault has reached
        self.turns = 0.0  # shaft turns since the start
        self.next_catch = self.catch_turn + float(rng.uniform(-0.1, 0.1))
        self._catches: list[tuple[float, float]] = []  # (time, depth as a speed fraction)
        self._last: tuple[float, float] | None = None  # (time, speed) at the last call's end

    def target(self, condition: str, severity: float) -> float:
        """The speed factor the condition settles at."""
        if condition in STICK_SLIP_CONDITIONS:
            return 1.0 - severity * self.drop
        if condition in STALL_CONDITIONS:
            return max(0.0, 1.0 - 1.2 * severity) * self.stall_floor
        return 1.0

    def settle(self, condition: str, severity: float) -> None:
        """Start at the condition's level, as a window recorded well inside the fault."""
        self.level = self.target(condition, severity)

    def _kernel_mean(self) -> float:
        """``∫ (1 − e^{−u/τ_c}) e^{−u/τ_r} du`` (the area of one catch of unit depth, /2)."""
        c, r = self.catch_s, self.recovery_s
        return r - c * r / (c + r)

    def speed_rpm(
        self, t_s: FloatArray, base_rpm: FloatArray, condition: str, severity: float
    ) -> FloatArray:
        """The true speed at the sample times ``t_s`` (increasing, one block or window) for
        the base speed ``base_rpm`` at those times."""
        t = np.asarray(t_s, dtype=np.float64)
        base = np.asarray(base_rpm, dtype=np.float64)
        if t.size == 0:
            return base.copy()
        steps = max(2, math.ceil((t[-1] - t[0]) / _GRID_S) + 1)
        grid = np.linspace(t[0], t[-1], steps)
        dt = float(grid[1] - grid[0]) if steps > 1 else 0.0
        base_g = np.interp(grid, t, base)
        # The level relaxes to its target: at once for stick-slip's drop (a torque the motor
        # answers within a turn), with the stall constant for a stall and its release.
        goal = self.target(condition, severity)
        tau = self.stall_s if (condition in STALL_CONDITIONS or self.level < goal - 0.2) else 0.3
        decay = np.exp(-(grid - grid[0]) / tau)
        level = goal + (self.level - goal) * decay
        speed = base_g * level
        self.level = float(level[-1] + (goal - level[-1]) * (1.0 - math.exp(-dt / tau)))
        # Catches, once per shaft turn, while the flutes stick; the turns between the last
        # call's end and this call's start count too.
        if self._last is not None:
            self.turns += self._last[1] / 60.0 * max(0.0, float(grid[0]) - self._last[0])
        turns = self.turns + np.concatenate([[0.0], np.cumsum(speed[:-1] / 60.0 * dt)])
        self.turns = float(turns[-1])
        self._last = (float(grid[-1]), float(speed[-1]))
        sticking = condition in STICK_SLIP_CONDITIONS
        while self.next_catch <= self.turns:
            if sticking:
                at = float(np.interp(self.next_catch, turns, grid))
                depth = severity * self.catch * float(self.rng.uniform(0.6, 1.0))
                self._catches.append((at, depth))
            self.next_catch += 1.0 + float(self.rng.uniform(-0.1, 0.1))
        droop = np.zeros(steps)
        for at, depth in self._catches:
            u = grid - at
            on = u > 0
            droop[on] += (
                2.0
                * depth
                * (1.0 - np.exp(-u[on] / self.catch_s))
                * np.exp(-u[on] / self.recovery_s)
            )
        # A catch this old no longer moves the speed of the next call.
        horizon = _CATCH_MEMORY * self.recovery_s
        self._catches = [(a, d) for a, d in self._catches if a > grid[-1] - horizon]
        if sticking:
            # The mean of the catch train (one per turn) is added back: the mean drop is the
            # level's, the catches swing around it.
            per_s = np.maximum(speed, 0.0) / 60.0
            droop -= 2.0 * severity * self.catch * 0.8 * self._kernel_mean() * per_s
        speed = speed - base_g * droop
        return np.asarray(np.maximum(np.interp(t, grid, speed), 0.0), dtype=np.float64)
