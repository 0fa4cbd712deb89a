"""Number boxes that keep to their sliders.

viser's slider has a number box beside it, and the box takes any number typed into it: 200 in
a 1–20 *Stream speed* reached the stream as 200×. :func:`clamp_sliders` puts a check in front
of a slider's other callbacks: a value outside ``[min, max]`` is set back to the nearest end,
in the browser too, before any other callback sees it, and the browser is told why (one
notification naming the control, the value typed and the range).
"""

from __future__ import annotations

import contextlib
import math
from typing import Any

__all__ = ["clamp_sliders", "clamped_value"]


def clamped_value(value: float, minimum: float, maximum: float) -> float:
    """``value`` within ``[minimum, maximum]`` (a non-finite value: ``minimum``)."""
    if not math.isfinite(value):
        return float(minimum)
    return float(min(max(value, minimum), maximum))


def _set_quietly(handle: Any, value: float) -> None:
    """Set ``handle``'s value and send it to its browser without calling its callbacks again
    (they run next, from viser's dispatch, with this value)."""
    impl = getattr(handle, "_impl", None)
    sender = getattr(getattr(impl, "gui_api", None), "_websock_interface", None)
    if impl is None or sender is None:  # another viser: the public setter (callbacks run twice)
        handle.value = value
        return
    from viser._messages import GuiUpdateMessage

    impl.value = type(impl.value)(value)
    sender.queue_message(GuiUpdateMessage(impl.uuid, {"value": impl.value}))


def clamp_sliders(*handles: Any) -> None:
    """Keep each slider's typed values inside its range (see the module docstring). Call
    before registering the slider's other ``on_update`` callbacks: viser awaits coroutine
    callbacks in order, before it hands the plain ones to its thread pool."""
    for handle in handles:

        async def clamp(event: Any) -> None:
            if event.client is None:  # set by the server: already in range
                return
            target = event.target
            value = float(target.value)
            inside = clamped_value(value, float(target.min), float(target.max))
            if inside == value:
                return
            _set_quietly(target, inside)
            with contextlib.suppress(Exception):  # the browser has gone
                event.client.add_notification(
                    f"{target.label}: {value:g} is out of range",
                    f"It takes {target.min:g} to {target.max:g}; set to {inside:g}.",
                    with_close_button=True,
                    auto_close_seconds=6.0,
                    color="yellow",
                )

        handle.on_update(clamp)
