"""Training: the run's config and recipes, the fitness protocols (a generation's rollouts,
ranking and champion), the training loop, its learning curve and its run folder."""
