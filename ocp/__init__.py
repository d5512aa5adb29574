"""ocp: optimal-control studies of two-segment striking."""
