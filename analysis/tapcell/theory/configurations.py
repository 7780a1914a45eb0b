"""The 13 local configurations of a grain and its six lattice neighbours.

Each neighbour, taken in angular order around the centre, is on the same wall as
the centre (S) or on the opposite one (O).  Up to rotation, mirror and front/rear
exchange (which keeps S and O) there are 13 rings, the binary bracelets of length
6.  Numbering and groups follow the project's table (issue "compute configgroups"),
whose group membership reproduces the paper's pair-count table (SM Sec. III); the
groups are the paper's a = {4,5}, b = {7,8}, c = {2,3,6}, d = {9,10,11},
e = {1,12,13} ("Introduction of configuration groups").
"""

from __future__ import annotations

import numpy as np

GROUPS = ("a", "b", "c", "d", "e")

# number -> (ring, group); ring strings are cyclic, read in angular order.
CONFIGURATIONS = {
    1: ("OOOOOO", "e"), 2: ("SOOOOO", "c"), 3: ("SSOOOO", "c"), 4: ("SOSOOO", "a"),
    5: ("SOOSOO", "a"), 6: ("SSSOOO", "c"), 7: ("SSOSOO", "b"), 8: ("SOSOSO", "b"),
    9: ("SSSSOO", "d"), 10: ("SSSOSO", "d"), 11: ("SSOSSO", "d"), 12: ("SSSSSO", "e"),
    13: ("SSSSSS", "e"),
}


def ring_code(ring: str) -> int:
    """6-bit code of a ring string: bit k is 1 when neighbour k is S."""
    if len(ring) != 6 or set(ring) - {"S", "O"}:
        raise ValueError(f"a ring is 6 letters S or O, got {ring!r}")
    return sum(1 << k for k, letter in enumerate(ring) if letter == "S")


def canonical_code(code: int) -> int:
    """Smallest code over the 6 rotations and their mirror images (the bracelet)."""
    bits = [(code >> k) & 1 for k in range(6)]
    best = 64
    for seq in (bits, bits[::-1]):
        for shift in range(6):
            rotated = seq[shift:] + seq[:shift]
            best = min(best, sum(b << k for k, b in enumerate(rotated)))
    return best


def _lookup_tables():
    by_canonical = {canonical_code(ring_code(ring)): number
                    for number, (ring, _) in CONFIGURATIONS.items()}
    if len(by_canonical) != 13:
        raise AssertionError("the configuration table must hold 13 distinct bracelets")
    config = np.array([by_canonical[canonical_code(code)] for code in range(64)], dtype=np.int8)
    group_of_config = np.zeros(14, dtype=np.int8)   # 0 = unclassified
    for number, (_, group) in CONFIGURATIONS.items():
        group_of_config[number] = GROUPS.index(group) + 1
    return config, group_of_config


#: configuration number (1..13) of each 6-bit ring code
CONFIG_OF_CODE, GROUP_OF_CONFIG = _lookup_tables()
#: group index (0..4 for a..e) of each 6-bit ring code
GROUP_OF_CODE = (GROUP_OF_CONFIG[CONFIG_OF_CODE] - 1).astype(np.int8)


def group_multiplicities() -> np.ndarray:
    """How many of the 64 ring patterns fall in each group a..e (9, 14, 18, 15, 8)."""
    return np.bincount(GROUP_OF_CODE, minlength=5)


def classify_ring(sides_center: int, sides_neighbours) -> int:
    """Configuration number of a centre on side sides_center (0/1) with neighbours
    on the given sides, listed in angular order."""
    neighbours = np.asarray(sides_neighbours)
    if neighbours.shape != (6,):
        raise ValueError("exactly 6 neighbours in angular order are needed")
    code = int(np.sum((neighbours == sides_center) << np.arange(6)))
    return int(CONFIG_OF_CODE[code])
