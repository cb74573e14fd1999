"""Dispatch: which drone carries which parcels in what order, and where the truck stops (issue 22)."""
