"""Learning: demonstrations, imitation, deep V-learning, A2CMP, checkpoints and run folders."""
