"""The held decision: keeps a fault through the gaps between catches, clears once nominal
evidence has lasted, takes a jam up at once and a lone weak sample never."""

from __future__ import annotations

import pytest

from augerviz.diagnostics.decision_hold import DecisionHold, HoldSettings
from augerviz.errors import InputError


def feed(hold: DecisionHold, pattern: str, period_s: float = 2.0, p: float = 0.6) -> str:
    """``pattern``: one letter per sample, N nominal, b bit inclusion, J jamming."""
    names = {"N": "nominal", "b": "bit_inclusion", "J": "jamming"}
    out = []
    for i, letter in enumerate(pattern):
        condition, _ = hold.update(i * period_s, names[letter], p)
        out.append("N" if condition == "nominal" else letter if letter != "N" else "*")
    return "".join(out)


def test_jpl2007_bit_inclusion_holds_through_its_gaps() -> None:
    """The per-sample decisions of the issue's jpl2007_blind bit inclusion (16 of 50 nominal):
    held, none is nominal once the fault is taken up."""
    blink = "NbbbNbbbbbbNbNbNNbbNbNbbNbbNNbbNbbbNbbbNbbbNbbbNbb"
    held = feed(DecisionHold(), blink)
    first = held.index("b")
    assert "N" not in held[first:]
    assert first <= 2  # the second sample of the fault confirms it


def test_clears_once_nominal_has_lasted() -> None:
    hold = DecisionHold()
    feed(hold, "bbbbb")
    times = []
    for i in range(5, 12):
        condition, held_s = hold.update(2.0 * i, "nominal", 0.0)
        times.append((2.0 * i, condition))
    cleared = next(t for t, c in times if c == "nominal")
    assert cleared - 8.0 <= 10.0  # the last fault sample was at 8 s
    # The held duration restarts when the decision changes.
    condition, held_s = hold.update(30.0, "nominal", 0.0)
    assert condition == "nominal" and held_s == 30.0 - cleared


@pytest.mark.parametrize("period_s", [1.0, 2.0, 5.0])
def test_clears_within_ten_seconds_of_the_end_at_any_period(period_s: float) -> None:
    hold = DecisionHold()
    t = 0.0
    while t < 40.0:
        hold.update(t, "bit_inclusion", 0.9)
        t += period_s
    end = t  # the fault's last sample was one period before
    while hold.condition != "nominal":
        hold.update(t, "nominal", 0.0)
        t += period_s
    assert t - period_s - end <= 10.0


def test_a_jam_is_taken_up_at_once_and_a_lone_weak_sample_never() -> None:
    assert feed(DecisionHold(), "NNJ")[-1] == "J"
    assert feed(DecisionHold(), "NNbNNNNN") == "NNNNNNNN"
    assert feed(DecisionHold(), "NNb", p=0.9)[-1] == "b"  # strong evidence decides alone


def test_settings_are_checked() -> None:
    with pytest.raises(InputError):
        HoldSettings(clear_after_s=-1.0)
    with pytest.raises(InputError):
        HoldSettings(confirm_samples=4, confirm_window=3)


def test_a_sustained_signature_clears_sooner_than_catches() -> None:
    """A jam's stop (and a pull, a harder formation's specific energy) lasts as long as the
    fault: there is no gap between catches to bridge, so it clears after two nominal samples;
    a bit inclusion (catches) is held through a 6 s gap."""
    jam, pebble = DecisionHold(), DecisionHold()
    assert feed(jam, "JJJJNNN")[-3:] == "*NN"  # * held through a nominal sample
    assert feed(pebble, "bbbbNNN", p=0.9)[-3:] == "***"


def held_count(pattern: str, period_s: float, p: float = 0.9) -> int:
    """How many held decisions name a fault."""
    return sum(c != "N" for c in feed(DecisionHold(), pattern, period_s, p))


@pytest.mark.parametrize(("period_s", "held"), [(1.0, 3), (2.0, 2), (4.0, 1), (5.0, 1)])
def test_a_lone_sample_is_held_over_a_few_samples_and_seconds(period_s: float, held: int) -> None:
    """A single strong sample (a stick-slip dip on a heavy-tailed drill) is no episode: it is
    held over at most ``lone_samples`` further samples that come under ``lone_hold_s`` after
    it — three decisions at a 1 s period, one at 4–5 s (not three of a 300 s run's 60)."""
    lone = "NNNNb" + "N" * 20
    assert held_count(lone, period_s) == held


