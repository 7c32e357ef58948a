"""Places on the Earth: geodetic coordinates of the local frame (``coords``), longitudes
across +-180 deg (``longitude``), shapes cut at the antimeridian (``antimeridian``) and the
GeoJSON and KML map exports (``export``)."""
