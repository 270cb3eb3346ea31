# Benchmarks (Google Benchmark and standalone timers) land with the stages they measure.
