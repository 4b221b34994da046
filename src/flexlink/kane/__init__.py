"""Kane's method: kinematics of the chain, partial velocities, generalized forces, residual."""
