# A tine pierces on its contact's elastic force only (the pressure field integrated over the
# contact surface), not on the whole contact force, whose dissipation is most of it on the
# step a tine first touches: so a tine can press on a piece before it pierces, as the robot's
# TA pushes pieces in isolation (docs/benchmarks.md, "A tine that presses before it pierces").
# Run with --skewer.
skewer:
  puncture_force: elastic
