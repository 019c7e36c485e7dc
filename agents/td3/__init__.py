"""TD3 (Fujimoto et al. 2018): twin critics, target policy smoothing, delayed policy and target updates."""
