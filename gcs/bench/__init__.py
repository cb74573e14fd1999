"""Benchmarks (`gcs bench ...`) and the data they compare against."""
