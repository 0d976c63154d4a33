# The Clearpath Ridgeback of the design chapter for `dwatune simulate`: only the `dwatune:` block
# (what move_base files do not say). Use it after a profiles/ridgeback_*.yaml file.
#
# Where the values come from: the door samples' robot (dwatune/samples/world.py), the
# chapter's Ridgeback: holonomic, its front laser 0.3 m ahead of the base centre, 270 degrees in
# 0.5-degree steps (541 beams) out to 10 m at 10 Hz; the base follows commands with
# ridgeback_control's limits (2.5 m/s^2 along x and y, 1.0 rad/s^2 in yaw: control.yaml).
dwatune:
  kinematics: holonomic
  acceleration: [2.5, 2.5, 1.0]
  laser:
    pose: [0.3, 0.0, 0.0]
    range_min: 0.05
    range_max: 10.0
    fov_deg: 270.0
    beams: 541
    rate: 10.0
    frame_id: front_laser
