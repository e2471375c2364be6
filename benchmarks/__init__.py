"""Speed benchmarks (``roadsim bench``). Ratios are measured within one run, since
wall-clock numbers on shared machines are noisy."""
