"""Which drone flies which sortie: the one replaceable decision of the fleet plan.

Dispatch (issue 22) will replace this with its own choice; the contract is the
signature of :func:`assign_sorties`: sorties in delivery order, the number of
drones and the truck's pads in, one queue of sorties per drone out (drone
``i`` flies from pad ``i``), each queue in delivery order.

The rule here balances the drones' queues, counting each sortie's predicted
time plus the pack swap after its landing: longest-processing-time first
(Graham's LPT list scheduling, within 4/3 of the best makespan: the sorties
from the longest down, each to the drone whose queue is shortest so far),
then a local search that moves one sortie, or swaps two, between the longest
queue and another while that shortens the longest (10 sorties on 4 drones:
LPT's longest queue 1352 s, after the search 1190 s on manhattan_fleet.toml).
"""

from __future__ import annotations

from collections.abc import Sequence


def assign_sorties(sorties: Sequence, n_drones: int, pads: Sequence, pack_swap_s: float = 0.0
                   ) -> list[list]:
    """Per-drone queues (drone ``i`` on pad ``i``); ``sorties`` need ``time_s`` and ``index``."""
    if n_drones < 1:
        raise ValueError(f"n_drones = {n_drones}: need at least one drone")
    if n_drones > len(pads):
        raise ValueError(f"{n_drones} drones but the truck has {len(pads)} pad(s): one drone per pad")
    def cost(s) -> float:
        return s.time_s + pack_swap_s

    load = [0.0] * n_drones
    queues: list[list] = [[] for _ in range(n_drones)]
    for s in sorted(sorties, key=lambda s: (-s.time_s, s.index)):
        d = min(range(n_drones), key=lambda i: (load[i], i))
        queues[d].append(s)
        load[d] += cost(s)
    for _ in range(100 * max(1, len(sorties))):
        if not _improve(queues, load, cost):
            break
    return [sorted(q, key=lambda s: s.index) for q in queues]


def _improve(queues: list[list], load: list[float], cost) -> bool:
    """One move or swap that shortens the longest queue (without making another as long); False: none."""
    m = max(range(len(load)), key=lambda i: (load[i], -i))
    for k in sorted(range(len(load)), key=lambda i: load[i]):
        if k == m:
            continue
        for j, s in enumerate(queues[m]):
            if load[k] + cost(s) < load[m] - 1e-9:
                queues[k].append(queues[m].pop(j))
                load[m] -= cost(s)
                load[k] += cost(s)
                return True
        for j, s in enumerate(queues[m]):
            for i, t in enumerate(queues[k]):
                delta = cost(s) - cost(t)
                if delta > 1e-9 and load[k] + delta < load[m] - 1e-9:
                    queues[m][j], queues[k][i] = t, s
                    load[m] -= delta
                    load[k] += delta
                    return True
    return False


__all__ = ["assign_sorties"]
