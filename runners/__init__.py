"""Run loop, steppers, the reduced-order theory, outcomes, results, logging, sweeps,
benchmarks and the ``cradle`` command line."""
