"""Campaigns: many seeded flights with faults, scheduled on Dask."""
