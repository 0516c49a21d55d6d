"""Benchmarks: each prints its figures with the aim beside them and asserts nothing.
`./run bench` runs them all (`python -m benches.bench_match` runs one)."""
