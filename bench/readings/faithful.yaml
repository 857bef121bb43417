# Every faithful reading of the skewer model at once: the edge split at every level, the
# converged entry and the real forque's tapered tines (1.0 x 1.06 mm at the tip, 3.46 x
# 2.2 mm at the root; docs/calibration_notes.md, "The real forque"). With the labels' TA
# (--primitives bench/probes/primitives_labels_ta.yaml) it is the model with none of the
# four choices the shipped fit rests on. Run with --skewer.
skewer:
  edge_split_levels: every
  entry_point: hull
  tine_section_tip_m: [0.00100, 0.00106]
  tine_section_root_m: [0.00346, 0.00220]
