"""The ``gcs`` command modules: each registers its own parser and runs the library's use cases."""
