"""Evaluation: rollouts of a controller pair, their balance quality, the derived seeds, the
controllers by name, single pushes, held-out walks and the statistics that judge them."""
