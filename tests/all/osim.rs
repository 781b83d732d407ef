//! OpenSim model import tests.
