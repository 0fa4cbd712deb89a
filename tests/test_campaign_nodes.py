"""The depth nodes a campaign visits: named up front from the telemetry, solved once,
shipped to other processes, and read there instead of solved again."""

from __future__ import annotations

import pickle
import subprocess
import sys
from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest

from augerviz.diagnostics.campaign import CampaignSettings, campaign_row
from augerviz.diagnostics.campaign_nodes import (
    CampaignNodes,
    recording_nodes,
    solve_nodes,
)
from augerviz.diagnostics.model_cloud import cloud_nodes, condition_cloud
from augerviz.models.depth_nodes import depth_nodes_mm
from augerviz.signals.prior import mode_prior, prior_nodes
from augerviz.simulation.scenarios import LIBRARY, FaultEpisode
from augerviz.simulation.simulation import simulate

SETTINGS = CampaignSettings(window_s=10.0)
JAM = replace(
    LIBRARY["fault_tour"],
    duration_s=60.0,
    episodes=(
        FaultEpisode("jamming", onset_s=30.0, duration_s=20.0, severity=0.8, location_m=1.1),
    ),
)


@pytest.fixture(scope="module")
def recording(tmp_path_factory: pytest.TempPathFactory) -> Path:
    path = tmp_path_factory.mktemp("nodes") / "jam.h5"
    simulate(JAM, path)
    return path


def test_prior_and_cloud_name_the_nodes_around_the_depth() -> None:
    # between two nodes: both; on a node: that one (the auger is 1.2 m, LDV 0.3 m from the top)
    lo_mm, hi_mm = depth_nodes_mm()[12:14]
    depth_m = (lo_mm + hi_mm) / 2000.0
    between = prior_nodes(1.2, depth_m, 0.3)
    assert [n[1] for n in between] == [lo_mm, hi_mm]
    assert prior_nodes(1.2, lo_mm / 1000, 0.3) == between[:1]
    assert [n[1] for n in cloud_nodes(1.2, depth_m, 0.3, 2e6)] == [lo_mm, hi_mm]
    assert [n[1] for n in cloud_nodes(1.2, lo_mm / 1000, 0.3, 2e6)] == [lo_mm]


def test_installed_tables_give_the_same_prior_and_cloud() -> None:
    state = (1.2, 0.0437, 0.3, 2e6)
    nodes = CampaignNodes(prior_nodes(*state), cloud_nodes(*state))
    shipped = pickle.loads(pickle.dumps(solve_nodes(nodes)))  # as another process gets them
    assert set(shipped.prior) == set(nodes.prior) and set(shipped.cloud) == set(nodes.cloud)
    before, cloud_before = mode_prior(*state), condition_cloud(*state)
    shipped.install()
    after, cloud_after = mode_prior(*state), condition_cloud(*state)
    assert np.array_equal(before.modes_hz, after.modes_hz, equal_nan=True)
    assert np.array_equal(before.f1_hz, after.f1_hz, equal_nan=True)
    assert np.array_equal(cloud_before.log_f_hz, cloud_after.log_f_hz)
    table = next(iter(shipped.prior.values()))
    assert not table.modes_hz.flags.writeable and not table.weights.flags.writeable
    log_f, observability = next(iter(shipped.cloud.values()))
    assert not log_f.flags.writeable and not observability.flags.writeable


def test_split_deals_every_node_once_in_even_shares() -> None:
    nodes = CampaignNodes(
        tuple((120, d, 30, 2000) for d in range(0, 70, 2)),
        tuple((120, d, 300, 2000) for d in range(0, 50, 2)),
    )
    shares = nodes.split(8)
    assert len(shares) == 8
    assert sorted(n for s in shares for n in s.prior) == list(nodes.prior)
    assert sorted(n for s in shares for n in s.cloud) == list(nodes.cloud)
    assert max(map(len, shares)) - min(map(len, shares)) <= 1
    assert len(CampaignNodes(nodes.prior[:3]).split(8)) == 3
    merged = shares[0]
    for share in shares[1:]:
        merged = merged | share
    assert merged == nodes and (nodes | nodes) == nodes


def test_a_file_that_cannot_be_read_has_no_nodes(tmp_path: Path, recording: Path) -> None:
    cut = tmp_path / "cut.h5"
    data = recording.read_bytes()
    cut.write_bytes(data[: len(data) // 3])
    assert recording_nodes(str(cut), SETTINGS) == CampaignNodes()
    assert recording_nodes(str(tmp_path / "missing.h5"), SETTINGS) == CampaignNodes()


CHECK = """
import sys
from augerviz.diagnostics import model_cloud
from augerviz.diagnostics.campaign import CampaignSettings, campaign_row
from augerviz.diagnostics.campaign_nodes import recording_nodes, solve_nodes
from augerviz.signals import prior

settings = CampaignSettings(window_s=10.0, method=sys.argv[2])
nodes = recording_nodes(sys.argv[1], settings)
solve_nodes(nodes).install()  # solved here, as another process would, then installed

def forbidden(*_args, **_kwargs):
    raise AssertionError("a node outside the plan was solved")

prior.observed_modes = model_cloud.observed_modes = forbidden
row = campaign_row(sys.argv[1], settings)
print(len(nodes.prior), len(nodes.cloud), row.error)
"""


@pytest.mark.parametrize("method", ["oma", "paper"])
def test_the_plan_names_every_node_the_diagnosis_reads(recording: Path, method: str) -> None:
    # A fresh process, whose caches hold nothing but the installed plan: any node the
    # diagnosis reads beyond it would be solved, and the solver raises.
    out = subprocess.run(
        [sys.executable, "-c", CHECK, str(recording), method],
        capture_output=True,
        text=True,
        check=True,
    ).stdout.split()
    prior_count, cloud_count, error = int(out[0]), int(out[1]), out[2]
    assert error == "None" and cloud_count > 0
    assert (prior_count > 0) == (method == "oma")  # the paper's method reads no prior


def test_rows_with_the_tables_installed_are_the_rows_without(recording: Path) -> None:
    plain = campaign_row(str(recording), SETTINGS)
    solve_nodes(recording_nodes(str(recording), SETTINGS)).install()
    assert campaign_row(str(recording), SETTINGS) == plain
