//! The Günther et al. 2012 Hill-type CE chain with distributed mass (seed 003): its own engine (stub; being built).
