"""Learning-side pieces shared by the RL scheduler and the environments: spec, reward."""
