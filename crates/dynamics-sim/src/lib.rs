//! dynamics-sim: the damped Hamiltonian arm (work in progress, see issue 4).
