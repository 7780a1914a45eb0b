"""The package's defaults, in one place: the paper's cell and the seed every random
choice starts from unless told otherwise."""

#: Grains in a cell (the paper's DEM: M = 6000; the decks round to whole rows).
GRAINS = 6000
#: Cell length in grain diameters (the paper's L = 69 d_p).
LENGTH = 69
#: The seed of every random choice left to a default (a prime > 10000, as LIGGGHTS asks).
SEED = 15485863
