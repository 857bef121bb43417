# The edge split at every level and the converged entry together, with the box tines
# (faithful.yaml without the taper). Run with --skewer.
skewer:
  edge_split_levels: every
  entry_point: hull
