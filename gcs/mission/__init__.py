"""Mission building from a planned route: items, sorties, read-back checks."""
