//! Optimisation sessions: persistent evaluation, objectives, gradients (stub; being built).
