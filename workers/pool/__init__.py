"""The pool runtime: Ray actors that each hold one env, the task streams that feed them, and
the sizes a run takes for a pool of N workers. It knows nothing of fuzzy logic or training."""
