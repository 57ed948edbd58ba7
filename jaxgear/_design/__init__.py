"""Design: named, differentiable design terms and limits, the optimisers (one variable; several under constraints) and Pareto fronts."""
