"""taskqp's benchmarks: ``python -m benchmarks [--quick] [--out DIR]`` (see docs/benchmarks.md)."""
