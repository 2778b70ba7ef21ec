"""Grid hydrology: depression filling, flats, flow routing, accumulation, networks."""
