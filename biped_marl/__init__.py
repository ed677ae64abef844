"""biped_marl: a 12 kg pybullet biped as a two-agent PettingZoo ParallelEnv (paper §4–5)."""
