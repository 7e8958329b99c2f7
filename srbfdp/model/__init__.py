"""The LDPM: forward ODE/SDE simulation and the self-consistent iteration (Algorithms A, B)."""
