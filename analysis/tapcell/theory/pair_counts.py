"""The pair-count matrix C_ij of the paper (SM Sec. III), computed, never typed in.

All 2^19 front/rear placements of the 19-grain two-shell hexagon are enumerated;
for each, the centre's group i and the group j of each of its 6 neighbours' own
7-grain configurations (which lie inside the hexagon) add one to C[i][j]."""

from __future__ import annotations

from functools import lru_cache

import numpy as np

from .configurations import GROUP_OF_CODE

# Axial coordinates of the triangular lattice; the six unit steps in angular order.
STEPS = ((1, 0), (0, 1), (-1, 1), (-1, 0), (0, -1), (1, -1))


def hexagon_sites(radius: int = 2) -> list[tuple[int, int]]:
    """Sites (q, r) of a hexagon of the given radius, centre first."""
    sites = [(q, r) for q in range(-radius, radius + 1) for r in range(-radius, radius + 1)
             if abs(q + r) <= radius]
    sites.sort(key=lambda s: (max(abs(s[0]), abs(s[1]), abs(s[0] + s[1])), s))
    return sites


def ring_codes(placements: np.ndarray, center: int, neighbours: list[int]) -> np.ndarray:
    """6-bit ring code of site `center` in each placement (bit k of a placement is
    the side of site k); bit j of the code is 1 when neighbour j is on the same side."""
    center_side = (placements >> center) & 1
    code = np.zeros_like(placements)
    for j, site in enumerate(neighbours):
        same = 1 - (((placements >> site) & 1) ^ center_side)
        code |= same << j
    return code


@lru_cache(maxsize=1)
def pair_counts() -> np.ndarray:
    """C_ij, a symmetric 5x5 integer matrix over groups a..e summing to 6 * 2^19."""
    sites = hexagon_sites(2)
    index = {site: k for k, site in enumerate(sites)}
    placements = np.arange(1 << len(sites), dtype=np.int64)

    def neighbours_of(site):
        return [index[(site[0] + dq, site[1] + dr)] for dq, dr in STEPS]

    center_group = GROUP_OF_CODE[ring_codes(placements, 0, neighbours_of(sites[0]))]
    counts = np.zeros(25, dtype=np.int64)
    for site in STEPS:  # the six neighbours of the centre, at unit steps
        group = GROUP_OF_CODE[ring_codes(placements, index[site], neighbours_of(site))]
        counts += np.bincount(center_group.astype(np.int64) * 5 + group, minlength=25)
    return counts.reshape(5, 5)
