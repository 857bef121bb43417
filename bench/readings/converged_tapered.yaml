# The converged entry with the real forque's tapered tines, the one-level edge split kept:
# the two readings that remove a numerical artefact (the entry point's dependence on the
# time step) and a geometric one (the constant box tines), without the every-level split.
# Run with --skewer.
skewer:
  entry_point: hull
  tine_section_tip_m: [0.00100, 0.00106]
  tine_section_root_m: [0.00346, 0.00220]
