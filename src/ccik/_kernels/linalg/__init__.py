"""Dense linear algebra of the small Jacobians: Householder QR, Jacobi SVD, the damped step."""
