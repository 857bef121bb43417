# faithful.yaml's readings (the edge split at every level, the converged entry, the forque's
# taper) and a tine that pierces on its elastic force only (elastic_puncture.yaml): the
# skewer model with none of the readings the shipped fit rests on. Run with --skewer (and
# --primitives bench/probes/primitives_labels_ta.yaml for the labels' TA as well).
skewer:
  edge_split_levels: every
  entry_point: hull
  puncture_force: elastic
  tine_section_tip_m: [0.00100, 0.00106]
  tine_section_root_m: [0.00346, 0.00220]
