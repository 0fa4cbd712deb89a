"""The depth nodes a campaign's diagnoses will solve, found up front and solved once.

The SHM loop solves the model at depth nodes (:mod:`augerviz.models.depth_nodes`): the mode
prior of the identification (:func:`~augerviz.signals.prior.mode_prior`) and the anomaly
test's model cloud (:func:`~augerviz.diagnostics.model_cloud.condition_cloud`), each cached
per process. Two processes diagnosing recordings of one campaign would solve the nodes both
visit twice (every recording starts near the surface). Both are pure functions of the node
(auger length, node depth, LDV spot, ``κD``), so a campaign can name the nodes first
(:func:`recording_nodes`: each recording's windows and their drill states, read from its
telemetry and attributes without touching the LDV samples), solve each node once, split
between the workers (:func:`solve_nodes` on :meth:`CampaignNodes.split`), and install the
tables in every diagnosing process (:meth:`NodeTables.install`): the rows are the same as with
every process solving its own.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

from augerviz._types import FloatArray
from augerviz.diagnostics.campaign import CampaignSettings
from augerviz.diagnostics.model_cloud import (
    CloudNode,
    cloud_nodes,
    install_cloud_nodes,
    solve_cloud_nodes,
)
from augerviz.signals.prior import (
    ModePrior,
    PriorNode,
    install_prior_nodes,
    prior_nodes,
    solve_prior_nodes,
)

__all__ = ["CampaignNodes", "NodeTables", "recording_nodes", "solve_nodes"]


@dataclass(frozen=True)
class CampaignNodes:
    """The prior's and the model cloud's depth nodes, each once, sorted."""

    prior: tuple[PriorNode, ...] = ()
    cloud: tuple[CloudNode, ...] = ()

    def __or__(self, other: CampaignNodes) -> CampaignNodes:
        return CampaignNodes(
            tuple(sorted(set(self.prior) | set(other.prior))),
            tuple(sorted(set(self.cloud) | set(other.cloud))),
        )

    def __len__(self) -> int:
        return len(self.prior) + len(self.cloud)

    def split(self, parts: int) -> list[CampaignNodes]:
        """``parts`` shares (fewer when there are fewer nodes), the nodes dealt in turn in
        depth order so each share holds shallow and deep nodes alike (a node's cost hardly
        depends on its depth, the prior's is about twice the cloud's)."""
        parts = max(1, min(parts, len(self)))
        dealt = [(True, n) for n in self.prior] + [(False, n) for n in self.cloud]
        shares = [dealt[k::parts] for k in range(parts)]
        return [
            CampaignNodes(
                tuple(n for is_prior, n in share if is_prior),
                tuple(n for is_prior, n in share if not is_prior),
            )
            for share in shares
        ]


@dataclass(frozen=True)
class NodeTables:
    """The solved nodes (:func:`~augerviz.signals.prior.solve_prior_nodes`,
    :func:`~augerviz.diagnostics.model_cloud.solve_cloud_nodes`): picklable, to ship to the
    diagnosing processes."""

    prior: dict[PriorNode, ModePrior] = field(default_factory=dict)
    cloud: dict[CloudNode, tuple[FloatArray, FloatArray]] = field(default_factory=dict)

    def __or__(self, other: NodeTables) -> NodeTables:
        return NodeTables(self.prior | other.prior, self.cloud | other.cloud)

    def install(self) -> None:
        """Make this process's diagnoses read the nodes from these tables."""
        install_prior_nodes(self.prior)
        install_cloud_nodes(self.cloud)


def recording_nodes(path: str, settings: CampaignSettings) -> CampaignNodes:
    """The nodes :func:`~augerviz.diagnostics.campaign.diagnose_recording` solves on the
    recording at ``path``: the pipeline's windows (consecutive, from the first sample), each
    window's drill state as the analysis reads it from the telemetry streamed so far, and the
    nodes of the prior (with the ``oma`` method) and of the model cloud there (a window whose
    picks the test later refuses costs one node solved for nothing). A file that cannot be
    read has none: its diagnosis gives its error row."""
    try:
        return _nodes_of(path, settings)
    except Exception:  # any file the loop cannot read: its own diagnosis reports the error
        return CampaignNodes()


def _nodes_of(path: str, settings: CampaignSettings) -> CampaignNodes:
    from augerviz.diagnostics.pipeline import Pipeline
    from augerviz.recording.source import RecordingSource
    from augerviz.signals.reading import drill_reading

    source = RecordingSource(path)
    pipeline = Pipeline.for_source(source, window_s=settings.window_s, method=settings.method)
    info = source.info
    # the pipeline sees the rows timed from the recording's first sample on
    telemetry = source.telemetry.window(info.start_time_s, math.inf)
    if len(telemetry) == 0:
        return CampaignNodes()
    first_row_s = float(telemetry.time_s[0])
    prior: set[PriorNode] = set()
    cloud: set[CloudNode] = set()
    for k in range(info.n_samples // pipeline.window_samples):
        start = info.start_time_s + k * pipeline.window_s
        stop = start + pipeline.window_s
        if stop < first_row_s:  # no row fed yet when the window completes: no analysis
            continue
        r = drill_reading(telemetry, start, stop)
        if settings.method == "oma":
            length = r.auger_length_m if math.isfinite(r.auger_length_m) else 1.0
            depth = r.depth_m if math.isfinite(r.depth_m) else 0.0
            prior.update(
                prior_nodes(length, min(depth, length), pipeline.sensor_position_m, pipeline.kd)
            )
        if math.isfinite(r.depth_m) and math.isfinite(r.auger_length_m) and r.auger_length_m > 0:
            cloud.update(
                cloud_nodes(r.auger_length_m, r.depth_m, pipeline.sensor_position_m, pipeline.kd)
            )
    return CampaignNodes(tuple(sorted(prior)), tuple(sorted(cloud)))


def solve_nodes(nodes: CampaignNodes) -> NodeTables:
    """The tables of ``nodes``, solved in this process (or read from its caches)."""
    return NodeTables(solve_prior_nodes(nodes.prior), solve_cloud_nodes(nodes.cloud))
