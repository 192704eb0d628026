"""One colour per agent, the same in every figure and animation.

Examples
--------
>>> len(agent_colors(3)), len(set(agent_colors(25)))
(3, 25)
"""

from __future__ import annotations

from typing import Any

__all__ = ["agent_colors"]


def agent_colors(k: int) -> list[Any]:
    """``k`` distinct RGBA colours: tab10 up to 10 agents, tab20 up to 20, then turbo.

    Parameters
    ----------
    k : int
        The number of agents.

    Returns
    -------
    list of tuple
        ``k`` RGBA tuples (floats in ``[0, 1]``); agent ``i`` gets entry ``i``.

    Examples
    --------
    >>> agent_colors(2)[0] == agent_colors(5)[0], len(agent_colors(0))
    (True, 0)
    """
    import matplotlib as mpl

    if k <= 10:
        return [mpl.colormaps["tab10"](i) for i in range(k)]
    if k <= 20:
        return [mpl.colormaps["tab20"](i) for i in range(k)]
    return [mpl.colormaps["turbo"](i / max(1, k - 1)) for i in range(k)]
