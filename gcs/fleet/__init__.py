"""A fleet from one truck: pads, the truck's column, deconfliction, separation (docs/FLEET.md)."""
