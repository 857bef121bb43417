# TA as ADA's data collection ran it (personalrobotics/ada_feeding, the initial commit
# e9dcf88: src/action/MoveAboveFood.cpp and src/DataCollector.cpp), for
# `bench/resimulate_shipped.py --primitives bench/probes/ta_aimed_at_support.yaml
# --actions TA-0 TA-90` (docs/benchmarks.md, "TA aimed as the data collection aimed it").
#
# The pre-grasp pose of the angled action is set relative to the point under the food's
# centre at the table's height: 0.7 sin(45 deg) h to the side and 0.9 cos(45 deg) h above,
# h = heightAboveFood = 0.085 m (old/config/data_collection.yaml), i.e. 42.1 mm and 54.1 mm.
# The stroke then runs from the hand towards the food's origin (`direction = food - hand`),
# 37.87 deg from the vertical (atan(0.7 / 0.9)), with the fork tilted by pi/8 as in the
# shipped TA. method.md's "vertical component about twice the horizontal" (26.57 deg) is the
# later online code's (src/action/Skewer.cpp), whose start point is the same. Taken here: the
# food's origin on its support (the public code does not say how high the food frame sat
# above the table).
primitives:
  - name: TA-0
    pitch_rad: -0.39269908
    roll_deg: 0.0
    start_offset_m: 0.054094
    approach_angle_deg: -37.874984
    insertion_depth_m: 0.02
    dwell_s: 0.5
    lift_height_m: 0.05
    speed_scaling: 1.0
    stroke_aim: support
  - name: TA-90
    pitch_rad: -0.39269908
    roll_deg: 90.0
    start_offset_m: 0.054094
    approach_angle_deg: -37.874984
    insertion_depth_m: 0.02
    dwell_s: 0.5
    lift_height_m: 0.05
    speed_scaling: 1.0
    stroke_aim: support
