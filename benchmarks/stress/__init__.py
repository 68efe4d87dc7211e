"""The stress harness (issue 31, item 2): the suite, or a part of it, under the conditions a
real host brings (benchmarks/stress/README.md). Run by hand, never in CI."""