def test_hindered_progress_bridges_the_long_gaps_between_sparse_catches() -> None:
    """A pebble felt on one sample in ten: between its catches every sample drills slower
    (``lasting``), so the held fault stays through a 20 s gap; without that evidence the gap
    clears it. When the fault ends the rate returns and it clears within 10 s."""
    pattern = ("b" + "N" * 9) * 5
    for lasting in (True, False):
        hold = DecisionHold()
        out = []
        for i, letter in enumerate(pattern):
            raw = "bit_inclusion" if letter == "b" else "nominal"
            out.append(hold.update(2.0 * i, raw, 0.9, lasting=lasting and letter == "N")[0])
        assert ("nominal" in out) != lasting
    t = 2.0 * len(pattern)
    while hold.condition != "nominal":
        hold.update(t, "nominal", 0.0)  # the rate is back: nothing lasts
        t += 2.0
    assert t - 2.0 - 2.0 * (len(pattern) - 1) <= 10.0
    # Hindered samples keep only a held fault: from nominal they decide nothing.
    quiet = DecisionHold()
    assert all(
        quiet.update(2.0 * i, "nominal", 0.0, lasting=True)[0] == "nominal" for i in range(9)
    )


def test_hindered_progress_alone_stops_bridging_after_its_limit() -> None:
    """A formation that drills slower for good is no catch: hindered samples keep a held
    catch fault at most ``lasting_bridge_s`` after its last catch."""
    hold = DecisionHold()
    for i in range(3):
        hold.update(2.0 * i, "binding", 0.9)
    t = 6.0
    while hold.condition != "nominal" and t < 600.0:
        hold.update(t, "nominal", 0.0, lasting=True)
        t += 2.0
    limit = HoldSettings().lasting_bridge_s
    assert limit < t - 4.0 <= limit + HoldSettings().clear_after_s + 2.0


def test_the_last_sample_before_the_deadline_clears_at_a_slow_period() -> None:
    """At a 4 s period the sample 12 s after the last catch comes past the 10 s deadline: the
    one at 8 s clears, whatever the temporal model would still bridge."""
    hold = DecisionHold()
    for i in range(12):
        hold.update(4.0 * i, "binding", 0.9, lasting=False)
    last = 4.0 * 11
    t = last + 4.0
    while hold.update(t, "nominal", 0.0)[0] != "nominal":
        t += 4.0
    assert t - last == 8.0  # the next sample, at 12 s, would be past the deadline


def test_one_nominal_sample_between_catches_at_a_five_second_period_does_not_clear() -> None:
    """Once the second catch confirms the episode (a lone first one is held under 3 s)."""
    catches = "NNbNbNbNbNbNbNb"
    held = feed(DecisionHold(), catches, period_s=5.0, p=0.9)
    assert "N" not in held[catches.index("b", catches.index("b") + 1) :]


def test_sparse_catches_are_bridged_longer_than_dense_ones() -> None:
    """The episode's own catch rate sets the bridge: after catches on every sample a few
    nominal samples already say the fault has ended; after one catch in three the same
    samples are still the gap between catches. Either way it clears within
    ``clear_after_s``."""

    def cleared_after_s(pattern: str) -> float:
        hold = DecisionHold()
        feed(hold, pattern, period_s=2.0, p=0.9)
        last = 2.0 * pattern.rindex("b")
        t = 2.0 * len(pattern)
        while hold.update(t, "nominal", 0.0)[0] != "nominal":
            t += 2.0
        return t - last

    dense, sparse = cleared_after_s("b" * 10), cleared_after_s("bNN" * 4 + "b")
    assert dense < sparse <= HoldSettings().clear_after_s
    held = feed(DecisionHold(), "bNNbNNbNNbNNb", p=0.9)
    assert "N" not in held[3:]  # from the second catch on


def test_a_second_catch_confirms_a_weak_first_one() -> None:
    """Two weak samples within the episode's memory are an episode, even apart."""
    assert feed(DecisionHold(), "NbNNNbNb", p=0.6)[-3:] == "b*b"
    assert feed(DecisionHold(), "NbNNNNNNNNNNNNb", p=0.6)[-1] == "N"  # 26 s apart


def test_new_settings_are_checked() -> None:
    with pytest.raises(InputError):
        HoldSettings(fault_lifetime_s=0.0)
    with pytest.raises(InputError):
        HoldSettings(prior_catch_share=1.0)
    with pytest.raises(InputError):
        HoldSettings(lone_samples=-1)


def test_a_held_fault_is_not_renamed_by_one_weak_sample_of_another() -> None:
    """An episode's catches confirm taking a fault up from nominal; a held jam stays a jam
    on one weak sample of another fault."""
    hold = DecisionHold()
    for i in range(4):
        hold.update(2.0 * i, "jamming", 0.9)
    assert hold.update(8.0, "bit_inclusion", 0.6)[0] == "jamming"
    assert hold.update(10.0, "bit_inclusion", 0.6)[0] == "bit_inclusion"  # 2 of the last 3


def test_a_decisive_sample_is_taken_up_on_its_own() -> None:
    """A weak lone sample waits for a second; a decisive one (a signature over the learning
    baseline's wide bars) is the decision at once."""
    weak, decisive = DecisionHold(), DecisionHold()
    for hold in (weak, decisive):
        hold.update(0.0, "nominal", 0.0)
    assert weak.update(3.0, "bit_inclusion", 0.6)[0] == "nominal"
    assert decisive.update(3.0, "bit_inclusion", 0.6, decisive=True)[0] == "bit_inclusion"
