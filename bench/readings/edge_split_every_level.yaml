# The edge split read at every level down the tine to the piece's bottom (the row's rule),
# not at one level 2 mm below the entry. One of the team's open decisions
# (docs/calibration_notes.md, "Where it stands"). Run with --skewer.
skewer:
  edge_split_levels: every
