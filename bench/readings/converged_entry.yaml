# The converged entry: a touching tine's entry point is where its axis enters the food's
# convex hull, and it pierces only once its tip is past it, so the labels no longer depend
# on how deep inside the surface the step that registered the touch left the tip. One of the
# team's open decisions (docs/calibration_notes.md, "Where it stands"). Run with --skewer.
skewer:
  entry_point: hull
