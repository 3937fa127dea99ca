# Benchmarks: each target prints its figures; bench/RESULTS.md records them.
