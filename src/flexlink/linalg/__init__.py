"""Linear solvers for the Newton systems: block-tridiagonal LU and the bordered (Schur) solver."""
