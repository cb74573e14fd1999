"""Real city models in: read (CityJSON, CityGML, OpenStreetMap), project, triangulate, place.

Pure functions over arrays; files are read in :mod:`gcs.city.sources` and
written by :func:`protocol.city_file.write_city` and the command
(:mod:`gcs.commands.city`).
"""
