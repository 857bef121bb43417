# The SPANet-era forque's tapered tines (personalrobotics/ada_description, forque_kinova.STL):
# a 1.0 x 1.06 mm chisel tip to 3.46 x 2.2 mm at the root, read where each rule's tissue meets
# the tine (docs/physics.md, "A tapered tine"); the collision boxes unchanged. Run with --skewer.
skewer:
  tine_section_tip_m: [0.00100, 0.00106]
  tine_section_root_m: [0.00346, 0.00220]
